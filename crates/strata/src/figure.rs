//! Plot descriptions: which signals go in which panel, with goal bands, setpoints and bounds.
//! The library only describes figures; the command-line tool renders them.

use crate::problem::{Bounds, Interval};
use crate::sim::Trajectory;

/// Numbers in a short form, public here where the figures first needed it.
pub use crate::number::compact_number;

/// Line style of an annotation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LineStyle {
    /// Solid line.
    Solid,
    /// Dashed line (bounds).
    Dashed,
    /// Dotted line (setpoints).
    Dotted,
    /// Dash-dotted line (goal bands).
    DashDot,
}

/// What an annotation draws.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum AnnotationKind {
    /// Two horizontal lines at `low` and `high` (infinite ends are skipped).
    Band {
        /// Lower line.
        low: f64,
        /// Upper line.
        high: f64,
    },
    /// One horizontal line.
    Level {
        /// Its value.
        value: f64,
    },
}

/// A horizontal line or band drawn on a panel.
#[derive(Debug, Clone, PartialEq)]
pub struct Annotation {
    /// Signal the annotation belongs to: `y.NAME`, `u.NAME` or `x.NAME`.
    pub signal: String,
    /// Legend label.
    pub label: String,
    /// What to draw.
    pub kind: AnnotationKind,
    /// How to draw it.
    pub style: LineStyle,
}

/// One panel: a signal over time with its annotations.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// `y.NAME`, `u.NAME`, `x.NAME`, `ref.NAME` or `diag.NAME`.
    pub signal: String,
    /// Whether to draw the reference of an output panel as a dotted line.
    pub show_reference: bool,
    /// Lines and bands.
    pub annotations: Vec<Annotation>,
}

/// A vertical marker at an event of the run (a setpoint change, a disturbance).
#[derive(Debug, Clone, PartialEq)]
pub struct EventMarker {
    /// Time in seconds.
    pub time: f64,
    /// Short label (`c_B → 0.8`).
    pub label: String,
}

/// A figure: a trajectory and the panels to draw from it, stacked vertically.
#[derive(Debug, Clone, PartialEq)]
pub struct Figure {
    /// File stem (`fig06` gives `fig06.svg`).
    pub name: String,
    /// Title.
    pub title: String,
    /// A line under the title (what the run is, which controller); empty for none.
    pub subtitle: String,
    /// Events marked on every panel (labelled on the first).
    pub events: Vec<EventMarker>,
    /// The data.
    pub trajectory: Trajectory,
    /// Panels, top to bottom.
    pub panels: Vec<Panel>,
}

fn bound_annotation(signal: &str, interval: &Interval) -> Option<Annotation> {
    (!interval.is_unbounded()).then(|| Annotation {
        signal: signal.to_string(),
        label: "bounds".into(),
        kind: AnnotationKind::Band {
            low: interval.low,
            high: interval.high,
        },
        style: LineStyle::Dashed,
    })
}

impl Figure {
    /// One panel per output (with its reference, output bounds dashed and the given
    /// annotations) and one per input (with its bounds dashed).
    pub fn standard(
        name: &str,
        title: &str,
        trajectory: Trajectory,
        bounds: &Bounds,
        annotations: &[Annotation],
    ) -> Self {
        let info = &trajectory.info;
        let mut panels = Vec::new();
        for (i, s) in info.outputs.iter().enumerate() {
            let signal = format!("y.{}", s.name);
            let mut list: Vec<Annotation> = bound_annotation(&signal, &bounds.output[i])
                .into_iter()
                .collect();
            list.extend(annotations.iter().filter(|a| a.signal == signal).cloned());
            panels.push(Panel {
                signal,
                show_reference: true,
                annotations: list,
            });
        }
        for (i, s) in info.inputs.iter().enumerate() {
            let signal = format!("u.{}", s.name);
            let mut list: Vec<Annotation> = bound_annotation(&signal, &bounds.input[i])
                .into_iter()
                .collect();
            list.extend(annotations.iter().filter(|a| a.signal == signal).cloned());
            panels.push(Panel {
                signal,
                show_reference: false,
                annotations: list,
            });
        }
        Self {
            name: name.to_string(),
            title: title.to_string(),
            subtitle: String::new(),
            events: Vec::new(),
            trajectory,
            panels,
        }
    }

    /// Sets the line under the title.
    pub fn with_subtitle(mut self, subtitle: impl Into<String>) -> Self {
        self.subtitle = subtitle.into();
        self
    }

    /// Sets the events to mark.
    pub fn with_events(mut self, events: Vec<EventMarker>) -> Self {
        self.events = events;
        self
    }

    /// Adds a panel with the series of diagnostic `name` (for example the EKF's
    /// `estimate_c_a0`), drawn as `diag.NAME`.
    pub fn with_diagnostic_panel(mut self, name: &str) -> Self {
        self.panels.push(Panel {
            signal: format!("diag.{name}"),
            show_reference: false,
            annotations: Vec::new(),
        });
        self
    }

    /// Keeps only the panels whose signal is listed, in the listed order.
    pub fn with_panels(mut self, signals: &[&str]) -> Self {
        let mut panels = Vec::new();
        for s in signals {
            if let Some(p) = self.panels.iter().find(|p| p.signal == *s) {
                panels.push(p.clone());
            }
        }
        self.panels = panels;
        self
    }
}
