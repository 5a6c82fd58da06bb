//! `[low, high]` in a scenario file: exactly two numbers. serde's `[f64; 2]` reads the first two
//! elements of a longer array and drops the rest, so `u = [20, 50, 80]` would run as
//! `[20, 50]`; this type refuses it with the parser's line and column.

use std::fmt;

use serde::de::{self, Deserialize, Deserializer, IgnoredAny, SeqAccess, Visitor};

/// Two numbers written as a TOML array of exactly two elements.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Pair(pub [f64; 2]);

struct PairVisitor;

impl<'de> Visitor<'de> for PairVisitor {
    type Value = Pair;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "a [low, high] array of exactly two numbers")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Pair, A::Error> {
        let low = seq
            .next_element::<f64>()?
            .ok_or_else(|| de::Error::invalid_length(0, &self))?;
        let high = seq
            .next_element::<f64>()?
            .ok_or_else(|| de::Error::invalid_length(1, &self))?;
        let mut extra = 0;
        while seq.next_element::<IgnoredAny>()?.is_some() {
            extra += 1;
        }
        if extra > 0 {
            return Err(de::Error::invalid_length(2 + extra, &self));
        }
        Ok(Pair([low, high]))
    }
}

impl<'de> Deserialize<'de> for Pair {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        deserializer.deserialize_seq(PairVisitor)
    }
}

#[cfg(test)]
mod tests {
    use std::collections::BTreeMap;

    use super::Pair;

    fn parse(text: &str) -> Result<BTreeMap<String, Pair>, String> {
        toml::from_str(text).map_err(|e| e.to_string())
    }

    #[test]
    fn exactly_two_numbers_are_accepted() {
        assert_eq!(parse("u = [20, 50.5]").unwrap()["u"], Pair([20.0, 50.5]));
        for bad in [
            "u = [20, 50, 80]",
            "u = [20]",
            "u = []",
            "u = [0, 100, \"junk\"]",
        ] {
            let message = parse(bad).expect_err(bad);
            assert!(
                message.contains("exactly two numbers") || message.contains("invalid type"),
                "{bad}: {message}"
            );
        }
        assert!(
            parse("u = [20, 50, 80]")
                .unwrap_err()
                .contains("invalid length 3")
        );
    }
}
