//! Standard output that tolerates a closed pipe (`strata run … | head -1`): a reader that
//! stops early is not an error worth a panic or a message.

use std::io::Write as _;

/// Writes one line to standard output, ignoring a closed pipe.
pub fn say(line: &str) {
    let mut out = std::io::stdout().lock();
    let _ = out.write_all(line.as_bytes());
    let _ = out.write_all(b"\n");
}
