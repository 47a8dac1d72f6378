//! The robustness proptest suite for campaigns: random grid arguments, sweeps and output
//! folder states. Each property states its expectation from an independent computation
//! (exact integer products, a count in floating point, the folder's bytes before).

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use proptest::prelude::*;
use rotor_ftc::campaign::grid::{self, GridError, MAX_RUNS, MAX_SETTINGS};
use rotor_ftc::campaign::{check_sweeps, CampaignError};
use rotor_ftc::files::{Inputs, OutputDir, KIND_FILE, LOCK_FILE, MANIFEST_FILE};

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(256))]

    /// Ranges of any step, down to subnormal: refused when the count exceeds the bound,
    /// otherwise exactly the count computed here, distinct, inside `[a, b]`.
    #[test]
    fn ranges_never_wrap_and_give_their_count(a in 0.0..1.0f64, width in 0.0..1.0f64, exp in -320i32..1, mant in 1.0..10.0f64) {
        let b = (a + width).min(1.0);
        let step = mant * 10f64.powi(exp);
        prop_assume!(step > 0.0 && step.is_finite());
        let text = format!("{a}:{b}:{step}");
        let expected = ((b - a) / step + 1e-9).floor() + 1.0;
        match grid::parse_values("--alpha", &text, 0.0, 1.0) {
            Ok(v) => {
                prop_assert!(expected <= MAX_RUNS as f64);
                prop_assert_eq!(v.len() as f64, expected);
                prop_assert!(v.iter().all(|x| (0.0..=1.0).contains(x) && *x >= a - 1e-12 && *x <= b));
                let mut s = v.clone();
                s.sort_by(f64::total_cmp);
                prop_assert!(s.windows(2).all(|w| w[0] < w[1]));
            }
            Err(e) => {
                // Too many values, or values that coincide once rounded to 12 decimals.
                let msg = e.to_string();
                prop_assert!(expected > MAX_RUNS as f64 || msg.contains("each value once"), "{}: {}", text, msg);
            }
        }
    }

    /// The size check agrees with the exact product in 128-bit integers.
    #[test]
    fn grid_size_is_exact_or_refused(settings in 1usize..2000, seeds in 1usize..usize::MAX, rotors in 1usize..64, alphas in 1usize..usize::MAX, onsets in 1usize..10) {
        let exact = settings as u128 * seeds as u128 * (1 + rotors as u128 * alphas as u128 * onsets as u128);
        match grid::check_size(settings, seeds, rotors, alphas, onsets) {
            Ok(t) => {
                prop_assert!(settings <= MAX_SETTINGS);
                prop_assert_eq!(t as u128, exact);
                prop_assert!(t <= MAX_RUNS);
            }
            Err(GridError::TooLarge { .. }) => prop_assert!(exact > MAX_RUNS as u128 || settings > MAX_SETTINGS),
            Err(e) => prop_assert!(false, "{}", e),
        }
    }

    /// Seeds: only `A:B`, at most `MAX_RUNS` of them; a bare number is always refused.
    #[test]
    fn seeds_are_a_range_or_refused(a in any::<u64>(), span in prop_oneof![0u64..10, any::<u64>()]) {
        let b = a.saturating_add(span);
        match grid::parse_seeds(&format!("{a}:{b}")) {
            Ok(v) => {
                prop_assert!(b - a < MAX_RUNS as u64);
                prop_assert_eq!(v.len() as u64, b - a + 1);
                prop_assert_eq!((v[0], v[v.len() - 1]), (a, b));
            }
            Err(_) => prop_assert!(b - a >= MAX_RUNS as u64),
        }
        prop_assert!(grid::parse_seeds(&a.to_string()).is_err());
    }

    /// Sweeps are refused exactly when a key repeats, a value repeats within a key, or
    /// the key is one the grid sets itself.
    #[test]
    fn sweeps_with_repeats_or_grid_keys_are_refused(
        sweeps in proptest::collection::vec(
            (prop::sample::select(vec!["duration", "noise.velocity", "seed", "fault", "mismatch.factor"]),
             proptest::collection::vec(prop::sample::select(vec!["1", "2", "0.5", " 2"]), 1..4)),
            0..4)
    ) {
        let sweeps: Vec<(String, Vec<String>)> =
            sweeps.into_iter().map(|(k, v)| (k.to_string(), v.into_iter().map(String::from).collect())).collect();
        let mut keys: Vec<&str> = sweeps.iter().map(|(k, _)| k.as_str()).collect();
        let grid_key = keys.iter().any(|k| *k == "seed" || *k == "fault");
        keys.sort();
        let repeated_key = keys.windows(2).any(|w| w[0] == w[1]);
        let repeated_value = sweeps.iter().any(|(_, v)| {
            let mut t: Vec<&str> = v.iter().map(|s| s.trim()).collect();
            t.sort();
            t.windows(2).any(|w| w[0] == w[1])
        });
        let result = check_sweeps(&sweeps);
        prop_assert_eq!(result.is_err(), grid_key || repeated_key || repeated_value, "{:?}", sweeps);
        if let Err(e) = result {
            let is_set_argument = matches!(e, CampaignError::Argument { argument: "--set", .. });
            prop_assert!(is_set_argument, "{:?}", e);
        }
    }
}

static CASE: AtomicU64 = AtomicU64::new(0);

fn folder() -> PathBuf {
    let d = std::env::temp_dir().join(format!(
        "rotor-ftc-robust-grids-{}-{}",
        std::process::id(),
        CASE.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut v: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap())
        .map(|e| (e.file_name().to_string_lossy().into_owned(), std::fs::read(e.path()).unwrap()))
        .collect();
    v.sort();
    v
}

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(96))]

    /// Any folder state: a refusal changes nothing; an acceptance keeps every user file
    /// (a temporary-looking file included unless the folder was already rotor-ftc's)
    /// and marks the folder as the command's.
    #[test]
    fn a_refused_folder_is_unchanged_and_an_accepted_one_keeps_the_users_files(
        user_file in any::<bool>(),
        temp_like in any::<bool>(),
        ours in prop::sample::select(vec![None, Some(""), Some("summary.json\n")]),
        kind in prop::sample::select(vec![None, Some("simulate"), Some("campaign")]),
        wanted in prop::sample::select(vec!["simulate", "campaign"]),
        summary in any::<bool>(),
        force in any::<bool>(),
    ) {
        let d = folder();
        if user_file { std::fs::write(d.join("notes.txt"), "mine").unwrap(); }
        if temp_like { std::fs::write(d.join(".rotor-ftc-tmp.1.2.draft"), "draft").unwrap(); }
        if let Some(m) = ours { std::fs::write(d.join(MANIFEST_FILE), m).unwrap(); }
        if let Some(k) = kind { std::fs::write(d.join(KIND_FILE), k).unwrap(); }
        if summary { std::fs::write(d.join("summary.json"), "{}").unwrap(); }
        let before = snapshot(&d);
        let was_ours = ours.is_some();
        let other_kind = kind.is_some_and(|k| k != wanted);
        let listed = |n: &str| ours.is_some_and(|m| m.lines().any(|l| l == n));
        let foreign = user_file || (temp_like && !was_ours) || (summary && !listed("summary.json"));
        let result = OutputDir::prepare_for(&d, wanted, Inputs::default(), force);
        prop_assert_eq!(result.is_err(), other_kind || (foreign && !force), "{:?}", result.as_ref().err());
        match result {
            Err(_) => prop_assert_eq!(snapshot(&d), before),
            Ok(dir) => {
                drop(dir);
                let after = snapshot(&d);
                for (name, bytes) in &before {
                    let kept = after.iter().any(|(n, b)| n == name && (b == bytes || name == KIND_FILE));
                    let removable = name.starts_with(".rotor-ftc-tmp.") && was_ours;
                    prop_assert!(kept || removable, "{} lost", name);
                }
                prop_assert!(after.iter().any(|(n, b)| n == KIND_FILE && b == wanted.as_bytes()));
                prop_assert!(after.iter().any(|(n, _)| n == LOCK_FILE));
            }
        }
        let _ = std::fs::remove_dir_all(&d);
    }
}
