//! SVG rendering of a [`Figure`]: panels stacked vertically, each a signal over time with its
//! reference (dotted), bounds (dashed), goal bands (dash-dotted) and setpoints (dotted).

use plotters::prelude::*;

use super::OutputError;
use crate::figure::{AnnotationKind, Figure, LineStyle, Panel};
use crate::sim::Trajectory;

const WIDTH: u32 = 900;
const PANEL_HEIGHT: u32 = 230;
const TITLE_HEIGHT: u32 = 44;
/// Rows of event labels in the strip between the title and the first panel, and their height.
const EVENT_ROWS: usize = 3;
const EVENT_ROW_HEIGHT: u32 = 13;
/// Estimated width of one character of an event label (sans-serif 11 px), px.
const EVENT_CHAR_WIDTH: i32 = 6;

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

/// Whether a horizontal line at `v` is far from data spanning `[lo, hi]`: more than the data's
/// span (at least 10 % of its magnitude) away from it. Such a line would squash the data into a
/// sliver of the axis, so it is shown as a marker at the panel's edge instead
/// ([`draw_far_levels`]).
pub(super) fn is_far(v: f64, lo: f64, hi: f64) -> bool {
    if !(lo.is_finite() && hi.is_finite() && lo <= hi) {
        return false;
    }
    let span = (hi - lo).max(0.1 * lo.abs().max(hi.abs()));
    let span = if span > 0.0 { span } else { 1.0 };
    v < lo - span || v > hi + span
}

/// The points `(t, v)` of a signal held over each sample of length `ts` (a zero-order hold:
/// inputs, and references, which change at their event times), drawn as steps.
pub(super) fn held(points: &[(f64, f64)], ts: f64) -> Vec<(f64, f64)> {
    points
        .iter()
        .flat_map(|&(t, v)| [(t, v), (t + ts, v)])
        .collect()
}

/// The axis range `(lo, hi)` widened by 12 % at the top when a far line lies above the data
/// `(data_lo, data_hi)` and at the bottom when one lies below: the marker of such a line is
/// written there, clear of the curves.
pub(super) fn room_for_markers(
    (lo, hi): (f64, f64),
    far: impl Iterator<Item = f64>,
    (data_lo, data_hi): (f64, f64),
) -> (f64, f64) {
    let room = 0.12 * (hi - lo);
    let (mut above, mut below) = (false, false);
    for v in far {
        above |= v > data_hi;
        below |= v < data_lo;
    }
    (
        if below { lo - room } else { lo },
        if above { hi + room } else { hi },
    )
}

/// Lines beyond the axis range, each as an arrow and its value at the top (above the range)
/// or bottom (below) right corner of the chart, in the line's colour: `(value, label, colour)`.
pub(super) fn draw_far_levels<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        plotters::coord::cartesian::Cartesian2d<
            plotters::coord::types::RangedCoordf64,
            plotters::coord::types::RangedCoordf64,
        >,
    >,
    far: &[(f64, String, RGBColor)],
    (t_end, lo, hi): (f64, f64, f64),
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    use plotters::style::text_anchor::{HPos, Pos, VPos};
    let (mut above, mut below) = (0, 0);
    for (value, label, colour) in far {
        let up = *value > hi;
        let (y, row, vpos) = if up {
            (hi, &mut above, VPos::Top)
        } else {
            (lo, &mut below, VPos::Bottom)
        };
        let offset = if up { 3 + 13 * *row } else { -3 - 13 * *row };
        *row += 1;
        let text = format!(
            "{} {label} {}",
            if up { "↑" } else { "↓" },
            crate::number::compact_number(*value, 4)
        );
        let style = ("sans-serif", 11)
            .into_font()
            .color(colour)
            .pos(Pos::new(HPos::Right, vpos));
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((t_end, y)) + Text::new(text, (-4, offset), style),
            ))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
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

/// Draws one panel; returns the horizontal pixel position (on the whole figure) of every event
/// inside the time axis, for the labels above the first panel.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    trajectory: &Trajectory,
    panel: &Panel,
    events: &[crate::figure::EventMarker],
) -> Result<Vec<(i32, String)>, String>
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
    // The axis spans the data and the reference, and the lines near them; a line far from
    // them is a marker at the edge (a bound of 0 and 2 around c_B going from 0.5 to 0.6).
    let mut lo = f64::INFINITY;
    let mut hi = f64::NEG_INFINITY;
    for v in values
        .iter()
        .chain(reference.iter().flatten())
        .filter(|v| v.is_finite())
    {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    let (data_lo, data_hi) = (lo, hi);
    let (levels, far): (Vec<_>, Vec<_>) = levels
        .into_iter()
        .partition(|(v, _, _)| !is_far(*v, data_lo, data_hi));
    for (v, _, _) in &levels {
        lo = lo.min(*v);
        hi = hi.max(*v);
    }
    // A constant signal gets a range of ±5 % of its value (±1 when it is 0), so that its
    // ticks are distinct.
    let Some((lo, hi)) = plot_range(lo, hi) else {
        unplottable(&plot_area, &panel.signal)?;
        return Ok(Vec::new());
    };
    let (lo, hi) = room_for_markers((lo, hi), far.iter().map(|(v, _, _)| *v), (data_lo, data_hi));
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| e.to_string();
    let mut chart = panel_chart(&plot_area, t_end, (lo, hi), &label)?;
    let mut entries: Vec<Entry> = Vec::new();
    let mut event_positions = Vec::new();
    // Events: thin grey dashed verticals, labelled above the first panel.
    for event in events {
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
        let (x, _) = chart.backend_coord(&(event.time, hi));
        event_positions.push((x, event.label.clone()));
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
        line = held(&line, trajectory.sample_time);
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
                // A reference changes at its event time and holds until the next.
                super::decimate::envelope(held(&points(&r), trajectory.sample_time)),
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
    let far_lines: Vec<(f64, String, RGBColor)> = far
        .iter()
        .map(|(v, style, text)| (*v, text.clone(), style_of(*style).0))
        .collect();
    draw_far_levels(&mut chart, &far_lines, (t_end, lo, hi))?;
    for (value, style, text) in levels.into_iter().chain(far) {
        let (colour, dash, gap) = style_of(style);
        let line = vec![(0.0, value), (t_end, value)];
        // A far line is shown as a marker (drawn above); it keeps its legend entry.
        if !is_far(value, data_lo, data_hi) {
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
        }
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
    draw_legend(&legend_area, &entries)?;
    Ok(event_positions)
}

/// The event labels in the strip above the first panel, each starting at its event's line, in
/// the first of [`EVENT_ROWS`] rows where it does not run into the label before it (the row
/// that ends first when none is free).
fn draw_event_labels<DB: DrawingBackend>(
    strip: &DrawingArea<DB, plotters::coord::Shift>,
    labels: &[(i32, String)],
) -> Result<(), String>
where
    DB::ErrorType: 'static,
{
    let (x0, _) = strip.get_base_pixel();
    let mut ends = [i32::MIN; EVENT_ROWS];
    for (x, label) in labels {
        let x = x - x0;
        let width = EVENT_CHAR_WIDTH * i32::try_from(label.chars().count()).unwrap_or(100);
        let row = (0..EVENT_ROWS)
            .find(|&r| ends[r] < x)
            .unwrap_or_else(|| (0..EVENT_ROWS).min_by_key(|&r| ends[r]).unwrap_or(0));
        ends[row] = x + width + 6;
        let y = 2 + EVENT_ROW_HEIGHT as i32 * row as i32;
        strip
            .draw(&PathElement::new(
                vec![(x, y + 1), (x, y + EVENT_ROW_HEIGHT as i32 - 2)],
                RGBColor(150, 150, 150).stroke_width(1),
            ))
            .map_err(|e| e.to_string())?;
        strip
            .draw(&Text::new(
                label.clone(),
                (x + 3, y),
                ("sans-serif", 11).into_font().color(&RGBColor(90, 90, 90)),
            ))
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

/// The SVG text of a figure.
pub fn figure_svg(figure: &Figure) -> Result<String, OutputError> {
    svg_text(figure).map_err(OutputError::Plot)
}

fn svg_text(figure: &Figure) -> Result<String, String> {
    let panels = figure.panels.len().max(1) as u32;
    let strip = if figure.events.is_empty() {
        0
    } else {
        EVENT_ROW_HEIGHT * EVENT_ROWS as u32 + 4
    };
    let height = TITLE_HEIGHT + strip + PANEL_HEIGHT * panels;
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
        // Event labels go in a strip above the first panel, clear of every curve.
        let (labels_strip, body) = body.split_vertically(strip);
        let areas = body.split_evenly((panels as usize, 1));
        for (k, (area, panel)) in areas.iter().zip(&figure.panels).enumerate() {
            let positions = draw_panel(area, &figure.trajectory, panel, &figure.events)?;
            if k == 0 {
                draw_event_labels(&labels_strip, &positions)?;
            }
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
    use super::{held, is_far, plot_range, room_for_markers};

    #[test]
    fn a_held_signal_changes_at_its_sample_time() {
        // A reference that is 1 from t = 2: the line is 0 until t = 2, then 1.
        let steps = held(&[(0.0, 0.0), (1.0, 0.0), (2.0, 1.0)], 1.0);
        assert_eq!(
            steps,
            vec![
                (0.0, 0.0),
                (1.0, 0.0),
                (1.0, 0.0),
                (2.0, 0.0),
                (2.0, 1.0),
                (3.0, 1.0)
            ]
        );
    }

    #[test]
    fn far_lines_leave_the_axis_to_the_data() {
        // c_B from 0.5 to 0.6 with bounds 0 and 2: both far.
        assert!(is_far(0.0, 0.5, 0.6) && is_far(2.0, 0.5, 0.6));
        // r from 0.5 to 0.8 with bounds 0.27 and 1: both near.
        assert!(!is_far(0.27, 0.5, 0.8) && !is_far(1.0, 0.5, 0.8));
        let (lo, hi) = room_for_markers((0.0, 1.0), [2.0].into_iter(), (0.1, 0.9));
        assert!(lo.abs() < 1e-12 && hi > 1.0);
    }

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
