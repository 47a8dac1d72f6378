//! How numbers are written in messages and tables, shared by every command: plain
//! decimal for ordinary magnitudes, exponent form for the very large and very small (a
//! message never prints 309 digits of `f64::MAX`).

/// `v` for a message: Rust's shortest round-trip decimal (`0.25`, `1500`) for
/// `10⁻⁴ ≤ |v| < 10⁷` and for 0, non-finite values as `NaN`/`inf`, and the exponent form
/// otherwise (`1.7976931348623157e308`, `1e-300`).
pub fn number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

#[cfg(test)]
mod tests {
    use super::number;

    #[test]
    fn ordinary_magnitudes_are_plain_and_extremes_use_the_exponent() {
        assert_eq!(number(0.25), "0.25");
        assert_eq!(number(1500.0), "1500");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(1e-4), "0.0001");
        assert_eq!(number(9_999_999.0), "9999999");
        assert_eq!(number(1e7), "1e7");
        assert_eq!(number(-2e-5), "-2e-5");
        assert_eq!(number(f64::MAX), "1.7976931348623157e308");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(f64::INFINITY), "inf");
    }
}
