//! Standard output and standard error that tolerate a closed pipe or a full device
//! (`strata run … | head -1`, `2>/dev/full`): a reader that stops early is not an error worth a
//! panic or a message. Every line the binary prints goes through these functions.

use std::io::Write as _;

/// Writes one line to standard output, ignoring a closed or full stream.
pub fn say(line: &str) {
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{line}");
    let _ = out.flush();
}

/// Writes one line to standard error, ignoring a closed or full stream.
pub fn warn(line: &str) {
    let mut err = std::io::stderr().lock();
    let _ = writeln!(err, "{line}");
    let _ = err.flush();
}
