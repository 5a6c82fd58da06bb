//! `bench.svg`: the per-step time of each controller against the prediction horizon `N2`
//! (median over the timed loops, with its p95 as a thin line above it).

use plotters::prelude::*;

use super::BenchReport;
use crate::io::OutputError;

const COLOURS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
];

/// The scaling curve of `report` as SVG; an error when it has no scaling points.
pub fn bench_svg(report: &BenchReport) -> Result<String, OutputError> {
    render(report).map_err(OutputError::Plot)
}

fn render(report: &BenchReport) -> Result<String, String> {
    let points = &report.scaling;
    if points.is_empty() {
        return Err("no scaling points to draw".into());
    }
    let n_max = points
        .iter()
        .map(|p| p.prediction_horizon)
        .max()
        .unwrap_or(1) as f64;
    let t_max = points
        .iter()
        .map(|p| p.step_time_us.p95 / 1e3)
        .filter(|v| v.is_finite())
        .fold(0.0_f64, f64::max)
        .max(1e-3);
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (900, 520)).into_drawing_area();
        let err = |e: DrawingAreaErrorKind<std::io::Error>| e.to_string();
        root.fill(&WHITE).map_err(err)?;
        let m = &report.machine;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Per-step time against N2 (CSTR, Nu = 3) · {} · {} threads · {}",
                    m.cpu, m.cores, m.date
                ),
                ("sans-serif", 16),
            )
            .margin(14)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..n_max * 1.04, 0.0..t_max * 1.08)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("prediction horizon N2 [samples]")
            .y_desc("controller time per step [ms] (thick: median, thin: p95)")
            .x_label_formatter(&|v| format!("{v:.0}"))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(err)?;
        for (k, controller) in report.scaling_controllers().iter().enumerate() {
            let colour = COLOURS[k % COLOURS.len()];
            let mut line: Vec<(f64, f64, f64)> = points
                .iter()
                .filter(|p| &p.controller == controller)
                .map(|p| {
                    (
                        p.prediction_horizon as f64,
                        p.step_time_us.median / 1e3,
                        p.step_time_us.p95 / 1e3,
                    )
                })
                .collect();
            line.sort_by(|a, b| a.0.total_cmp(&b.0));
            chart
                .draw_series(LineSeries::new(
                    line.iter().map(|&(n, t, _)| (n, t)),
                    colour.stroke_width(2),
                ))
                .map_err(err)?
                .label(format!("{controller} (median)"))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
            chart
                .draw_series(
                    line.iter()
                        .map(|&(n, t, _)| Circle::new((n, t), 3, colour.filled())),
                )
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    line.iter().map(|&(n, _, p)| (n, p)),
                    colour.mix(0.5).stroke_width(1),
                ))
                .map_err(err)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperLeft)
            .background_style(WHITE.mix(0.9))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(text)
}
