//! Robustness and tuning campaigns: one scenario, many variants (plant parameters, noise
//! seeds, any scalar key), run in parallel with results that do not depend on the number of
//! threads (SPEC B.6: the 64 extreme plants of Table 1).

mod output;
mod run;
mod spec;

pub use output::{sweep_csv, sweep_csv_header, sweep_csv_row, sweep_json, sweep_svg};
pub use run::{SegmentOffset, SweepRun, collect_variant, run_sweep, run_variant};
pub use spec::{MAX_VARIANTS, Sweep, Variant, describe_values, with_keys};
