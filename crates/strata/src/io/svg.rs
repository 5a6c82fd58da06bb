//! SVG rendering of a [`Figure`]: panels stacked vertically, each a signal over time with its
//! reference (dotted), bounds (dashed), goal bands (dash-dotted) and setpoints (dotted).

use plotters::prelude::*;

use super::OutputError;
use crate::figure::{AnnotationKind, Figure, LineStyle, Panel};
use crate::sim::Trajectory;

const WIDTH: u32 = 900;
const PANEL_HEIGHT: u32 = 230;
const TITLE_HEIGHT: u32 = 44;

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

/// Width of the legend column right of each panel, px.
pub(crate) const LEGEND_WIDTH: u32 = 190;
/// Characters per legend line (longer texts wrap, at most two lines).
const LEGEND_CHARS: usize = 26;

/// Tick labels with as many decimals as the axis range needs (`-9000`, `0.85`, `112.5`).
pub(super) fn tick_formatter(lo: f64, hi: f64) -> impl Fn(&f64) -> String {
    let range = (hi - lo).abs().max(f64::MIN_POSITIVE);
    let decimals = (-(range / 10.0).log10()).ceil().clamp(0.0, 9.0) as usize;
    move |v: &f64| {
        let text = format!("{v:.decimals$}");
        // No "-0".
        if text
            .trim_start_matches('-')
            .chars()
            .all(|c| c == '0' || c == '.')
        {
            text.trim_start_matches('-').to_string()
        } else {
            text
        }
    }
}

/// Largest magnitude drawn on an axis; beyond it a panel says that its values are out of
/// plotting range (the padding and tick arithmetic would overflow near `f64::MAX`).
const PLOT_LIMIT: f64 = 1e300;

/// The axis range for values in `[lo, hi]`, padded by 6 % (a constant signal by ±5 % of its
/// value, a zero or subnormal one by ±1); `None` when a value is beyond [`PLOT_LIMIT`].
pub(crate) fn plot_range(lo: f64, hi: f64) -> Option<(f64, f64)> {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo <= hi {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    if lo.abs() > PLOT_LIMIT || hi.abs() > PLOT_LIMIT {
        return None;
    }
    let scale = lo.abs().max(hi.abs());
    let span = hi - lo;
    let pad = if span <= 1e-12 * scale || span < 1e-250 {
        if scale < 1e-250 { 1.0 } else { 0.05 * scale }
    } else {
        0.06 * span
    };
    Some((lo - pad, hi + pad))
}

/// A panel whose values cannot be drawn: the reason, in place of the chart.
pub(crate) fn unplottable<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    signal: &str,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    area.draw(&Text::new(
        format!("{signal}: values out of plotting range (|v| > {PLOT_LIMIT:e}); see the CSV"),
        (90, 40),
        ("sans-serif", 14).into_font().color(&RGBColor(160, 30, 30)),
    ))
    .map_err(|e| e.to_string())
}

/// The chart of one panel over `[0, t_end] × [lo, hi]`: the margins, tick labels and mesh every
/// figure of the project shares.
pub(crate) fn panel_chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, plotters::coord::Shift>,
    t_end: f64,
    (lo, hi): (f64, f64),
    y_desc: &str,
) -> Result<
    ChartContext<
        'a,
        DB,
        plotters::coord::cartesian::Cartesian2d<
            plotters::coord::types::RangedCoordf64,
            plotters::coord::types::RangedCoordf64,
        >,
    >,
    String,
>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut chart = ChartBuilder::on(area)
        .margin(8)
        .margin_right(18)
        .x_label_area_size(32)
        .y_label_area_size(80)
        .build_cartesian_2d(0.0..t_end, lo..hi)
        .map_err(err)?;
    let y_format = tick_formatter(lo, hi);
    let x_format = tick_formatter(0.0, t_end);
    chart
        .configure_mesh()
        .x_desc("t [s]")
        .y_desc(y_desc)
        .x_label_formatter(&x_format)
        .y_label_formatter(&y_format)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(err)?;
    Ok(chart)
}

/// One legend entry: a sample of the line as drawn, and its text.
pub(crate) struct Entry {
    /// The text.
    pub text: String,
    /// Line colour.
    pub colour: RGBColor,
    /// Line width, px.
    pub width: u32,
    /// Dash and gap lengths, px (gap 0: solid).
    pub dash: u32,
    /// See `dash`.
    pub gap: u32,
}

/// `text` in lines of at most [`LEGEND_CHARS`] characters, broken after a space (else after
/// `_` or `,`) where possible; at most two lines, the second cut with "…".
fn wrap(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.chars().collect();
    if chars.len() <= LEGEND_CHARS {
        return vec![text.to_string()];
    }
    let head = &chars[..LEGEND_CHARS];
    let after = |breaks: &[char]| {
        head.iter()
            .rposition(|c| breaks.contains(c))
            .filter(|&i| i > LEGEND_CHARS / 2)
            .map(|i| i + 1)
    };
    let cut = after(&[' '])
        .or_else(|| after(&['_', ',']))
        .unwrap_or(LEGEND_CHARS);
    let first: String = chars[..cut].iter().collect();
    let rest: Vec<char> = chars[cut..].to_vec();
    let second: String = if rest.len() > LEGEND_CHARS {
        rest[..LEGEND_CHARS - 1].iter().collect::<String>() + "…"
    } else {
        rest.iter().collect()
    };
    vec![
        first.trim_end().to_string(),
        second.trim_start().to_string(),
    ]
}

pub(crate) fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[Entry],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let font = ("sans-serif", 12).into_font();
    let mut y = 24;
    for entry in entries {
        let (x0, x1) = (6, 34);
        let style = entry.colour.stroke_width(entry.width);
        if entry.gap == 0 {
            area.draw(&PathElement::new(vec![(x0, y), (x1, y)], style))
                .map_err(err)?;
        } else {
            area.draw(&plotters::element::DashedPathElement::new(
                vec![(x0, y), (x1, y)],
                entry.dash,
                entry.gap,
                style,
            ))
            .map_err(err)?;
        }
        for line in wrap(&entry.text) {
            area.draw(&Text::new(line, (x1 + 6, y - 7), font.clone()))
                .map_err(err)?;
            y += 15;
        }
        y += 3;
    }
    Ok(())
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    trajectory: &Trajectory,
    panel: &Panel,
    events: &[crate::figure::EventMarker],
    label_events: bool,
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let Some((values, label)) = series(trajectory, &panel.signal) else {
        return Err(format!("unknown signal `{}`", panel.signal));
    };
    let (width, _) = area.dim_in_pixel();
    let (plot_area, legend_area) = area.split_horizontally(width.saturating_sub(LEGEND_WIDTH));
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
                    if v.is_finite() && v.abs() <= PLOT_LIMIT {
                        levels.push((v, a.style, a.label.clone()));
                    }
                }
            }
            AnnotationKind::Level { value } if value.is_finite() && value.abs() <= PLOT_LIMIT => {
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
    // A constant signal gets a range of ±5 % of its value (±1 when it is 0), so that its
    // ticks are distinct.
    let Some((lo, hi)) = plot_range(lo, hi) else {
        return unplottable(&plot_area, &panel.signal);
    };
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut chart = panel_chart(&plot_area, t_end, (lo, hi), &label)?;
    let mut entries: Vec<Entry> = Vec::new();
    // Events: thin grey dashed verticals, labelled on the first panel.
    for (k, event) in events.iter().enumerate() {
        if event.time <= 0.0 || event.time >= t_end {
            continue;
        }
        chart
            .draw_series(DashedLineSeries::new(
                vec![(event.time, lo), (event.time, hi)],
                4,
                4,
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(err)?;
        if label_events {
            let (x, y) = chart.backend_coord(&(event.time, hi));
            // Alternate rows so that neighbouring labels do not overlap.
            let row = i32::try_from(k % 2).unwrap_or(0);
            plot_area
                .draw(&Text::new(
                    event.label.clone(),
                    (x + 3, y + 2 + 12 * row),
                    ("sans-serif", 11).into_font().color(&RGBColor(90, 90, 90)),
                ))
                .map_err(err)?;
        }
    }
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
        .draw_series(LineSeries::new(
            super::decimate::envelope(line),
            BLUE.stroke_width(2),
        ))
        .map_err(err)?;
    entries.push(Entry {
        text: name,
        colour: BLUE,
        width: 2,
        dash: 0,
        gap: 0,
    });
    if let Some(r) = reference {
        let (colour, dash, gap) = style_of(LineStyle::Dotted);
        chart
            .draw_series(DashedLineSeries::new(
                super::decimate::envelope(points(&r)),
                dash,
                gap,
                colour.stroke_width(2),
            ))
            .map_err(err)?;
        entries.push(Entry {
            text: "reference".into(),
            colour,
            width: 2,
            dash,
            gap,
        });
    }
    for (value, style, text) in levels {
        let (colour, dash, gap) = style_of(style);
        let line = vec![(0.0, value), (t_end, value)];
        if gap == 0 {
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
        if !entries.iter().any(|e| e.text == text) {
            entries.push(Entry {
                text,
                colour,
                width: 1,
                dash,
                gap,
            });
        }
    }
    draw_legend(&legend_area, &entries)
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
                (10, 4),
            )
            .map_err(|e| e.to_string())?;
        if !figure.subtitle.is_empty() {
            let mut subtitle = figure.subtitle.clone();
            if subtitle.chars().count() > 140 {
                subtitle = subtitle.chars().take(139).collect::<String>() + "…";
            }
            title
                .draw_text(
                    &subtitle,
                    &TextStyle::from(("sans-serif", 12).into_font()).color(&RGBColor(80, 80, 80)),
                    (10, 25),
                )
                .map_err(|e| e.to_string())?;
        }
        let areas = body.split_evenly((panels as usize, 1));
        for (k, (area, panel)) in areas.iter().zip(&figure.panels).enumerate() {
            draw_panel(area, &figure.trajectory, panel, &figure.events, k == 0)?;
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

#[cfg(test)]
mod tests {
    use super::plot_range;

    #[test]
    fn axis_ranges_are_finite_and_distinct_for_any_finite_values() {
        for (lo, hi) in [
            (0.0, 0.0),
            (20.0, 20.0),
            (1e-310, 1e-310),
            (0.0, 1e-300),
            (-1e300, 1e300),
            (-5.0, 3.0),
            (f64::NAN, 1.0),
        ] {
            let (a, b) = plot_range(lo, hi).expect("drawable");
            assert!(
                a.is_finite() && b.is_finite() && b > a,
                "{lo}, {hi}: {a}, {b}"
            );
            assert!(b - a >= 1e-250 && (b - a).is_finite(), "{lo}, {hi}");
        }
        assert_eq!(plot_range(1.7e308, 1.7e308), None);
        assert_eq!(plot_range(-f64::MAX, 0.0), None);
    }
}
