//! Where a field of a scenario file is written: the line and column of its value, found by
//! walking the file's spanned TOML tree along the field's path (`bounds.input.u`,
//! `events[2].t`, `problem.levels[0].goals[1].range`), for messages of the form
//! `file:line:column: field …`.

use toml::Spanned;
use toml::de::{DeTable, DeValue};

/// One step of a field path: a key, then any array indices.
fn segments(field: &str) -> Vec<(&str, Vec<usize>)> {
    field
        .split('.')
        .map(|part| {
            let (key, rest) = part.split_at(part.find('[').unwrap_or(part.len()));
            let indices = rest
                .split(['[', ']'])
                .filter(|s| !s.is_empty())
                .filter_map(|s| s.parse().ok())
                .collect();
            (key, indices)
        })
        .collect()
}

/// 1-based line and column (in characters) of byte `offset` of `text`.
pub(crate) fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[start..].chars().count() + 1)
}

/// Line and column of the value of `field` in `text`, or of the deepest part of its path that
/// the file writes (a missing key: where its table is); `None` when the file does not parse
/// or writes none of it.
pub(crate) fn locate(text: &str, field: &str) -> Option<(usize, usize)> {
    let root = DeTable::parse(text).ok()?;
    let mut table: &DeTable<'_> = root.get_ref();
    let mut found: Option<usize> = None;
    let parts = segments(field);
    for (k, (key, indices)) in parts.iter().enumerate() {
        let Some(value) = table.get(*key) else {
            break;
        };
        let mut value: &Spanned<DeValue<'_>> = value;
        found = Some(value.span().start);
        for &i in indices {
            match value.get_ref() {
                DeValue::Array(items) if i < items.len() => {
                    value = &items[i];
                    found = Some(value.span().start);
                }
                _ => return found.map(|o| line_column(text, o)),
            }
        }
        match value.get_ref() {
            DeValue::Table(t) => table = t,
            _ if k + 1 < parts.len() => break,
            _ => {}
        }
    }
    found.map(|o| line_column(text, o))
}

#[cfg(test)]
mod tests {
    use super::locate;

    const TEXT: &str = "name = \"x\"\n[bounds.input]\nu = [20.0, 80.0]\n\n[[events]]\nt = 1.0\n[[events]]\nt = -3.0\n[problem]\nlevels = [{ goals = [{ name = \"a\" }, { name = \"b\", range = [1, 2] }] }]\n";

    #[test]
    fn fields_are_found_at_their_values() {
        assert_eq!(locate(TEXT, "bounds.input.u"), Some((3, 5)));
        assert_eq!(locate(TEXT, "events[1].t"), Some((8, 5)));
        assert_eq!(
            locate(TEXT, "problem.levels[0].goals[1].range"),
            Some((10, 60))
        );
        // A key the file does not write: where the deepest written part of its path is.
        assert_eq!(
            locate(TEXT, "bounds.input.v").map(|(line, _)| line),
            Some(2)
        );
        assert_eq!(locate(TEXT, "nothing.here"), None);
        assert_eq!(locate("not = [toml", "not"), None);
    }
}
