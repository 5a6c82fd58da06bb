//! Output writers: a trajectory as CSV, a run's summary as JSON, a figure as SVG. Each writes
//! to any [`std::io::Write`]; where the bytes go (a file written atomically, a buffer, a
//! socket) is the caller's policy. A campaign's and a benchmark's writers live beside their
//! types (`sweep`, `bench`), which sit above this module and share its SVG helpers.

mod comparison_svg;
mod csv;
mod decimate;
mod error;
mod summary;
mod svg;

pub use comparison_svg::comparison_svg;
pub use csv::{
    Column, CsvStream, read_trajectory_csv, trajectory_columns, trajectory_csv,
    write_trajectory_csv,
};
pub use decimate::MAX_POINTS_PER_LINE;
pub use error::OutputError;
pub use summary::{RunSummary, summary_json, write_summary_json};
pub(crate) use svg::{Entry, LEGEND_WIDTH, draw_legend, panel_chart, plot_range, unplottable};
pub use svg::{figure_svg, write_figure_svg};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::HoldController;
    use crate::figure::Figure;
    use crate::plants::{PlantKind, PlantSpec};
    use crate::problem::Bounds;
    use crate::sim::{Simulation, Summary};

    fn run() -> (crate::sim::Trajectory, Bounds) {
        let plant = PlantSpec::new(PlantKind::TwoTank).build().unwrap();
        let bounds = Bounds::unbounded(plant.info());
        let sim = Simulation::new(plant, vec![80.0, 0.0], vec![20.0], 3)
            .unwrap()
            .with_reference("y2", 30.0)
            .unwrap();
        let mut hold = HoldController::new(vec![20.0]).unwrap();
        (sim.run(&mut hold).trajectory, bounds)
    }

    #[test]
    fn the_columns_are_the_csv_columns_with_the_same_numbers() {
        let (trajectory, _) = run();
        let csv = trajectory_csv(&trajectory);
        let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
        let columns = trajectory_columns(&trajectory);
        let names: Vec<&str> = columns.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, header);
        for (row, line) in csv.lines().skip(1).enumerate() {
            for ((name, column), cell) in columns.iter().zip(line.split(',')) {
                match column {
                    Column::Numbers(values) if !name.ends_with("_us") => {
                        let v = values[row];
                        let read = if cell.is_empty() {
                            f64::NAN
                        } else {
                            cell.parse().unwrap()
                        };
                        assert!(
                            v.to_bits() == read.to_bits() || (v.is_nan() && read.is_nan()),
                            "{name}"
                        );
                    }
                    Column::Numbers(_) => {}
                    Column::Statuses(s) => assert_eq!(s[row].as_str(), cell),
                }
            }
        }
    }

    #[test]
    fn the_streamed_csv_is_byte_for_byte_the_recorded_one_even_when_diagnostics_appear_late() {
        let (mut trajectory, _) = run();
        // Diagnostics that appear at the second and the third step, in another order there.
        trajectory.steps[1].diagnostics = vec![("a", 1.0)];
        trajectory.steps[2].diagnostics = vec![("b", 2.5), ("a", f64::NAN)];
        let mut stream = CsvStream::new(&trajectory.info);
        let mut body = Vec::new();
        for step in &trajectory.steps {
            stream.push(&mut body, step).unwrap();
        }
        let mut streamed = Vec::new();
        stream.finish(body.as_slice(), &mut streamed).unwrap();
        let recorded = trajectory_csv(&trajectory);
        assert!(recorded.lines().next().unwrap().ends_with(",diag.a,diag.b"));
        assert_eq!(String::from_utf8(streamed).unwrap(), recorded);
    }

    #[test]
    fn the_figure_of_a_long_run_stays_small() {
        let plant = PlantSpec::new(PlantKind::TwoTank).build().unwrap();
        let bounds = Bounds::unbounded(plant.info());
        let steps = 60_000;
        let sim = Simulation::new(plant, vec![80.0, 0.0], vec![20.0], steps).unwrap();
        let mut hold = HoldController::new(vec![20.0]).unwrap();
        let trajectory = sim.run(&mut hold).trajectory;
        let svg = figure_svg(&Figure::standard("long", "long", trajectory, &bounds, &[])).unwrap();
        // Three lines (two levels, the valve drawn as steps: 240 000 points in all, about 2 MB
        // drawn as they are) of at most 8192 points each, under 20 bytes a point, and the frame.
        assert_eq!(MAX_POINTS_PER_LINE, 8192);
        assert!(svg.len() < 700_000, "{} bytes", svg.len());
        assert!(svg.ends_with("</svg>\n") || svg.ends_with("</svg>"));
    }

    #[test]
    fn the_three_writers_write_to_any_writer() {
        let (trajectory, bounds) = run();
        let mut csv = Vec::new();
        write_trajectory_csv(&mut csv, &trajectory).unwrap();
        let csv = String::from_utf8(csv).unwrap();
        let mut lines = csv.lines();
        assert_eq!(
            lines.next(),
            Some(
                "t,x.y1,x.y2,y.y1,y.y2,u.u,ref.y1,ref.y2,status,iterations,compute_us,feedback_us,preparation_us"
            )
        );
        assert!(lines.next().unwrap().starts_with("0,80,0,80,0,20,,30,"));
        assert_eq!(csv.lines().count(), 4);
        let summary = Summary::of(&trajectory, &bounds);
        let mut json = Vec::new();
        let document = RunSummary {
            scenario: "s",
            description: "d",
            controller: "hold",
            trajectory: &trajectory,
            summary: &summary,
            error: None,
        };
        write_summary_json(&mut json, &document).unwrap();
        let json = String::from_utf8(json).unwrap();
        assert!(json.contains("\"completed\": true"));
        assert!(json.contains("\"plant\": \"two_tank\""));
        let figure = Figure::standard("plot", "title", trajectory, &bounds, &[]);
        let mut svg = Vec::new();
        write_figure_svg(&mut svg, &figure).unwrap();
        assert!(String::from_utf8(svg).unwrap().starts_with("<svg"));
    }
}
