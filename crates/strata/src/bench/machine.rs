//! The machine a benchmark ran on, recorded beside its numbers.

use std::time::{SystemTime, UNIX_EPOCH};

/// What the numbers of a report were measured on.
#[derive(Debug, Clone, PartialEq)]
pub struct Machine {
    /// CPU model (`model name` of `/proc/cpuinfo`; `unknown` elsewhere).
    pub cpu: String,
    /// Threads available to the process.
    pub cores: usize,
    /// Operating system and architecture, e.g. `linux x86_64`.
    pub os: String,
    /// strata's version.
    pub version: String,
    /// Whether this is an optimised build (timings of a debug build mean little).
    pub release_build: bool,
    /// UTC date of the measurement, `YYYY-MM-DD`.
    pub date: String,
}

impl Machine {
    /// The machine this process runs on, now.
    pub fn detect() -> Self {
        let cpu = std::fs::read_to_string("/proc/cpuinfo")
            .ok()
            .and_then(|text| {
                text.lines()
                    .find(|l| l.starts_with("model name"))
                    .and_then(|l| l.split_once(':'))
                    .map(|(_, v)| v.trim().to_string())
            })
            .unwrap_or_else(|| "unknown".into());
        let seconds = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        Self {
            cpu,
            cores: std::thread::available_parallelism().map_or(1, |n| n.get()),
            os: format!("{} {}", std::env::consts::OS, std::env::consts::ARCH),
            version: env!("CARGO_PKG_VERSION").into(),
            release_build: !cfg!(debug_assertions),
            date: civil_date(seconds),
        }
    }
}

/// `YYYY-MM-DD` of a Unix time (UTC), by the days-to-civil algorithm of H. Hinnant's
/// "chrono-compatible low-level date algorithms" (a date crate for one line is not worth it).
fn civil_date(unix_seconds: u64) -> String {
    let z = (unix_seconds / 86_400) as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let day = doy - (153 * mp + 2) / 5 + 1;
    let month = if mp < 10 { mp + 3 } else { mp - 9 };
    let year = yoe + era * 400 + i64::from(month <= 2);
    format!("{year:04}-{month:02}-{day:02}")
}

#[cfg(test)]
mod tests {
    use super::civil_date;

    #[test]
    fn dates_of_known_unix_times() {
        assert_eq!(civil_date(0), "1970-01-01");
        assert_eq!(civil_date(951_782_400), "2000-02-29");
        assert_eq!(civil_date(1_798_675_200), "2026-12-31");
        assert_eq!(civil_date(1_798_761_599), "2026-12-31");
        assert_eq!(civil_date(1_798_761_600), "2027-01-01");
    }
}
