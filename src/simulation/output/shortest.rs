//! `f64` as `format!("{v}")` writes it, without `core::fmt`: the shortest digits that
//! read back as `v` (the fewest significant digits; among those, the closest to `v`) in
//! positional notation, `-0` for minus zero, `NaN`, `inf`, `-inf`.
//!
//! The digits come from [`ryu`], which finds the same shortest, closest digits, with two
//! differences handled here: its layout (`1.0`, `1e-7`, `1.5e20` where `Display` writes
//! `1`, `0.0000001`, `150000000000000000000`), and the tie between two shortest
//! candidates equally close to `v`, which ryu breaks to the even last digit and `Display`
//! upwards (`922142227234673.25`: ryu `…673.2`, `Display` `…673.3`). The test
//! `shortest_text_is_display_text` compares the two on every kind of number.

/// Append the `Display` text of `v` to `out`; `digits` is a reusable ryu buffer.
pub(crate) fn push_display(out: &mut Vec<u8>, v: f64, digits: &mut ryu::Buffer) {
    if !v.is_finite() {
        out.extend_from_slice(if v.is_nan() {
            b"NaN"
        } else if v > 0.0 {
            b"inf"
        } else {
            b"-inf"
        });
        return;
    }
    let text = digits.format_finite(v).as_bytes();
    let (negative, text) = match text.split_first() {
        Some((b'-', rest)) => (true, rest),
        _ => (false, text),
    };
    // ryu writes `d.ddd`, `0.00ddd`, `ddd0.0` or `d.ddde±x`: collect the digits and the
    // place of the decimal point among them.
    let (mantissa, exponent) = match text.iter().position(|&c| c == b'e') {
        Some(e) => (&text[..e], parse_exponent(&text[e + 1..])),
        None => (text, 0),
    };
    // At most 17 significant digits, a leading `0.`, up to 4 zeros and `.0`: 24 bytes.
    let mut buf = [0u8; 32];
    let (int, frac) = match mantissa.iter().position(|&c| c == b'.') {
        Some(p) => (&mantissa[..p], &mantissa[p + 1..]),
        None => (mantissa, &mantissa[..0]),
    };
    let len = (int.len() + frac.len()).min(buf.len());
    let split = int.len().min(len);
    buf[..split].copy_from_slice(&int[..split]);
    buf[split..len].copy_from_slice(&frac[..len - split]);
    let mut point = int.len() as i64 + exponent;
    let (mut start, mut end) = (0, len);
    while start < end && buf[start] == b'0' {
        start += 1;
        point -= 1;
    }
    while end > start && buf[end - 1] == b'0' {
        end -= 1;
    }
    if negative {
        out.push(b'-');
    }
    if start == end {
        out.push(b'0');
        return;
    }
    let n = (end - start) as i64;
    if buf[end - 1] % 2 == 0 && is_upper_tie(v.abs(), &buf[start..end], point - n) {
        // An even last digit never carries.
        buf[end - 1] += 1;
    }
    let body = &buf[start..end];
    if point <= 0 {
        out.extend_from_slice(b"0.");
        out.extend(std::iter::repeat_n(b'0', (-point) as usize));
        out.extend_from_slice(body);
    } else if point >= n {
        out.extend_from_slice(body);
        out.extend(std::iter::repeat_n(b'0', (point - n) as usize));
    } else {
        let (int, frac) = body.split_at(point as usize);
        out.extend_from_slice(int);
        out.push(b'.');
        out.extend_from_slice(frac);
    }
}

/// The exponent after ryu's `e` (`-7`, `20`).
fn parse_exponent(text: &[u8]) -> i64 {
    let (sign, digits) = match text.split_first() {
        Some((b'-', rest)) => (-1, rest),
        _ => (1, text),
    };
    sign * digits.iter().fold(0i64, |e, &d| e * 10 + i64::from(d.wrapping_sub(b'0')))
}

/// Whether `v > 0` is exactly `(D + ½)·10^e`, `D` the integer of `digits`: with
/// `v = m·2^q`, `m` odd, that is `(2D + 1)·5^e·2^(e−1)` with `2D + 1` odd, so
/// `q = e − 1` and `m = (2D + 1)·5^e` (`m·5^(−e) = 2D + 1` when `e < 0`), in exact
/// integers (an overflow means not equal: `m < 2^53`, `2D + 1 < 2·10^17`).
fn is_upper_tie(v: f64, digits: &[u8], e: i64) -> bool {
    let bits = v.to_bits();
    let (biased, fraction) = ((bits >> 52) as i64, bits & ((1 << 52) - 1));
    let (mut m, mut q) = if biased == 0 { (fraction, -1074) } else { (fraction | (1 << 52), biased - 1075) };
    if m == 0 {
        return false;
    }
    let tz = m.trailing_zeros();
    m >>= tz;
    q += i64::from(tz);
    if q != e - 1 {
        return false;
    }
    let d = digits.iter().fold(0u128, |d, &c| d * 10 + u128::from(c - b'0'));
    let odd = 2 * d + 1;
    let five = |k: i64| u32::try_from(k).ok().and_then(|k| 5u128.checked_pow(k));
    if e >= 0 {
        five(e).and_then(|p| odd.checked_mul(p)) == Some(u128::from(m))
    } else {
        five(-e).and_then(|p| u128::from(m).checked_mul(p)) == Some(odd)
    }
}

#[cfg(test)]
// The long literals are exact values (ties, neighbours of powers of two) on purpose.
#[allow(clippy::excessive_precision)]
mod tests {
    use super::*;

    fn text(v: f64) -> String {
        let mut out = Vec::new();
        push_display(&mut out, v, &mut ryu::Buffer::new());
        String::from_utf8(out).expect("ASCII")
    }

    /// SplitMix64: a reproducible stream of bit patterns without a dependency.
    fn splitmix(state: &mut u64) -> u64 {
        *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = *state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    fn same(v: f64) {
        assert_eq!(text(v), format!("{v}"), "{v:e} (bits {:#x})", v.to_bits());
    }

    #[test]
    fn shortest_text_is_display_text() {
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.1,
            0.3,
            1.0 / 3.0,
            1e-7,
            1e-5,
            1e-4,
            123456.789,
            1e15,
            1e16,
            1e17,
            1.5e20,
            922142227234673.25,
            -922142227234673.25,
            9007199254740993.0,
            f64::MAX,
            f64::MIN,
            f64::MIN_POSITIVE,
            f64::EPSILON,
            5e-324,
            -5e-324,
            2.2250738585072009e-308,
            f64::NAN,
            -f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            same(v);
        }
        // `SHORTEST_CHECKS=20000000` for a longer run by hand.
        let rounds = std::env::var("SHORTEST_CHECKS").ok().and_then(|n| n.parse().ok()).unwrap_or(200_000u64);
        let mut state = 33;
        for _ in 0..rounds {
            // Any bit pattern (every exponent, subnormals, NaNs) ...
            same(f64::from_bits(splitmix(&mut state)));
            // ... numbers of the sizes a flight writes, and round decimals among them ...
            let u = (splitmix(&mut state) >> 11) as f64 / (1u64 << 53) as f64;
            let scale = 10f64.powi((splitmix(&mut state) % 24) as i32 - 12);
            for v in [(u - 0.5) * scale, (((u - 0.5) * 1e6).round() / 1e6) * scale, (u * 1e4).round()] {
                same(v);
            }
            // ... and numbers with a short exact binary expansion, m·2^q with a full
            // mantissa and q near 0, where two shortest candidates tie most often.
            let m = (splitmix(&mut state) >> 11) | (1 << 52);
            let q = (splitmix(&mut state) % 24) as i32 - 20;
            same(m as f64 * 2f64.powi(q));
            same(-(m as f64) * 2f64.powi(q));
        }
        // Every power of ten and its neighbours.
        for k in -320..=308 {
            let p: f64 = format!("1e{k}").parse().expect("a number");
            for v in [p, f64::from_bits(p.to_bits() + 1), f64::from_bits(p.to_bits() - 1)] {
                same(v);
            }
        }
    }

    #[test]
    fn an_exact_tie_between_two_shortest_candidates_goes_up() {
        // 922142227234673.25 is exact (a multiple of 2^-2): ...673.2 and ...673.3 are
        // both 16 digits and read back as it, equally far.
        assert!(is_upper_tie(922142227234673.25, b"9221422272346732", -1));
        assert!(!is_upper_tie(922142227234673.25, b"9221422272346734", -1));
        assert!(!is_upper_tie(922142227234673.5, b"9221422272346734", -1));
        assert_eq!(text(922142227234673.25), "922142227234673.3");
    }
}
