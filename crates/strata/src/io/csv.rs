//! `trajectory.csv`: `t`, then `x.NAME`, `y.NAME`, `u.NAME`, `ref.NAME`, then `status`,
//! `iterations`, `compute_us` and `diag.NAME`. Missing values (an output without reference) are
//! empty cells.

use std::fmt::Write as _;

use super::OutputError;
use crate::control::ControlStatus;
use crate::model::ModelInfo;
use crate::sim::{StepRecord, Trajectory};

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

/// Reads a `trajectory.csv` written by [`trajectory_csv`] for a plant described by `info`
/// back into a trajectory (every number round-trips bitwise; the diagnostics are not read).
/// `sample_time` and `initial_input` are the run's; the final state is the last recorded one.
pub fn read_trajectory_csv(
    text: &str,
    info: &ModelInfo,
    sample_time: f64,
    initial_input: &[f64],
) -> Result<Trajectory, OutputError> {
    let malformed = |line: usize, message: String| OutputError::Malformed { line, message };
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| malformed(1, "empty file".into()))?
        .split(',')
        .collect();
    let column = |name: String| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| malformed(1, format!("no column `{name}`")))
    };
    let indices = |prefix: &str, signals: &[crate::model::Signal]| {
        signals
            .iter()
            .map(|s| column(format!("{prefix}.{}", s.name)))
            .collect::<Result<Vec<_>, _>>()
    };
    let t = column("t".into())?;
    let x = indices("x", &info.states)?;
    let y = indices("y", &info.outputs)?;
    let u = indices("u", &info.inputs)?;
    let r = indices("ref", &info.outputs)?;
    let status = column("status".into())?;
    let iterations = column("iterations".into())?;
    let compute = column("compute_us".into())?;
    let mut steps = Vec::new();
    for (k, line) in lines.enumerate() {
        let number = k + 2;
        let cells: Vec<&str> = line.split(',').collect();
        if cells.len() != header.len() {
            return Err(malformed(
                number,
                format!("{} cells, the header has {}", cells.len(), header.len()),
            ));
        }
        let value = |i: usize| -> Result<f64, OutputError> {
            let c = cells[i];
            if c.is_empty() {
                Ok(f64::NAN)
            } else {
                c.parse::<f64>()
                    .map_err(|_| malformed(number, format!("`{c}` in column `{}`", header[i])))
            }
        };
        let all = |list: &[usize]| {
            list.iter()
                .map(|&i| value(i))
                .collect::<Result<Vec<_>, _>>()
        };
        steps.push(StepRecord {
            time: value(t)?,
            state: all(&x)?,
            outputs: all(&y)?,
            input: all(&u)?,
            reference: all(&r)?,
            status: ControlStatus::from_name(cells[status])
                .ok_or_else(|| malformed(number, format!("unknown status `{}`", cells[status])))?,
            iterations: cells[iterations].parse().map_err(|_| {
                malformed(
                    number,
                    format!("`{}` in column `iterations`", cells[iterations]),
                )
            })?,
            compute_time_us: value(compute)?,
            diagnostics: Vec::new(),
        });
    }
    let final_state = steps
        .last()
        .map_or_else(|| vec![f64::NAN; info.state_dim()], |s| s.state.clone());
    Ok(Trajectory {
        info: info.clone(),
        sample_time,
        initial_input: initial_input.to_vec(),
        steps,
        final_state,
    })
}
