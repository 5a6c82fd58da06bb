//! The largest sizes a scenario file may ask for, checked before anything is allocated, so
//! that any input runs in bounded memory and time; and the cap on user text quoted in messages.
//! The limits are listed in docs/problem.md ("Limits").

use super::ScenarioError;

/// Longest accepted run, in samples (a typo in `duration` must not allocate gigabytes).
pub const MAX_STEPS: usize = 10_000_000;
/// Largest prediction horizon N2, samples.
pub const MAX_PREDICTION_HORIZON: usize = 10_000;
/// Largest control horizon Nu, free moves per input.
pub const MAX_CONTROL_HORIZON: usize = 1_000;
/// Largest GA population M.
pub const MAX_POPULATION: usize = 10_000;
/// Largest number of GA generations per step.
pub const MAX_GENERATIONS: usize = 100_000;
/// Largest grid of `grid_points` and `grid_comparison_points`.
pub const MAX_GRID_POINTS: usize = 1_000_000;
/// Largest `max_iterations` of EPSAC and NMPC, per step.
pub const MAX_ITERATIONS: usize = 10_000;
/// Largest number of `[[events]]`.
pub const MAX_EVENTS: usize = 100_000;
/// Largest estimated work of a run: samples × N2 × model predictions per step, in model steps.
pub const MAX_WORK: u64 = 10_000_000_000;
/// Most errors of one file reported at once.
pub const MAX_REPORTED_ERRORS: usize = 20;
/// Most characters of user text quoted in a message.
pub const MAX_QUOTED_CHARS: usize = 200;

/// Most PANOC iterations per sample of NMPC's cross-check backend (its iterations are much
/// cheaper than an SQP iteration).
pub const MAX_PANOC_ITERATIONS: usize = 1_000_000;

/// `value` of `field` as a size ≤ `limit`, or an error naming the field, the value and the limit.
pub(crate) fn at_most(value: usize, limit: usize, field: &str) -> Result<usize, ScenarioError> {
    if value <= limit {
        Ok(value)
    } else {
        Err(ScenarioError::invalid(
            field,
            format!("{value} is above the limit of {limit}"),
            format!("at most {limit} (see Limits in docs/problem.md)"),
        ))
    }
}

/// `text` cut to at most [`MAX_QUOTED_CHARS`] characters, with an ellipsis where it was cut.
pub fn quote(text: &str) -> String {
    quote_around(text, 0)
}

/// `text` cut to a window of at most [`MAX_QUOTED_CHARS`] characters around the character
/// `column` (0-based), with an ellipsis on each side that was cut.
pub fn quote_around(text: &str, column: usize) -> String {
    let total = text.chars().count();
    if total <= MAX_QUOTED_CHARS {
        return text.to_string();
    }
    let start = column
        .saturating_sub(MAX_QUOTED_CHARS / 2)
        .min(total - MAX_QUOTED_CHARS);
    let end = start + MAX_QUOTED_CHARS;
    let mut out = String::new();
    if start > 0 {
        out.push('…');
    }
    out.extend(text.chars().skip(start).take(MAX_QUOTED_CHARS));
    if end < total {
        out.push('…');
    }
    out
}

/// The TOML parser's message with every line cut to [`MAX_QUOTED_CHARS`] characters: the quoted
/// source line and its caret line around `column` (0-based, in characters), other lines from
/// their start. The line and column part stays whole.
pub(crate) fn parse_message(message: &str, column: usize) -> String {
    plain(message)
        .lines()
        .map(|line| {
            if line.chars().count() <= MAX_QUOTED_CHARS {
                return line.to_string();
            }
            match line.find("| ") {
                Some(gutter) if line[..gutter].trim().chars().all(|c| c.is_ascii_digit()) => {
                    let (head, body) = line.split_at(gutter + 2);
                    format!("{head}{}", quote_around(body, column))
                }
                _ => quote(line),
            }
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// Words of serde and of the TOML parser that name this program's internals, and what they
/// mean in the scenario file.
const PLAIN: [(&str, &str); 10] = [
    (
        "data did not match any variant of untagged enum ParameterValue",
        "expected a number, or \"+\", \"-\" or \"nominal\" for a parameter with a published uncertainty",
    ),
    (
        "data did not match any variant of untagged enum UncertaintyValue",
        "expected a half-width d (a number) or an interval [low, high]",
    ),
    (
        "data did not match any variant of untagged enum PerInput",
        "expected a number, or one number per input by name: { NAME = value }",
    ),
    (
        "data did not match any variant of untagged enum SetpointValue",
        "expected a number or \"reference\"",
    ),
    (
        " as i128, expected any valid TOML value",
        " is outside the range of a 64-bit integer (-9223372036854775808 to 9223372036854775807)",
    ),
    ("expected i64", "expected an integer"),
    ("expected u64", "expected an integer ≥ 0"),
    ("expected usize", "expected an integer ≥ 0"),
    ("expected f64", "expected a number"),
    ("expected a boolean", "expected true or false"),
];

/// `message` with serde's and the parser's internal names said in the file's terms.
pub(crate) fn plain(message: &str) -> String {
    let mut text = message.to_string();
    for (internal, meaning) in PLAIN {
        text = text.replace(internal, meaning);
    }
    text
}

/// Checks the estimated work of a run, `samples × horizon × evaluations` model steps, against
/// [`MAX_WORK`], with checked multiplication.
pub(crate) fn check_work(
    samples: usize,
    horizon: usize,
    evaluations: u64,
) -> Result<(), ScenarioError> {
    let work = u64::try_from(samples)
        .ok()
        .and_then(|s| s.checked_mul(u64::try_from(horizon).ok()?))
        .and_then(|w| w.checked_mul(evaluations));
    match work {
        Some(w) if w <= MAX_WORK => Ok(()),
        _ => Err(ScenarioError::invalid(
            "controller",
            format!(
                "the run would take about {} model steps ({samples} samples × N2 = {horizon} × {evaluations} predictions per step)",
                work.map_or_else(
                    || "more than 2^64".to_string(),
                    |w| format!("{:.1e}", w as f64)
                )
            ),
            format!(
                "at most {:.0e} model steps (see Limits in docs/problem.md): reduce duration, prediction_horizon, population × generations, grid_points, max_iterations or panoc_max_iterations, or lift this limit for a long run on purpose (strata run --allow-large)",
                MAX_WORK as f64
            ),
        )),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quote_keeps_short_text_and_cuts_long_text_around_the_column() {
        assert_eq!(quote("abc"), "abc");
        let long = "x".repeat(1000) + "HERE" + &"y".repeat(1000);
        let cut = quote_around(&long, 1000);
        assert!(cut.contains("HERE"));
        assert!(cut.starts_with('…') && cut.ends_with('…'));
        assert_eq!(cut.chars().count(), MAX_QUOTED_CHARS + 2);
        assert!(quote(&long).starts_with("xxx"));
    }

    #[test]
    fn work_overflow_is_an_error() {
        assert!(check_work(usize::MAX, usize::MAX, u64::MAX).is_err());
        assert!(check_work(1000, 10, 200).is_ok());
        assert!(check_work(1_000_000, 10_000, 10_000).is_err());
    }
}
