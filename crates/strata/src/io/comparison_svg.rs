//! SVG of several runs of one plant overlaid: one panel per output and per input, every run in
//! its own colour, the first run's reference dotted, bounds dashed, event times marked.

use plotters::prelude::*;

use super::OutputError;
use super::svg::{
    Entry, LEGEND_WIDTH, draw_far_levels, draw_legend, held, is_far, panel_chart, plot_range,
    room_for_markers, unplottable,
};
use crate::problem::Bounds;
use crate::sim::Trajectory;

const WIDTH: u32 = 900;
const PANEL_HEIGHT: u32 = 220;
const TITLE_HEIGHT: u32 = 40;
/// Height of one row of the runs' legend under the title, px; the runs fill two columns.
const RUN_ROW_HEIGHT: u32 = 17;
/// Characters of a run's label in the legend under the title (longer ones end in "…").
const RUN_LABEL_CHARS: usize = 68;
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
    // The runs are named once, under the title (two columns); each panel's legend has only
    // the reference, bounds and events, so that six runs or more fit.
    let run_rows = runs.len().div_ceil(2) as u32;
    let head_height = TITLE_HEIGHT + RUN_ROW_HEIGHT * run_rows + 4;
    let height = head_height + PANEL_HEIGHT * signals.len().max(1) as u32;
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (WIDTH, height)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let (head, body) = root.split_vertically(head_height);
        head.draw_text(
            title,
            &TextStyle::from(("sans-serif", 18).into_font()).color(&BLACK),
            (10, 12),
        )
        .map_err(|e| e.to_string())?;
        run_legend(&head, runs)?;
        let areas = body.split_evenly((signals.len().max(1), 1));
        for (area, (name, output, low, high)) in areas.iter().zip(&signals) {
            panel(area, runs, name, *output, (*low, *high), events)?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}

/// The runs' colours and labels, in two columns under the title.
fn run_legend<DB: DrawingBackend>(
    head: &DrawingArea<DB, plotters::coord::Shift>,
    runs: &[(String, &Trajectory)],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let rows = runs.len().div_ceil(2);
    let column_width = (WIDTH / 2) as i32;
    for (k, (label, _)) in runs.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let (column, row) = (k / rows.max(1), k % rows.max(1));
        let x = 10 + column_width * column as i32;
        let y = TITLE_HEIGHT as i32 + RUN_ROW_HEIGHT as i32 * row as i32 + 8;
        head.draw(&PathElement::new(
            vec![(x, y), (x + 28, y)],
            colour.stroke_width(2),
        ))
        .map_err(err)?;
        let text: String = if label.chars().count() > RUN_LABEL_CHARS {
            label.chars().take(RUN_LABEL_CHARS - 1).collect::<String>() + "…"
        } else {
            label.clone()
        };
        head.draw(&Text::new(
            text,
            (x + 34, y - 7),
            ("sans-serif", 12).into_font(),
        ))
        .map_err(err)?;
    }
    Ok(())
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
    // Bounds near the data widen the axis; far ones are markers at the edge.
    let finite_bounds: Vec<f64> = [bound.0, bound.1]
        .into_iter()
        .filter(|v| v.is_finite() && v.abs() <= 1e300)
        .collect();
    let (data_lo, data_hi) = (lo, hi);
    for &v in &finite_bounds {
        if !is_far(v, data_lo, data_hi) {
            lo = lo.min(v);
            hi = hi.max(v);
        }
    }
    let Some((lo, hi)) = plot_range(lo, hi).filter(|_| t_end > 0.0) else {
        return unplottable(area, name);
    };
    let (lo, hi) = room_for_markers(
        (lo, hi),
        finite_bounds
            .iter()
            .copied()
            .filter(|&v| is_far(v, data_lo, data_hi)),
        (data_lo, data_hi),
    );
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
    let bounded = !finite_bounds.is_empty();
    let bound_colour = RGBColor(200, 30, 30);
    let far: Vec<(f64, String, RGBColor)> = finite_bounds
        .iter()
        .filter(|&&v| is_far(v, data_lo, data_hi))
        .map(|&v| (v, "bound".to_string(), bound_colour))
        .collect();
    draw_far_levels(&mut chart, &far, (t_end, lo, hi))?;
    for &v in &finite_bounds {
        if !is_far(v, data_lo, data_hi) {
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
                // A reference changes at its event time and holds until the next.
                super::decimate::envelope(held(&points, runs[0].1.sample_time)),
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
    for (k, (_, t)) in runs.iter().enumerate() {
        let colour = COLOURS[k % COLOURS.len()];
        let ys = values(t).unwrap_or_default();
        let mut points: Vec<(f64, f64)> = t
            .times()
            .into_iter()
            .zip(ys)
            .filter(|(_, y)| y.is_finite())
            .collect();
        if !output {
            points = held(&points, t.sample_time);
        }
        chart
            .draw_series(LineSeries::new(
                super::decimate::envelope(points),
                colour.stroke_width(2),
            ))
            .map_err(err)?;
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
