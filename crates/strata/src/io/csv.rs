//! `trajectory.csv`: `t`, then `x.NAME`, `y.NAME`, `u.NAME`, `ref.NAME`, then `status`,
//! `iterations`, `compute_us` and `diag.NAME`. Missing values (an output without reference) are
//! empty cells.

use std::fmt::Write as _;

use crate::sim::Trajectory;

fn cell(out: &mut String, v: f64) {
    out.push(',');
    if v.is_finite() {
        let _ = write!(out, "{v}");
    }
}

/// The CSV text of a trajectory.
pub fn trajectory_csv(trajectory: &Trajectory) -> String {
    let info = &trajectory.info;
    let mut diag_names: Vec<&'static str> = Vec::new();
    for step in &trajectory.steps {
        for (name, _) in &step.diagnostics {
            if !diag_names.contains(name) {
                diag_names.push(name);
            }
        }
    }
    let mut out = String::from("t");
    for (prefix, signals) in [
        ("x", &info.states),
        ("y", &info.outputs),
        ("u", &info.inputs),
        ("ref", &info.outputs),
    ] {
        for s in signals {
            let _ = write!(out, ",{prefix}.{}", s.name);
        }
    }
    out.push_str(",status,iterations,compute_us");
    for name in &diag_names {
        let _ = write!(out, ",diag.{name}");
    }
    out.push('\n');
    for step in &trajectory.steps {
        let _ = write!(out, "{}", step.time);
        for v in step
            .state
            .iter()
            .chain(&step.outputs)
            .chain(&step.input)
            .chain(&step.reference)
        {
            cell(&mut out, *v);
        }
        let _ = write!(
            out,
            ",{},{},{:.3}",
            step.status.as_str(),
            step.iterations,
            step.compute_time_us
        );
        for name in &diag_names {
            let v = step
                .diagnostics
                .iter()
                .find(|(n, _)| n == name)
                .map_or(f64::NAN, |(_, v)| *v);
            cell(&mut out, v);
        }
        out.push('\n');
    }
    out
}

/// Writes the CSV text of a trajectory to `writer`.
pub fn write_trajectory_csv<W: std::io::Write>(
    writer: &mut W,
    trajectory: &Trajectory,
) -> std::io::Result<()> {
    writer.write_all(trajectory_csv(trajectory).as_bytes())
}
