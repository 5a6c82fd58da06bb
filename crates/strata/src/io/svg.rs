//! SVG rendering of a [`Figure`]: panels stacked vertically, each a signal over time with its
//! reference (dotted), bounds (dashed), goal bands (dash-dotted) and setpoints (dotted).

use plotters::prelude::*;

use super::OutputError;
use crate::figure::{AnnotationKind, Figure, LineStyle, Panel};
use crate::sim::Trajectory;

const WIDTH: u32 = 900;
const PANEL_HEIGHT: u32 = 230;
const TITLE_HEIGHT: u32 = 40;

fn series(trajectory: &Trajectory, signal: &str) -> Option<(Vec<f64>, String)> {
    let (prefix, name) = signal.split_once('.')?;
    let info = &trajectory.info;
    let (values, unit) = match prefix {
        "y" => (
            trajectory.output(name)?,
            &info.outputs[info.output_index(name)?].unit,
        ),
        "u" => (
            trajectory.input(name)?,
            &info.inputs[info.input_index(name)?].unit,
        ),
        "x" => (
            trajectory.state(name)?,
            &info.states[info.state_index(name)?].unit,
        ),
        "ref" => (
            trajectory.reference(name)?,
            &info.outputs[info.output_index(name)?].unit,
        ),
        "diag" => {
            let values = trajectory.diagnostic(name)?;
            return Some((values, name.to_string()));
        }
        _ => return None,
    };
    Some((values, format!("{name} [{unit}]")))
}

fn style_of(style: LineStyle) -> (RGBColor, u32, u32) {
    // (colour, dash length, gap) in pixels; a gap of 0 is a solid line.
    match style {
        LineStyle::Solid => (RGBColor(90, 90, 90), 0, 0),
        LineStyle::Dashed => (RGBColor(200, 30, 30), 8, 6),
        LineStyle::Dotted => (RGBColor(120, 40, 160), 2, 4),
        LineStyle::DashDot => (RGBColor(20, 140, 60), 12, 4),
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    trajectory: &Trajectory,
    panel: &Panel,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let Some((values, label)) = series(trajectory, &panel.signal) else {
        return Err(format!("unknown signal `{}`", panel.signal));
    };
    let times = trajectory.times();
    let t_end = (trajectory.len() as f64 * trajectory.sample_time).max(trajectory.sample_time);
    let staircase = panel.signal.starts_with("u.");
    let reference = if panel.show_reference {
        panel
            .signal
            .strip_prefix("y.")
            .and_then(|n| trajectory.reference(n))
            .filter(|r| r.iter().any(|v| v.is_finite()))
    } else {
        None
    };
    let mut levels: Vec<(f64, LineStyle, String)> = Vec::new();
    for a in &panel.annotations {
        match a.kind {
            AnnotationKind::Band { low, high } => {
                for v in [low, high] {
                    if v.is_finite() {
                        levels.push((v, a.style, a.label.clone()));
                    }
                }
            }
            AnnotationKind::Level { value } if value.is_finite() => {
                levels.push((value, a.style, a.label.clone()))
            }
            AnnotationKind::Level { .. } => {}
        }
    }
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values
        .iter()
        .chain(reference.iter().flatten())
        .chain(levels.iter().map(|(v, _, _)| v))
        .filter(|v| v.is_finite())
    {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.06).max(1e-9 * hi.abs().max(1.0));
    let (lo, hi) = (lo - pad, hi + pad);
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .x_label_area_size(32)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..t_end, lo..hi)
        .map_err(err)?;
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(label.as_str())
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    let points = |ys: &[f64]| -> Vec<(f64, f64)> {
        times
            .iter()
            .zip(ys)
            .filter(|(_, y)| y.is_finite())
            .map(|(t, y)| (*t, *y))
            .collect()
    };
    let name = panel
        .signal
        .split_once('.')
        .map_or("", |(_, n)| n)
        .to_string();
    let mut line = points(&values);
    if staircase {
        // Inputs are held over each sample (zero-order hold): draw them as steps.
        let ts = trajectory.sample_time;
        line = line
            .iter()
            .flat_map(|&(t, u)| [(t, u), (t + ts, u)])
            .collect();
    }
    chart
        .draw_series(LineSeries::new(line, BLUE.stroke_width(2)))
        .map_err(err)?
        .label(name)
        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE.stroke_width(2)));
    if let Some(r) = reference {
        let (colour, dash, gap) = style_of(LineStyle::Dotted);
        chart
            .draw_series(DashedLineSeries::new(
                points(&r),
                dash,
                gap,
                colour.stroke_width(2),
            ))
            .map_err(err)?
            .label("reference")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
    }
    let mut labelled: Vec<String> = Vec::new();
    for (value, style, text) in levels {
        let (colour, dash, gap) = style_of(style);
        let line = vec![(0.0, value), (t_end, value)];
        let drawn = if gap == 0 {
            chart.draw_series(LineSeries::new(line, colour.stroke_width(1)))
        } else {
            chart.draw_series(DashedLineSeries::new(
                line,
                dash,
                gap,
                colour.stroke_width(1),
            ))
        }
        .map_err(err)?;
        if !labelled.contains(&text) {
            labelled.push(text.clone());
            drawn
                .label(text)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(RGBColor(180, 180, 180))
        .position(SeriesLabelPosition::UpperRight)
        .draw()
        .map_err(err)?;
    Ok(())
}

/// The SVG text of a figure.
pub fn figure_svg(figure: &Figure) -> Result<String, OutputError> {
    svg_text(figure).map_err(OutputError::Plot)
}

fn svg_text(figure: &Figure) -> Result<String, String> {
    let panels = figure.panels.len().max(1) as u32;
    let height = TITLE_HEIGHT + PANEL_HEIGHT * panels;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (title, body) = root.split_vertically(TITLE_HEIGHT);
        title
            .draw_text(
                &figure.title,
                &TextStyle::from(("sans-serif", 18).into_font()).color(&BLACK),
                (10, 12),
            )
            .map_err(|e| e.to_string())?;
        let areas = body.split_evenly((panels as usize, 1));
        for (area, panel) in areas.iter().zip(&figure.panels) {
            draw_panel(area, &figure.trajectory, panel)?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// Writes the SVG text of a figure to `writer`.
pub fn write_figure_svg<W: std::io::Write>(
    writer: &mut W,
    figure: &Figure,
) -> Result<(), OutputError> {
    writer.write_all(figure_svg(figure)?.as_bytes())?;
    Ok(())
}
