//! SVG of several runs of one plant overlaid: one panel per output and per input, every run in
//! its own colour, the first run's reference dotted, bounds dashed, event times marked.

use plotters::prelude::*;

use super::OutputError;
use super::svg::{Entry, LEGEND_WIDTH, draw_legend, panel_chart, plot_range, unplottable};
use crate::problem::Bounds;
use crate::sim::Trajectory;

const WIDTH: u32 = 900;
const PANEL_HEIGHT: u32 = 220;
const TITLE_HEIGHT: u32 = 40;
/// Colours of the runs, in order (repeated beyond eight runs).
const COLOURS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
];

/// The SVG text: `runs` are `(label, trajectory)`, all of one plant; `events` the event times
/// in seconds.
pub fn comparison_svg(
    title: &str,
    runs: &[(String, &Trajectory)],
    bounds: &Bounds,
    events: &[f64],
) -> Result<String, OutputError> {
    render(title, runs, bounds, events).map_err(OutputError::Plot)
}

fn render(
    title: &str,
    runs: &[(String, &Trajectory)],
    bounds: &Bounds,
    events: &[f64],
) -> Result<String, String> {
    let Some((_, first)) = runs.first() else {
        return Err("no run to draw".into());
    };
    let info = &first.info;
    let mut signals: Vec<(String, bool, f64, f64)> = Vec::new();
    for (i, s) in info.outputs.iter().enumerate() {
        signals.push((
            s.name.clone(),
            true,
            bounds.output[i].low,
            bounds.output[i].high,
        ));
    }
    for (i, s) in info.inputs.iter().enumerate() {
        signals.push((
            s.name.clone(),
            false,
            bounds.input[i].low,
            bounds.input[i].high,
        ));
    }
    let height = TITLE_HEIGHT + PANEL_HEIGHT * signals.len().max(1) as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (head, body) = root.split_vertically(TITLE_HEIGHT);
        head.draw_text(
            title,
            &TextStyle::from(("sans-serif", 18).into_font()).color(&BLACK),
            (10, 12),
        )
        .map_err(|e| e.to_string())?;
        let areas = body.split_evenly((signals.len().max(1), 1));
        for (area, (name, output, low, high)) in areas.iter().zip(&signals) {
            panel(area, runs, name, *output, (*low, *high), events)?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    runs: &[(String, &Trajectory)],
    name: &str,
    output: bool,
    bound: (f64, f64),
    events: &[f64],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let values = |t: &Trajectory| {
        if output {
            t.output(name)
        } else {
            t.input(name)
        }
    };
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    let mut t_end: f64 = 0.0;
    for (_, t) in runs {
        t_end = t_end.max(t.len() as f64 * t.sample_time);
        for v in values(t)
            .unwrap_or_default()
            .iter()
            .filter(|v| v.is_finite())
        {
            lo = lo.min(*v);
            hi = hi.max(*v);
        }
    }
    let reference = if output {
        runs[0]
            .1
            .reference(name)
            .filter(|r| r.iter().any(|v| v.is_finite()))
    } else {
        None
    };
    for v in reference.iter().flatten().filter(|v| v.is_finite()) {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let Some((lo, hi)) = plot_range(lo, hi).filter(|_| t_end > 0.0) else {
        return unplottable(area, name);
    };
    let unit = {
        let info = &runs[0].1.info;
        if output {
            info.output_index(name)
                .map(|i| info.outputs[i].unit.clone())
        } else {
            info.input_index(name).map(|i| info.inputs[i].unit.clone())
        }
        .unwrap_or_default()
    };
    let (width, _) = area.dim_in_pixel();
    let (plot_area, legend_area) = area.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
    let mut entries: Vec<Entry> = Vec::new();
    let mut chart = panel_chart(&plot_area, t_end, (lo, hi), &format!("{name} [{unit}]"))?;
    for &t in events {
        if t > 0.0 && t < t_end {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(t, lo), (t, hi)],
                    3,
                    5,
                    RGBColor(160, 160, 160).stroke_width(1),
                ))
                .map_err(err)?;
        }
    }
    let mut bounded = false;
    for v in [bound.0, bound.1] {
        if v.is_finite() && v > lo && v < hi {
            bounded = true;
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(0.0, v), (t_end, v)],
                    8,
                    6,
                    RGBColor(200, 30, 30).stroke_width(1),
                ))
                .map_err(err)?;
        }
    }
    if let Some(r) = reference {
        let points: Vec<(f64, f64)> = runs[0]
            .1
            .times()
            .into_iter()
            .zip(r)
            .filter(|(_, y)| y.is_finite())
            .collect();
        chart
            .draw_series(DashedLineSeries::new(
                super::decimate::envelope(points),
                2,
                4,
                BLACK.stroke_width(2),
            ))
            .map_err(err)?;
        entries.push(Entry {
            text: "reference".into(),
            colour: BLACK,
            width: 2,
            dash: 2,
            gap: 4,
        });
    }
    for (k, (label, t)) in runs.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let ys = values(t).unwrap_or_default();
        let mut points: Vec<(f64, f64)> = t
            .times()
            .into_iter()
            .zip(ys)
            .filter(|(_, y)| y.is_finite())
            .collect();
        if !output {
            let ts = t.sample_time;
            points = points
                .iter()
                .flat_map(|&(x, u)| [(x, u), (x + ts, u)])
                .collect();
        }
        chart
            .draw_series(LineSeries::new(
                super::decimate::envelope(points),
                colour.stroke_width(2),
            ))
            .map_err(err)?;
        entries.push(Entry {
            text: label.clone(),
            colour,
            width: 2,
            dash: 0,
            gap: 0,
        });
    }
    if bounded {
        entries.push(Entry {
            text: "bounds".into(),
            colour: RGBColor(200, 30, 30),
            width: 1,
            dash: 8,
            gap: 6,
        });
    }
    if events.iter().any(|&t| t > 0.0 && t < t_end) {
        entries.push(Entry {
            text: "events".into(),
            colour: RGBColor(160, 160, 160),
            width: 1,
            dash: 3,
            gap: 5,
        });
    }
    draw_legend(&legend_area, &entries)
}
