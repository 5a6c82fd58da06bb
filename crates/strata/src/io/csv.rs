//! `trajectory.csv`: `t`, then `x.NAME`, `y.NAME`, `u.NAME`, `ref.NAME`, then `status`,
//! `iterations`, `compute_us` (the controller's time in the sample), `feedback_us` (the call
//! that gave the input) and `preparation_us` (the preparation of the next sample after it:
//! a real-time iteration's first phase; empty when the controller prepares nothing), and
//! `diag.NAME`. Missing values (an output without reference) are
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

/// Diagnostic names in the order they first occur.
fn diagnostic_names(trajectory: &Trajectory) -> Vec<&'static str> {
    let mut names: Vec<&'static str> = Vec::new();
    for step in &trajectory.steps {
        for (name, _) in &step.diagnostics {
            if !names.contains(name) {
                names.push(name);
            }
        }
    }
    names
}

/// The signal columns' names: `x.NAME`, `y.NAME`, `u.NAME`, `ref.NAME`.
fn signal_columns(info: &ModelInfo) -> Vec<String> {
    let mut names = Vec::new();
    for (prefix, signals) in [
        ("x", &info.states),
        ("y", &info.outputs),
        ("u", &info.inputs),
        ("ref", &info.outputs),
    ] {
        for s in signals {
            names.push(format!("{prefix}.{}", s.name));
        }
    }
    names
}

/// One column of a trajectory table.
#[derive(Debug, Clone, PartialEq)]
pub enum Column {
    /// Numbers (NaN where the CSV has an empty cell).
    Numbers(Vec<f64>),
    /// The `status` column.
    Statuses(Vec<ControlStatus>),
}

/// The columns of [`trajectory_csv`], by the same names and in the same order, with the
/// numbers unrounded (the CSV rounds `compute_us` to 3 decimals; every other number in it
/// reads back to the same bits).
pub fn trajectory_columns(trajectory: &Trajectory) -> Vec<(String, Column)> {
    let steps = &trajectory.steps;
    let numbers = |f: &dyn Fn(&StepRecord) -> f64| Column::Numbers(steps.iter().map(f).collect());
    let mut columns = vec![("t".to_string(), numbers(&|s| s.time))];
    for (i, name) in signal_columns(&trajectory.info).into_iter().enumerate() {
        columns.push((
            name,
            numbers(&|s: &StepRecord| {
                s.state
                    .iter()
                    .chain(&s.outputs)
                    .chain(&s.input)
                    .chain(&s.reference)
                    .nth(i)
                    .copied()
                    .unwrap_or(f64::NAN)
            }),
        ));
    }
    columns.push((
        "status".into(),
        Column::Statuses(steps.iter().map(|s| s.status).collect()),
    ));
    columns.push(("iterations".into(), numbers(&|s| s.iterations as f64)));
    columns.push(("compute_us".into(), numbers(&|s| s.compute_time_us)));
    columns.push(("feedback_us".into(), numbers(&|s| s.feedback_time_us())));
    columns.push(("preparation_us".into(), numbers(&|s| s.preparation_time_us)));
    for name in diagnostic_names(trajectory) {
        columns.push((
            format!("diag.{name}"),
            numbers(&|s: &StepRecord| {
                s.diagnostics
                    .iter()
                    .find(|(n, _)| *n == name)
                    .map_or(f64::NAN, |(_, v)| *v)
            }),
        ));
    }
    columns
}

/// The header line (with its newline) for the plant `info` and the diagnostics `names`.
fn header(info: &ModelInfo, names: &[&'static str]) -> String {
    let mut out = String::from("t");
    for name in signal_columns(info) {
        let _ = write!(out, ",{name}");
    }
    out.push_str(",status,iterations,compute_us,feedback_us,preparation_us");
    for name in names {
        let _ = write!(out, ",diag.{name}");
    }
    out.push('\n');
    out
}

/// Appends the row of `step` (with its newline), with a cell for each of `diag_names`.
fn row(out: &mut String, step: &StepRecord, diag_names: &[&'static str]) {
    let _ = write!(out, "{}", step.time);
    for v in step
        .state
        .iter()
        .chain(&step.outputs)
        .chain(&step.input)
        .chain(&step.reference)
    {
        cell(out, *v);
    }
    let _ = write!(
        out,
        ",{},{},{:.3},{:.3},",
        step.status.as_str(),
        step.iterations,
        step.compute_time_us,
        step.feedback_time_us()
    );
    if step.preparation_time_us.is_finite() {
        let _ = write!(out, "{:.3}", step.preparation_time_us);
    }
    for name in diag_names {
        let v = step
            .diagnostics
            .iter()
            .find(|(n, _)| n == name)
            .map_or(f64::NAN, |(_, v)| *v);
        cell(out, v);
    }
    out.push('\n');
}

/// The CSV text of a trajectory.
pub fn trajectory_csv(trajectory: &Trajectory) -> String {
    let diag_names = diagnostic_names(trajectory);
    let mut out = header(&trajectory.info, &diag_names);
    for step in &trajectory.steps {
        row(&mut out, step, &diag_names);
    }
    out
}

/// `trajectory.csv` written as the run goes, for runs too long to keep in memory: rows are
/// appended to a body as the steps come ([`push`](Self::push)), and
/// [`finish`](Self::finish) writes the header and the body to the destination, giving rows
/// written before a diagnostic first appeared the empty cells it adds. The result is byte for
/// byte what [`trajectory_csv`] writes for the same steps.
#[derive(Debug, Clone)]
pub struct CsvStream {
    info: ModelInfo,
    diag_names: Vec<&'static str>,
    line: String,
}

impl CsvStream {
    /// A stream for the plant `info`.
    pub fn new(info: &ModelInfo) -> Self {
        Self {
            info: info.clone(),
            diag_names: Vec::new(),
            line: String::new(),
        }
    }

    /// Writes the row of `step` to `body`.
    pub fn push<W: std::io::Write>(
        &mut self,
        body: &mut W,
        step: &StepRecord,
    ) -> std::io::Result<()> {
        for (name, _) in &step.diagnostics {
            if !self.diag_names.contains(name) {
                self.diag_names.push(name);
            }
        }
        self.line.clear();
        row(&mut self.line, step, &self.diag_names);
        body.write_all(self.line.as_bytes())
    }

    /// Writes the header, then every line of `body` (what [`push`](Self::push) wrote), each
    /// completed with the empty cells of the diagnostics that appeared after it, to `out`.
    pub fn finish<R: std::io::BufRead, W: std::io::Write + ?Sized>(
        &self,
        body: R,
        out: &mut W,
    ) -> std::io::Result<()> {
        let header = header(&self.info, &self.diag_names);
        out.write_all(header.as_bytes())?;
        let cells = header.matches(',').count();
        let mut padding = String::new();
        for line in body.lines() {
            let line = line?;
            let missing = cells.saturating_sub(line.matches(',').count());
            padding.clear();
            padding.extend(std::iter::repeat_n(',', missing));
            out.write_all(line.as_bytes())?;
            out.write_all(padding.as_bytes())?;
            out.write_all(b"\n")?;
        }
        Ok(())
    }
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
    // Files written before the preparation phase existed have no such column.
    let preparation = header.iter().position(|h| *h == "preparation_us");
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
            preparation_time_us: preparation.map_or(Ok(f64::NAN), value)?,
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
