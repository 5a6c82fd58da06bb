//! Numbers written for people: labels, the console, the report and check details.

/// `v` in a short form for labels, the console and the report: at most `digits` significant
/// digits without trailing zeros (`0.5666`, `20`, `-9000`), in exponent form outside
/// `[1e-3, 1e6)` (`1.7e308`, `2.5e-7`); `NaN`, `inf` and `-inf` as Rust writes them.
pub fn compact_number(v: f64, digits: usize) -> String {
    let digits = digits.clamp(1, 17);
    if !v.is_finite() || v == 0.0 {
        return if v == 0.0 { "0".into() } else { format!("{v}") };
    }
    let magnitude = v.abs().log10().floor();
    if (-3.0..6.0).contains(&magnitude) {
        let decimals = (digits as f64 - 1.0 - magnitude).max(0.0) as usize;
        let text = format!("{v:.decimals$}");
        let text = if text.contains('.') {
            text.trim_end_matches('0').trim_end_matches('.')
        } else {
            &text
        };
        // No "-0".
        if text == "-0" {
            "0".into()
        } else {
            text.to_string()
        }
    } else {
        let text = format!("{v:.prec$e}", prec = digits - 1);
        match text.split_once('e') {
            Some((mantissa, exponent)) if mantissa.contains('.') => format!(
                "{}e{exponent}",
                mantissa.trim_end_matches('0').trim_end_matches('.')
            ),
            _ => text,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::compact_number;

    #[test]
    fn numbers_are_short() {
        assert_eq!(compact_number(0.566_639_014_682_750_2, 4), "0.5666");
        assert_eq!(compact_number(1.7e308, 4), "1.7e308");
        assert_eq!(compact_number(1e306, 4), "1e306");
        assert_eq!(compact_number(-9000.0, 4), "-9000");
        assert_eq!(compact_number(20.0, 4), "20");
        assert_eq!(compact_number(0.8, 4), "0.8");
        assert_eq!(compact_number(2.5e-7, 4), "2.5e-7");
        assert_eq!(compact_number(0.0, 4), "0");
        assert_eq!(compact_number(-1e-20, 4), "-1e-20");
        assert_eq!(compact_number(f64::NAN, 4), "NaN");
        assert_eq!(compact_number(123_456.7, 4), "123457");
    }
}
