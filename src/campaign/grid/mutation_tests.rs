//! Tests that a plausible bug in the grid fails: the exact run order (shards and resume
//! depend on it), the last rotor and the last shard accepted, `K/N` read as written.

use super::*;

/// Settings slowest, then seed, the seed's fault-free run, then rotor, α, onset (onset
/// fastest): every position of a 1 × 2 × (1 + 2 × 2 × 2) grid written out by hand.
#[test]
fn runs_come_in_the_documented_order() {
    let grid = Grid {
        settings: combinations(&[("k".into(), vec!["a".into(), "b".into()])]),
        seeds: vec![7, 9],
        rotors: vec![1, 4],
        alphas: vec![0.2, 0.5],
        onsets: vec![8.0, 12.0],
    };
    let fault = |rotor, alpha, onset| Some(GridFault { rotor, alpha, onset });
    let mut expected = Vec::new();
    for settings in [0, 1] {
        for seed in [7, 9] {
            expected.push(RunSpec { settings, seed, fault: None });
            for f in [
                fault(1, 0.2, 8.0),
                fault(1, 0.2, 12.0),
                fault(1, 0.5, 8.0),
                fault(1, 0.5, 12.0),
                fault(4, 0.2, 8.0),
                fault(4, 0.2, 12.0),
                fault(4, 0.5, 8.0),
                fault(4, 0.5, 12.0),
            ] {
                expected.push(RunSpec { settings, seed, fault: f });
            }
        }
    }
    assert_eq!(grid.runs(), expected);
    assert_eq!(grid.len(), 36);
    assert!(!grid.is_empty());
    let no_seeds = Grid { seeds: Vec::new(), ..grid };
    assert!(no_seeds.is_empty() && no_seeds.runs().is_empty());
}

/// Shard 2/3 of 8 runs is runs 1, 4, 7 (0-based), in grid order.
#[test]
fn a_shard_takes_every_nth_run_from_its_own_offset() {
    let grid = Grid {
        settings: vec![Settings::new(Vec::new())],
        seeds: vec![1],
        rotors: vec![0],
        alphas: vec![0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7],
        onsets: vec![5.0],
    };
    let runs = grid.runs();
    let shard = parse_shard("2/3").unwrap();
    let alphas: Vec<Option<f64>> = shard.select(&runs).iter().map(|r| r.fault.map(|f| f.alpha)).collect();
    assert_eq!(alphas, vec![Some(0.1), Some(0.4), Some(0.7)]);
    assert_eq!(Shard::ALL.select(&runs), runs);
}

/// The last rotor and the last shard are allowed: `--rotors 6` of six rotors is rotor
/// index 5; `--shard N/N` is index `N − 1`, and `1/1` the whole grid.
#[test]
fn the_last_rotor_and_the_last_shard_are_accepted() {
    assert_eq!(parse_rotors("6", 6).unwrap(), vec![5]);
    assert_eq!(parse_rotors("6,1", 6).unwrap(), vec![5, 0]);
    assert_eq!(parse_rotors("1", 1).unwrap(), vec![0]);
    assert!(parse_rotors("2", 1).is_err());
    assert_eq!(parse_shard("5/5").unwrap(), Shard { index: 4, count: 5 });
    assert_eq!(parse_shard("1/1").unwrap(), Shard::ALL);
    assert_eq!(parse_shard(" 3 / 4 ").unwrap(), Shard { index: 2, count: 4 });
    assert!(parse_shard("6/5").is_err());
}

/// A range ends at `B` inclusive (within `10⁻⁹ STEP`), and a value that rounds onto an
/// earlier one is refused.
#[test]
fn ranges_include_their_end_and_refuse_repeats() {
    assert_eq!(parse_values("--alpha", "0.5:0.5:0.1", 0.0, 1.0).unwrap(), vec![0.5]);
    assert_eq!(parse_values("--alpha", "0:0.3:0.1", 0.0, 1.0).unwrap(), vec![0.0, 0.1, 0.2, 0.3]);
    assert_eq!(parse_values("--alpha", "1", 0.0, 1.0).unwrap(), vec![1.0]);
    assert_eq!(parse_values("--alpha", "0", 0.0, 1.0).unwrap(), vec![0.0]);
    let e = parse_values("--alpha", "0.2,0.2", 0.0, 1.0).unwrap_err().to_string();
    assert!(e.contains("each value once"), "{e}");
    // A range of more than a million values is refused before it is built.
    for huge in ["0:1000000:1", "0:5000000:0.5"] {
        let e = parse_values("--onset", huge, 0.0, f64::MAX).unwrap_err().to_string();
        assert!(e.contains("at most 1000000 values"), "{huge}: {e}");
    }
}

/// At most a million seeds: `1:1000000` is exactly [`MAX_RUNS`] of them and is read,
/// `1:1000001` (one more) and `0:1000000` are refused.
#[test]
fn a_million_seeds_are_the_most() {
    assert_eq!(MAX_RUNS, 1_000_000);
    let seeds = parse_seeds("1:1000000").unwrap();
    assert_eq!((seeds.len(), seeds[0], seeds[999_999]), (1_000_000, 1, 1_000_000));
    assert_eq!(parse_seeds("0:999999").unwrap().len(), 1_000_000);
    assert!(parse_seeds("1:1000001").is_err());
    assert!(parse_seeds("0:1000000").is_err());
}

/// `-0` reads as `+0` (`-0 + 0 = +0`; it would print as `-0` in the rows and labels),
/// in a list, as a range's start, and as a range's value: in `-0.9:0.3:0.3` the fourth
/// value `-0.9 + 3 · 0.3` is `-1.1 · 10⁻¹⁶` in floating point, rounded to 12 decimals
/// `-0`, written `0`.
#[test]
fn minus_zero_reads_as_plus_zero() {
    let list = parse_values("--alpha", "-0,0.5", 0.0, 1.0).unwrap();
    assert!(list[0] == 0.0 && list[0].is_sign_positive(), "{:?}", list);
    let range = parse_values("--alpha", "-0:0.2:0.1", 0.0, 1.0).unwrap();
    assert_eq!(range, vec![0.0, 0.1, 0.2]);
    assert!(range[0].is_sign_positive(), "{range:?}");
    let negative = parse_values("--x", "-0.9:0.3:0.3", -1.0, 1.0).unwrap();
    assert_eq!(negative, vec![-0.9, -0.6, -0.3, 0.0, 0.3]);
    assert!(negative[3].is_sign_positive(), "{negative:?}");
}

/// A list or a range of exactly [`MAX_RUNS`] values is read; one more is refused by
/// its count.
#[test]
fn a_list_of_a_million_values_is_the_most() {
    let list = |n: usize| (0..n).map(|k| k.to_string()).collect::<Vec<_>>().join(",");
    let values = parse_values("--onset", &list(MAX_RUNS), 0.0, f64::MAX).unwrap();
    assert_eq!((values.len(), values[MAX_RUNS - 1]), (MAX_RUNS, (MAX_RUNS - 1) as f64));
    let e = parse_values("--onset", &list(MAX_RUNS + 1), 0.0, f64::MAX).unwrap_err().to_string();
    assert!(e.contains("at most 1000000 values"), "{e}");
    let range = parse_values("--onset", "0:999999:1", 0.0, f64::MAX).unwrap();
    assert_eq!((range.len(), range[MAX_RUNS - 1]), (MAX_RUNS, 999_999.0));
    let e = parse_values("--onset", "0:1000000:1", 0.0, f64::MAX).unwrap_err().to_string();
    assert!(e.contains("at most 1000000 values"), "{e}");
}

/// A range's step must be finite *and* positive: an infinite, negative or zero step is
/// refused as malformed (not read as the start alone, or as no value).
#[test]
fn a_range_step_must_be_finite_and_positive() {
    for bad in ["0:1:inf", "0:1:-0.1", "0:1:-inf", "0:1:NaN", "0:1:0", "0:0:0"] {
        let e = parse_values("--alpha", bad, 0.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("A:B:STEP with A <= B and STEP > 0"), "{bad}: {e}");
    }
}

/// `check_size` is `settings × seeds × (1 + rotors × α × onsets)`: 2 × 3 × (1 + 4 · 5 · 6)
/// = 726; exactly [`MAX_RUNS`] runs and [`MAX_SETTINGS`] combinations are allowed, one
/// more of either is refused, and a product beyond `usize` is refused, not wrapped.
#[test]
fn check_size_counts_the_runs_and_refuses_one_past_each_limit() {
    assert_eq!(check_size(2, 3, 4, 5, 6), Ok(726));
    assert_eq!(check_size(1, 1, 0, 7, 7), Ok(1));
    assert_eq!(check_size(1, 1, 999_999, 1, 1), Ok(1_000_000));
    let too_many = check_size(1, 1, 1_000_000, 1, 1).unwrap_err().to_string();
    assert!(too_many.contains("at most 1000000 runs") && too_many.contains("= 1000001"), "{too_many}");
    assert_eq!(check_size(1000, 1, 0, 0, 0), Ok(1000));
    let combos = check_size(1001, 1, 0, 0, 0).unwrap_err().to_string();
    assert!(combos.contains("at most 1000 --set combinations"), "{combos}");
    let wrapped = check_size(1, usize::MAX, 2, 1, 1).unwrap_err().to_string();
    assert!(wrapped.contains("more than 2^64"), "{wrapped}");
}

/// A closing quote ends the quoted part: the comma after it splits again.
#[test]
fn a_closing_quote_ends_the_quoted_part() {
    assert_eq!(split_sweep("\"a,b\",c"), vec!["\"a,b\"", "c"]);
    assert_eq!(split_sweep("'x,y','z'"), vec!["'x,y'", "'z'"]);
}
