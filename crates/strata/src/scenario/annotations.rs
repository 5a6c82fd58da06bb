//! The figure's plot lines for a problem's goals: each range goal a band, each fixed setpoint
//! and each extremum threshold a level, labelled with the goal.

use crate::figure::{Annotation, AnnotationKind, LineStyle};
use crate::model::ModelInfo;
use crate::problem::{GoalKind, GoalSignal, Priorities, Setpoint};

/// Plot lines for the goals: bands dash-dotted, setpoints and thresholds dotted.
pub(super) fn goal_annotations(priorities: &Priorities, info: &ModelInfo) -> Vec<Annotation> {
    priorities
        .goals()
        .filter_map(|g| {
            let (signal, name, unit) = match g.signal {
                GoalSignal::Output(i) => (
                    format!("y.{}", info.outputs[i].name),
                    &info.outputs[i].name,
                    &info.outputs[i].unit,
                ),
                GoalSignal::Input(i) => (
                    format!("u.{}", info.inputs[i].name),
                    &info.inputs[i].name,
                    &info.inputs[i].unit,
                ),
            };
            let number = |v: f64| {
                if v.is_finite() {
                    format!("{v}")
                } else if v > 0.0 {
                    "∞".to_string()
                } else {
                    "−∞".to_string()
                }
            };
            let what = match g.kind {
                GoalKind::Range(b) => {
                    format!("{name} ∈ [{}, {}] {unit}", number(b.low), number(b.high))
                }
                GoalKind::Setpoint {
                    setpoint: Setpoint::Fixed(v),
                    ..
                } => format!("{name} → {} {unit}", number(v)),
                GoalKind::Extremum {
                    threshold: Some(t),
                    sense,
                } => format!(
                    "{} {name}, threshold {} {unit}",
                    match sense {
                        crate::problem::ExtremumSense::Minimize => "minimise",
                        crate::problem::ExtremumSense::Maximize => "maximise",
                    },
                    number(t)
                ),
                _ => String::new(),
            };
            let label = format!("{}: {}", g.name, what.trim_end());
            let (kind, style) = match g.kind {
                GoalKind::Range(b) => (
                    AnnotationKind::Band {
                        low: b.low,
                        high: b.high,
                    },
                    LineStyle::DashDot,
                ),
                GoalKind::Setpoint {
                    setpoint: Setpoint::Fixed(v),
                    ..
                } => (AnnotationKind::Level { value: v }, LineStyle::Dotted),
                GoalKind::Extremum {
                    threshold: Some(t), ..
                } => (AnnotationKind::Level { value: t }, LineStyle::Dotted),
                _ => return None,
            };
            Some(Annotation {
                signal,
                label,
                kind,
                style,
            })
        })
        .collect()
}
