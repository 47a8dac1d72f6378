//! Property tests of the campaign's invariants over random grids and random rows:
//!
//! - **run order**: run `i` of [`Grid::runs`] is the one the documented order puts at
//!   `i` (settings slowest, seed, the seed's fault-free run, then rotor, α, onset),
//!   recomputed from the position alone;
//! - **shard partition**: for any `N`, the `N` shards partition the runs, each in grid
//!   order, and `parse_shard("K/N")` is shard `K − 1`;
//! - **resume**: a `runs.csv` holding the rows of any prefix of a shard (plus, possibly,
//!   a torn piece of the next row) resumes to exactly that prefix, and the runs still to
//!   do (those whose key is not among the rows) are exactly the rest, in order;
//! - **statistics**: [`statistics`] against a brute-force recomputation from the rows
//!   (counts by direct loops, nearest-rank percentiles from their definition "the
//!   smallest value with at least `p %` of the sample at or below it").

use std::collections::HashSet;
use std::path::PathBuf;

use proptest::prelude::*;
use rotor_ftc::campaign::files::{read_runs, row_line, RunsFile};
use rotor_ftc::campaign::grid::{combinations, parse_shard, Grid, GridFault, RunSpec, Shard};
use rotor_ftc::campaign::run::{classify, RunRow};
use rotor_ftc::campaign::stats::{poisson_upper_bound, statistics, Distribution};
use rotor_ftc::campaign::Campaign;
use rotor_ftc::simulation::scenario::Scenario;

/// Grids of 1–3 settings, 1–3 seeds, 0–3 rotors, 1–3 α, 1–2 onsets (distinct values).
fn grids() -> impl Strategy<Value = Grid> {
    (
        1..=3usize,
        prop::collection::btree_set(0..50u64, 1..=3),
        prop::collection::btree_set(0..8usize, 0..=3),
        1..=3usize,
        1..=2usize,
    )
        .prop_map(|(settings, seeds, rotors, alphas, onsets)| Grid {
            settings: combinations(&[(
                "mismatch.factor".into(),
                (0..settings).map(|k| format!("0.{}", 7 + k)).collect(),
            )]),
            seeds: seeds.into_iter().collect(),
            rotors: rotors.into_iter().collect(),
            alphas: (0..alphas).map(|k| 0.25 * k as f64).collect(),
            onsets: (0..onsets).map(|k| 8.0 + 2.0 * k as f64).collect(),
        })
}

/// The run at position `i` of the documented order, from `i` alone (mixed radix).
fn run_at(grid: &Grid, i: usize) -> RunSpec {
    let faults = grid.rotors.len() * grid.alphas.len() * grid.onsets.len();
    let per_seed = 1 + faults;
    let per_settings = grid.seeds.len() * per_seed;
    let (settings, rest) = (i / per_settings, i % per_settings);
    let (seed, k) = (grid.seeds[rest / per_seed], rest % per_seed);
    if k == 0 {
        return RunSpec { settings, seed, fault: None };
    }
    let k = k - 1;
    let (o, a, r) = (
        k % grid.onsets.len(),
        (k / grid.onsets.len()) % grid.alphas.len(),
        k / (grid.onsets.len() * grid.alphas.len()),
    );
    RunSpec {
        settings,
        seed,
        fault: Some(GridFault { rotor: grid.rotors[r], alpha: grid.alphas[a], onset: grid.onsets[o] }),
    }
}

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(64))]

    #[test]
    fn run_order_is_the_documented_one(grid in grids()) {
        let runs = grid.runs();
        prop_assert_eq!(runs.len(), grid.len());
        prop_assert_eq!(runs.len(), grid.settings.len() * grid.seeds.len()
            * (1 + grid.rotors.len() * grid.alphas.len() * grid.onsets.len()));
        for (i, r) in runs.iter().enumerate() {
            prop_assert_eq!(*r, run_at(&grid, i), "position {}", i);
        }
    }

    #[test]
    fn shards_partition_the_grid_in_order(grid in grids(), n in 1..12usize) {
        let runs = grid.runs();
        let mut owner = vec![None; runs.len()];
        for k in 1..=n {
            let shard = parse_shard(&format!("{k}/{n}")).unwrap();
            prop_assert_eq!(shard, Shard { index: k - 1, count: n });
            let selected = shard.select(&runs);
            let positions: Vec<usize> = (0..runs.len()).filter(|&i| shard.contains(i)).collect();
            prop_assert_eq!(selected.len(), positions.len());
            for (s, &i) in selected.iter().zip(&positions) {
                prop_assert_eq!(*s, runs[i]);
                prop_assert!(owner[i].is_none(), "run {} in shards {:?} and {}", i, owner[i], k);
                owner[i] = Some(k);
            }
            // Every N-th run from offset K − 1.
            prop_assert!(positions.iter().all(|&i| i % n == k - 1));
        }
        prop_assert!(owner.iter().all(Option::is_some), "a run in no shard");
        let past_the_last = format!("{}/{}", n + 1, n);
        prop_assert!(parse_shard(&past_the_last).is_err());
        let zero = format!("0/{}", n);
        prop_assert!(parse_shard(&zero).is_err());
    }

    #[test]
    fn resume_continues_exactly_where_the_file_stops(
        grid in grids(), n in 1..4usize, k in 0..4usize, done_fraction in 0.0..=1.0f64, torn in 0..40usize
    ) {
        let campaign = campaign(grid);
        let shard = Shard { index: k % n, count: n };
        let selected = shard.select(&campaign.grid.runs());
        let keys: Vec<String> = selected.iter().map(|s| campaign.key(s)).collect();
        prop_assert_eq!(keys.iter().collect::<HashSet<_>>().len(), keys.len(), "two runs share a key");
        let done = ((selected.len() as f64) * done_fraction).floor() as usize;
        let rows: Vec<RunRow> = selected[..done].iter().map(|s| row_for(&campaign, s)).collect();
        let dir = temp_dir();
        let path = dir.join("runs.csv");
        let mut file = RunsFile::create(&path).unwrap();
        for r in &rows {
            file.append(r).unwrap();
        }
        drop(file);
        // A run cut off mid-write: the first `torn` bytes of the next row's line, less its newline.
        let mut cut = false;
        if let Some(next) = selected.get(done) {
            let line = row_line(&row_for(&campaign, next));
            let piece = &line.as_bytes()[..torn.min(line.len() - 1)];
            if !piece.is_empty() {
                let mut bytes = std::fs::read(&path).unwrap();
                bytes.extend_from_slice(piece);
                std::fs::write(&path, bytes).unwrap();
                cut = true;
            }
        }
        let (file, read, was_torn) = RunsFile::resume(&path).unwrap();
        drop(file);
        prop_assert_eq!(was_torn, cut);
        prop_assert_eq!(&read, &rows);
        prop_assert_eq!(read_runs(&path).unwrap(), (rows.clone(), false), "resume leaves no torn line");
        let finished: HashSet<String> = read.iter().map(RunRow::key).collect();
        let pending: Vec<RunSpec> = selected.iter().filter(|s| !finished.contains(&campaign.key(s))).copied().collect();
        prop_assert_eq!(&pending[..], &selected[done..]);
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn statistics_match_a_brute_force_recount(rows in prop::collection::vec(rows(), 1..60)) {
        let s = statistics(&rows);
        prop_assert_eq!(s.runs, rows.len());
        let mut seen = 0;
        for g in &s.groups {
            let mine: Vec<&RunRow> = rows.iter().filter(|r| r.scenario == g.scenario && r.ftc == g.ftc).collect();
            seen += mine.len();
            check_group(g, &mine)?;
        }
        prop_assert_eq!(seen, rows.len());
        // Groups ordered by scenario, FTC first.
        let order: Vec<(String, bool)> = s.groups.iter().map(|g| (g.scenario.clone(), !g.ftc)).collect();
        let mut sorted = order.clone();
        sorted.sort();
        sorted.dedup();
        prop_assert_eq!(order, sorted);
    }
}

fn campaign(grid: Grid) -> Campaign {
    let base = Scenario::load("paper-case2").unwrap();
    Campaign { scenarios: vec![base; grid.settings.len()], grid, ftc: true }
}

/// A row as the run of `spec` might give it (one declaration of the faulty rotor).
fn row_for(campaign: &Campaign, spec: &RunSpec) -> RunRow {
    let base = &campaign.scenarios[spec.settings];
    let declarations: Vec<(f64, usize, Option<usize>)> =
        spec.fault.map(|f| vec![(f.onset + 0.05, f.rotor, None)]).unwrap_or_default();
    RunRow {
        fault: spec.fault,
        seed: spec.seed,
        verdict: classify(spec.fault, &declarations, &[0.3; 8]),
        max_err_m: 0.5 + spec.seed as f64,
        rmse_after_m: 0.25,
        diverged: false,
        wall_s: 0.125,
        flight_s: 40.0,
        monitored_s: 33.0,
        ftc: campaign.ftc && base.ftc.enabled,
        scenario: base.name.clone(),
        settings: campaign.grid.settings[spec.settings].label.clone(),
        failure: String::new(),
    }
}

fn temp_dir() -> PathBuf {
    use std::sync::atomic::{AtomicU64, Ordering};
    static N: AtomicU64 = AtomicU64::new(0);
    let d = std::env::temp_dir().join(format!(
        "rotor-ftc-campaign-properties-{}-{}",
        std::process::id(),
        N.fetch_add(1, Ordering::Relaxed)
    ));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Random rows: two scenarios, FTC on or off, a fault on rotor 0–2 at α ∈ {0, 0.3, 0.6, 1}
/// or none, 0–3 declarations (time, rotor) around the onset, survival, a NaN flight time
/// for a failed run.
fn rows() -> impl Strategy<Value = RunRow> {
    (
        prop::bool::ANY,
        prop::bool::ANY,
        prop::option::of((0..3usize, prop::sample::select(vec![0.0, 0.3, 0.6, 1.0]))),
        prop::collection::vec((0.0..20.0f64, 0..3usize), 0..=3),
        prop::bool::ANY,
        prop::option::weighted(0.1, Just(())),
        0.0..1.0f64,
    )
        .prop_map(|(second, ftc, fault, mut declarations, diverged, failed, installed)| {
            declarations.sort_by(|a, b| a.0.total_cmp(&b.0));
            let fault = fault.map(|(rotor, alpha)| GridFault { rotor, alpha, onset: 10.0 });
            let declarations: Vec<(f64, usize, Option<usize>)> =
                declarations.iter().map(|&(t, r)| (t, r, None)).collect();
            RunRow {
                fault,
                seed: 1,
                verdict: classify(fault, &declarations, &[installed; 3]),
                max_err_m: 1.0,
                rmse_after_m: 0.5,
                diverged,
                wall_s: 0.1,
                flight_s: if failed.is_some() { f64::NAN } else { 40.0 },
                monitored_s: if ftc { 30.0 } else { 0.0 },
                ftc,
                scenario: if second { "b".into() } else { "a".into() },
                settings: String::new(),
                failure: if failed.is_some() { "stopped".into() } else { String::new() },
            }
        })
}

fn is_correct(r: &RunRow) -> bool {
    r.fault.is_some_and(|f| r.verdict.isolated_rotor == Some(f.rotor) && !r.verdict.false_alarm)
}

/// Nearest rank from its definition: the smallest value with at least `p %` of the
/// sample at or below it (integers: `100 · #{v ≤ x} ≥ p · n`).
fn nearest_rank(sorted: &[f64], p: usize) -> f64 {
    let n = sorted.len();
    *sorted.iter().find(|&&x| 100 * sorted.iter().filter(|&&v| v <= x).count() >= p * n).unwrap()
}

fn check_distribution(d: &Option<Distribution>, values: Vec<f64>) -> Result<(), TestCaseError> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        prop_assert!(d.is_none());
        return Ok(());
    }
    v.sort_by(f64::total_cmp);
    let d = d.as_ref().unwrap();
    let n = v.len();
    prop_assert_eq!(d.count, n);
    prop_assert_eq!((d.min, d.max), (v[0], v[n - 1]));
    prop_assert_eq!(d.p95, nearest_rank(&v, 95));
    let median = if n % 2 == 1 { v[n / 2] } else { (v[n / 2 - 1] + v[n / 2]) / 2.0 };
    prop_assert!((d.median - median).abs() <= 1e-12);
    prop_assert!((d.mean - v.iter().sum::<f64>() / n as f64).abs() <= 1e-12);
    Ok(())
}

fn check_group(g: &rotor_ftc::campaign::stats::GroupStats, rows: &[&RunRow]) -> Result<(), TestCaseError> {
    let faulty: Vec<&RunRow> = rows.iter().copied().filter(|r| r.fault.is_some()).collect();
    let clean: Vec<&RunRow> = rows.iter().copied().filter(|r| r.fault.is_none()).collect();
    prop_assert_eq!((g.runs, g.faulty_runs), (rows.len(), faulty.len()));
    prop_assert_eq!(g.detection.count, faulty.iter().filter(|r| is_correct(r)).count());
    prop_assert_eq!(g.survival.count, faulty.iter().filter(|r| !r.diverged).count());
    prop_assert_eq!(g.failures, rows.iter().filter(|r| !r.failure.is_empty()).count());
    prop_assert_eq!(g.wrong_declarations, rows.iter().map(|r| r.verdict.wrong_declarations).sum::<usize>());
    // Accuracy: every (rotor, α) present, rotor-major, α ascending, with its own count.
    let mut cells = Vec::new();
    for rotor in 0..3 {
        for alpha in [0.0, 0.3, 0.6, 1.0] {
            let cell: Vec<&&RunRow> =
                faulty.iter().filter(|r| r.fault.is_some_and(|f| f.rotor == rotor && f.alpha == alpha)).collect();
            if !cell.is_empty() {
                cells.push((rotor, alpha, cell.iter().filter(|r| is_correct(r)).count(), cell.len()));
            }
        }
    }
    let got: Vec<(usize, f64, usize, usize)> =
        g.accuracy.iter().map(|c| (c.rotor, c.alpha, c.correct.count, c.correct.runs)).collect();
    prop_assert_eq!(got, cells);
    // Per α: detection and survival; the extreme losses.
    let (mut always_detected, mut ever_detected, mut always_survived) = (None::<f64>, None::<f64>, None::<f64>);
    for alpha in [0.0, 0.3, 0.6, 1.0] {
        let cell: Vec<&&RunRow> = faulty.iter().filter(|r| r.fault.is_some_and(|f| f.alpha == alpha)).collect();
        if cell.is_empty() {
            continue;
        }
        let detected = cell.iter().filter(|r| is_correct(r)).count();
        let survived = cell.iter().filter(|r| !r.diverged).count();
        let d = g.detection_by_alpha.iter().find(|b| b.alpha == alpha).unwrap();
        let s = g.survival_by_alpha.iter().find(|b| b.alpha == alpha).unwrap();
        prop_assert_eq!((d.share.count, d.share.runs), (detected, cell.len()));
        prop_assert_eq!((s.share.count, s.share.runs), (survived, cell.len()));
        let loss = 1.0 - alpha;
        if alpha < 1.0 && detected == cell.len() {
            always_detected = Some(always_detected.map_or(loss, |l| l.min(loss)));
        }
        if alpha < 1.0 && detected > 0 {
            ever_detected = Some(ever_detected.map_or(loss, |l| l.min(loss)));
        }
        if survived == cell.len() {
            always_survived = Some(always_survived.map_or(loss, |l| l.max(loss)));
        }
    }
    prop_assert_eq!(g.smallest_loss_always_detected, always_detected);
    prop_assert_eq!(g.smallest_loss_ever_detected, ever_detected);
    prop_assert_eq!(g.largest_loss_always_survived, always_survived);
    // False alarms: per declaration, over monitored hours; flight hours without NaN.
    let fa = &g.false_alarms;
    let declarations: usize = clean.iter().map(|r| r.verdict.declarations).sum();
    let monitored_h: f64 = clean.iter().map(|r| r.monitored_s).sum::<f64>() / 3600.0;
    prop_assert_eq!((fa.fault_free_runs, fa.declarations), (clean.len(), declarations));
    prop_assert_eq!(fa.runs_with_false_alarm, clean.iter().filter(|r| r.verdict.declarations > 0).count());
    prop_assert_eq!(fa.faulty_runs_with_early_declaration, faulty.iter().filter(|r| r.verdict.false_alarm).count());
    let flight_h: f64 = clean.iter().filter(|r| r.failure.is_empty()).map(|r| r.flight_s).sum::<f64>() / 3600.0;
    prop_assert!((fa.fault_free_flight_h - flight_h).abs() <= 1e-12, "{} against {}", fa.fault_free_flight_h, flight_h);
    prop_assert!((fa.monitored_h - monitored_h).abs() <= 1e-12);
    if monitored_h > 0.0 {
        let rate = fa.per_flight_hour.unwrap();
        prop_assert!((rate - declarations as f64 / monitored_h).abs() <= 1e-9 * rate.max(1.0));
        let upper = fa.upper_95_per_flight_hour.unwrap();
        prop_assert!((upper - poisson_upper_bound(declarations as u64, 0.95) / monitored_h).abs() <= 1e-9 * upper);
    } else {
        prop_assert!(fa.per_flight_hour.is_none() && fa.upper_95_per_flight_hour.is_none());
    }
    // Distributions.
    check_distribution(&g.latency_s, faulty.iter().filter_map(|r| r.verdict.latency_s).collect())?;
    let errors: Vec<f64> =
        faulty.iter().filter(|r| is_correct(r)).filter_map(|r| Some(r.verdict.alpha_hat? - r.fault?.alpha)).collect();
    check_distribution(&g.alpha_error, errors.clone())?;
    check_distribution(&g.alpha_abs_error, errors.iter().map(|e| e.abs()).collect())?;
    Ok(())
}
