//! Timestamps: every time in terrabench is an `i64` count of nanoseconds. Conversions
//! from seconds live here, in one place, so importers and protocols round the same way.

/// Nanoseconds per second.
pub const NS_PER_S: i64 = 1_000_000_000;

/// Converts seconds to nanoseconds, rounding half away from zero.
pub fn seconds_to_ns(seconds: f64) -> i64 {
    (seconds * NS_PER_S as f64).round() as i64
}

/// Converts nanoseconds to seconds (for display and summaries only).
pub fn ns_to_seconds(ns: i64) -> f64 {
    ns as f64 / NS_PER_S as f64
}

/// Nominal sample period of a rate, in nanoseconds.
pub fn period_ns(rate_hz: f64) -> i64 {
    seconds_to_ns(1.0 / rate_hz)
}

/// Parses a decimal number of seconds (as written in a CSV) to nanoseconds.
///
/// Plain decimals (`-12.345678901234`) are converted exactly from their digits, rounding
/// half away from zero at the nanosecond, so `0.06666666666666667` becomes `66666667`
/// with no binary floating-point detour. Other spellings (`1.6e9`) go through `f64`.
/// Returns `None` for text that is not a finite number or overflows `i64` nanoseconds.
pub fn parse_seconds_to_ns(text: &str) -> Option<i64> {
    let bytes = text.as_bytes();
    let (negative, digits) = match bytes.first()? {
        b'-' => (true, &bytes[1..]),
        b'+' => (false, &bytes[1..]),
        _ => (false, bytes),
    };
    if digits.is_empty() {
        return None;
    }
    let point = digits.iter().position(|&b| b == b'.');
    let (int_part, frac_part) = match point {
        Some(p) => (&digits[..p], &digits[p + 1..]),
        None => (digits, &digits[digits.len()..]),
    };
    let plain = (!int_part.is_empty() || !frac_part.is_empty())
        && int_part.iter().all(u8::is_ascii_digit)
        && frac_part.iter().all(u8::is_ascii_digit);
    if !plain {
        let value: f64 = text.parse().ok()?;
        let ns = value * NS_PER_S as f64;
        return (value.is_finite() && ns.abs() < i64::MAX as f64).then(|| ns.round() as i64);
    }
    let mut whole: i64 = 0;
    for &d in int_part {
        whole = whole.checked_mul(10)?.checked_add(i64::from(d - b'0'))?;
    }
    let mut ns = whole.checked_mul(NS_PER_S)?;
    let mut scale = NS_PER_S / 10;
    for &d in frac_part.iter().take(9) {
        ns += i64::from(d - b'0') * scale;
        scale /= 10;
    }
    if frac_part.len() > 9 && frac_part[9] >= b'5' {
        ns = ns.checked_add(1)?;
    }
    Some(if negative { -ns } else { ns })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_plain_decimals_exactly() {
        assert_eq!(parse_seconds_to_ns("0.0"), Some(0));
        assert_eq!(parse_seconds_to_ns("0.02"), Some(20_000_000));
        assert_eq!(parse_seconds_to_ns("0.06666666666666667"), Some(66_666_667));
        assert_eq!(
            parse_seconds_to_ns("41.660000000000004"),
            Some(41_660_000_000)
        );
        assert_eq!(parse_seconds_to_ns("-1.5"), Some(-1_500_000_000));
        assert_eq!(parse_seconds_to_ns("12"), Some(12_000_000_000));
        assert_eq!(parse_seconds_to_ns(".5"), Some(500_000_000));
        assert_eq!(parse_seconds_to_ns("0.0000000005"), Some(1));
        assert_eq!(parse_seconds_to_ns("0.0000000004999"), Some(0));
    }

    #[test]
    fn parses_scientific_through_f64() {
        assert_eq!(parse_seconds_to_ns("1.6e9"), Some(1_600_000_000 * NS_PER_S));
        assert_eq!(parse_seconds_to_ns("2E-3"), Some(2_000_000));
    }

    #[test]
    fn rejects_non_numbers() {
        for bad in [
            "",
            "-",
            ".",
            "abc",
            "1.2.3",
            "nan",
            "inf",
            "1e400",
            "99999999999999999999",
        ] {
            assert_eq!(parse_seconds_to_ns(bad), None, "{bad}");
        }
    }
}
