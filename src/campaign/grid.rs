//! The run grid of a campaign: every `--set` combination × seed × (fault-free run, then
//! every rotor × fault factor `α` × onset), in one fixed order, and its deterministic
//! shards.
//!
//! The order is: settings combination (the `--set` sweeps, first key slowest), seed,
//! then the fault-free run of that seed, then rotor, `α`, onset. Shard `K/N` takes the
//! runs whose index `i` in that order has `i mod N = K − 1`, so N shards partition the
//! grid (each run in exactly one shard) whatever `N`, and neighbouring runs (similar
//! cost) are spread over the shards.
//!
//! Rotors are 0-based here (the library's convention); the text forms parsed here
//! (`--rotors 1,3`) are 1-based, as people write them.

use thiserror::Error;

use crate::text::number;

/// Why a grid argument was refused. Messages name the argument and what was expected.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum GridError {
    /// An argument that does not read as expected.
    #[error("`{argument}`: expected {expected}, got \"{got}\"")]
    Bad {
        /// The argument, e.g. `--alpha`.
        argument: &'static str,
        /// What is allowed.
        expected: String,
        /// What was given.
        got: String,
    },
    /// The grid is larger than a campaign may be.
    #[error("the grid is too large: expected {what}, got {got}; split it into several campaigns")]
    TooLarge {
        /// The limit.
        what: String,
        /// The counts.
        got: String,
    },
}

fn bad(argument: &'static str, expected: impl Into<String>, got: &str) -> GridError {
    GridError::Bad { argument, expected: expected.into(), got: got.to_string() }
}

/// The fault of one run: 0-based `rotor`, factor `alpha` (1 = healthy, 0 = total loss)
/// from time `onset` (s) on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridFault {
    /// 0-based rotor.
    pub rotor: usize,
    /// Fault factor `α` in `[0, 1]`.
    pub alpha: f64,
    /// Onset, s.
    pub onset: f64,
}

/// One run of the grid: which settings combination, which seed, and its fault (`None`
/// for the fault-free run of the seed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RunSpec {
    /// Index into [`Grid::settings`].
    pub settings: usize,
    /// Sensor-noise seed.
    pub seed: u64,
    /// The injected fault, or `None` (fault-free).
    pub fault: Option<GridFault>,
}

/// One combination of `--set` overrides: `(key, value)` pairs and their label
/// (`key=value;key=value`, empty without overrides), which names it in the rows.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Settings {
    /// The overrides, in the order given.
    pub overrides: Vec<(String, String)>,
    /// `key=value` joined by `;`.
    pub label: String,
}

impl Settings {
    /// A combination from its overrides.
    pub fn new(overrides: Vec<(String, String)>) -> Self {
        let label = overrides.iter().map(|(k, v)| format!("{k}={v}")).collect::<Vec<_>>().join(";");
        Settings { overrides, label }
    }
}

/// The whole grid.
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    /// The settings combinations (at least one, possibly without overrides).
    pub settings: Vec<Settings>,
    /// Seeds.
    pub seeds: Vec<u64>,
    /// 0-based rotors.
    pub rotors: Vec<usize>,
    /// Fault factors.
    pub alphas: Vec<f64>,
    /// Onsets, s.
    pub onsets: Vec<f64>,
}

impl Grid {
    /// Every run, in the order of the module docs.
    pub fn runs(&self) -> Vec<RunSpec> {
        let mut out = Vec::with_capacity(self.len());
        for settings in 0..self.settings.len() {
            for &seed in &self.seeds {
                out.push(RunSpec { settings, seed, fault: None });
                for &rotor in &self.rotors {
                    for &alpha in &self.alphas {
                        for &onset in &self.onsets {
                            out.push(RunSpec { settings, seed, fault: Some(GridFault { rotor, alpha, onset }) });
                        }
                    }
                }
            }
        }
        out
    }

    /// Number of runs: `settings × seeds × (1 + rotors × alphas × onsets)`.
    pub fn len(&self) -> usize {
        self.settings.len() * self.seeds.len() * (1 + self.rotors.len() * self.alphas.len() * self.onsets.len())
    }

    /// No run at all.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Shard `index` (0-based) of `count`: `--shard K/N` is `Shard { index: K − 1, count: N }`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// 0-based shard.
    pub index: usize,
    /// Number of shards (≥ 1).
    pub count: usize,
}

impl Shard {
    /// The whole grid.
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    /// Whether run number `i` (in grid order) belongs to this shard.
    pub fn contains(&self, i: usize) -> bool {
        i % self.count == self.index
    }

    /// The runs of this shard, in grid order.
    pub fn select(&self, runs: &[RunSpec]) -> Vec<RunSpec> {
        runs.iter().enumerate().filter(|(i, _)| self.contains(*i)).map(|(_, r)| *r).collect()
    }
}

/// `K/N` with `1 ≤ K ≤ N`.
pub fn parse_shard(text: &str) -> Result<Shard, GridError> {
    let expected = "K/N with 1 <= K <= N, e.g. 3/10";
    let (k, n) = text.split_once('/').ok_or_else(|| bad("--shard", expected, text))?;
    let (k, n): (usize, usize) = match (k.trim().parse(), n.trim().parse()) {
        (Ok(k), Ok(n)) => (k, n),
        _ => return Err(bad("--shard", expected, text)),
    };
    if k == 0 || k > n {
        return Err(bad("--shard", expected, text));
    }
    Ok(Shard { index: k - 1, count: n })
}

/// The most runs a campaign may plan ([`check_size`]): a million runs is about 11 days of
/// one core at case 1's 1 s per run; beyond that the plan itself (one key per run) would
/// need gigabytes.
pub const MAX_RUNS: usize = 1_000_000;

/// The most `--set` combinations: each is a scenario loaded and checked before the first
/// run.
pub const MAX_SETTINGS: usize = 1_000;

/// `A:B`: the seeds `A..=B` (at most [`MAX_RUNS`] of them). A bare number is refused: a
/// reader cannot tell whether `--seeds 20` means twenty seeds or seed 20, so it must be
/// written `1:20` or `20:20`.
pub fn parse_seeds(text: &str) -> Result<Vec<u64>, GridError> {
    let expected = "A:B, the seeds A to B inclusive with A <= B (e.g. 1:5 for five seeds, 7:7 for seed 7 alone)";
    let number = |s: &str| s.trim().parse::<u64>().map_err(|_| bad("--seeds", expected, text));
    let Some((a, b)) = text.split_once(':') else {
        return Err(bad("--seeds", expected, text));
    };
    let (a, b) = (number(a)?, number(b)?);
    if a > b {
        return Err(bad("--seeds", expected, text));
    }
    if b - a >= MAX_RUNS as u64 {
        return Err(bad("--seeds", format!("at most {MAX_RUNS} seeds"), text));
    }
    Ok((a..=b).collect())
}

/// `all` or a list of 1-based rotor numbers `1,3` (each from 1 to `rotor_count`, no
/// repeats); returned 0-based.
pub fn parse_rotors(text: &str, rotor_count: usize) -> Result<Vec<usize>, GridError> {
    if text.trim() == "all" {
        return Ok((0..rotor_count).collect());
    }
    let expected = format!("`all` or rotor numbers from 1 to {rotor_count} separated by commas, each once");
    let mut out = Vec::new();
    for part in text.split(',') {
        let r: usize = part.trim().parse().map_err(|_| bad("--rotors", expected.clone(), text))?;
        if r == 0 || r > rotor_count || out.contains(&(r - 1)) {
            return Err(bad("--rotors", expected, text));
        }
        out.push(r - 1);
    }
    Ok(out)
}

/// A list of numbers `0,0.3,0.6` or a range `A:B:STEP` (`A, A + STEP, …` up to `B`
/// inclusive, within `10⁻⁹ STEP`; each value rounded to 12 decimals so `0:1:0.1` gives
/// `0.3`, not `0.30000000000000004`). Every value must lie in `[lo, hi]`, appear once,
/// and there may be at most [`MAX_RUNS`] of them (the count of a range is checked
/// before anything is allocated, so a tiny `STEP` is refused, not wrapped to zero).
/// `-0` reads as `0`. Time and memory are `O(n log n)` in the number of values.
pub fn parse_values(argument: &'static str, text: &str, lo: f64, hi: f64) -> Result<Vec<f64>, GridError> {
    let expected = format!(
        "numbers in [{}, {}] separated by commas, or A:B:STEP with A <= B and STEP > 0",
        number(lo),
        number(hi)
    );
    let number = |s: &str| -> Result<f64, GridError> {
        let v: f64 = s.trim().parse().map_err(|_| bad(argument, expected.clone(), text))?;
        if v.is_finite() && (lo..=hi).contains(&v) {
            Ok(v + 0.0)
        } else {
            Err(bad(argument, expected.clone(), text))
        }
    };
    let too_many = || bad(argument, format!("at most {MAX_RUNS} values"), text);
    let parts: Vec<&str> = text.split(':').collect();
    let values = match parts.as_slice() {
        [list] => {
            if list.split(',').count() > MAX_RUNS {
                return Err(too_many());
            }
            list.split(',').map(number).collect::<Result<Vec<f64>, _>>()?
        }
        [a, b, step] => {
            let (a, b) = (number(a)?, number(b)?);
            let step: f64 = step.trim().parse().map_err(|_| bad(argument, expected.clone(), text))?;
            if !(step.is_finite() && step > 0.0) || a > b {
                return Err(bad(argument, expected, text));
            }
            // In floating point first: a count beyond `usize` must not wrap.
            let count = ((b - a) / step + 1e-9).floor() + 1.0;
            if !count.is_finite() || count > MAX_RUNS as f64 {
                return Err(too_many());
            }
            (0..count as usize).map(|k| (round12(a + k as f64 * step).min(b)) + 0.0).collect()
        }
        _ => return Err(bad(argument, expected, text)),
    };
    let mut sorted = values.clone();
    sorted.sort_by(f64::total_cmp);
    if sorted.windows(2).any(|w| w[0] == w[1]) {
        return Err(bad(argument, "each value once", text));
    }
    Ok(values)
}

/// The number of runs of a grid, `settings × seeds × (1 + rotors × alphas × onsets)`, or
/// a refusal naming the counts when it exceeds [`MAX_RUNS`] (or [`MAX_SETTINGS`]
/// combinations), computed without overflow.
pub fn check_size(
    settings: usize,
    seeds: usize,
    rotors: usize,
    alphas: usize,
    onsets: usize,
) -> Result<usize, GridError> {
    let faults = rotors.checked_mul(alphas).and_then(|n| n.checked_mul(onsets)).and_then(|n| n.checked_add(1));
    let total = faults.and_then(|n| n.checked_mul(seeds)).and_then(|n| n.checked_mul(settings));
    let got = format!(
        "{settings} combinations × {seeds} seeds × (1 + {rotors} rotors × {alphas} α × {onsets} onsets) = {}",
        total.map_or("more than 2^64".into(), |t| t.to_string())
    );
    if settings > MAX_SETTINGS {
        return Err(GridError::TooLarge { what: format!("at most {MAX_SETTINGS} --set combinations"), got });
    }
    match total {
        Some(t) if t <= MAX_RUNS => Ok(t),
        _ => Err(GridError::TooLarge { what: format!("at most {MAX_RUNS} runs"), got }),
    }
}

/// The earlier path of [`crate::text::number`], kept for one release.
#[deprecated(since = "0.2.0", note = "moved to `rotor_ftc::text::number`")]
pub use crate::text::number as shown;

fn round12(x: f64) -> f64 {
    (x * 1e12).round() / 1e12
}

/// Split a `--set` value at the commas that are not inside brackets, braces or quotes:
/// `0.8,0.9` is two values, `[1, 2, 3]` and `[{rotor = 1, alpha = 0.3}]` are one.
pub fn split_sweep(value: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut depth = 0i32;
    let mut quote: Option<char> = None;
    let mut current = String::new();
    for c in value.chars() {
        match (quote, c) {
            (Some(q), _) if c == q => quote = None,
            (Some(_), _) => {}
            (None, '"' | '\'') => quote = Some(c),
            (None, '[' | '{') => depth += 1,
            (None, ']' | '}') => depth -= 1,
            (None, ',') if depth == 0 => {
                out.push(std::mem::take(&mut current));
                continue;
            }
            _ => {}
        }
        current.push(c);
    }
    out.push(current);
    out
}

/// Every combination of the `(key, values)` sweeps, first key slowest; one empty
/// combination without sweeps.
pub fn combinations(sweeps: &[(String, Vec<String>)]) -> Vec<Settings> {
    let mut combos: Vec<Vec<(String, String)>> = vec![Vec::new()];
    for (key, values) in sweeps {
        combos = combos
            .iter()
            .flat_map(|c| {
                values.iter().map(move |v| {
                    let mut next = c.clone();
                    next.push((key.clone(), v.clone()));
                    next
                })
            })
            .collect();
    }
    combos.into_iter().map(Settings::new).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lists_and_ranges_read_as_written() {
        assert_eq!(parse_values("--alpha", "0,0.3,0.6", 0.0, 1.0).unwrap(), vec![0.0, 0.3, 0.6]);
        assert_eq!(
            parse_values("--alpha", "0:1:0.1", 0.0, 1.0).unwrap(),
            vec![0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8, 0.9, 1.0]
        );
        assert_eq!(parse_values("--onset", "8:12:2", 0.0, f64::MAX).unwrap(), vec![8.0, 10.0, 12.0]);
        assert_eq!(parse_values("--onset", "8:11:2", 0.0, f64::MAX).unwrap(), vec![8.0, 10.0]);
        for bad in ["", "1.5", "-0.1", "0.3,0.3", "1:0:0.1", "0:1:0", "0:1", "a", "0:1:0.1:2", "nan"] {
            assert!(parse_values("--alpha", bad, 0.0, 1.0).is_err(), "{bad}");
        }
        let e = parse_values("--alpha", "1.5", 0.0, 1.0).unwrap_err().to_string();
        assert!(e.contains("--alpha") && e.contains("[0, 1]") && e.contains("1.5"), "{e}");
    }

    #[test]
    fn seeds_rotors_and_shards() {
        assert_eq!(parse_seeds("1:3").unwrap(), vec![1, 2, 3]);
        assert_eq!(parse_seeds("4:6").unwrap(), vec![4, 5, 6]);
        assert_eq!(parse_seeds("9701:9701").unwrap(), vec![9701]);
        for bad in ["0", "3", "9701", "6:4", "x", "-1", "1:", "1:18446744073709551615"] {
            assert!(parse_seeds(bad).is_err(), "{bad}");
        }
        assert_eq!(parse_rotors("all", 3).unwrap(), vec![0, 1, 2]);
        assert_eq!(parse_rotors("1,3", 6).unwrap(), vec![0, 2]);
        for bad in ["0", "7", "1,1", "", "a"] {
            assert!(parse_rotors(bad, 6).is_err(), "{bad}");
        }
        assert_eq!(parse_shard("2/5").unwrap(), Shard { index: 1, count: 5 });
        for bad in ["0/3", "4/3", "3", "a/b", "1/0"] {
            assert!(parse_shard(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_grid_has_one_fault_free_run_per_seed_and_combination_and_shards_partition_it() {
        let grid = Grid {
            settings: combinations(&[("mismatch.factor".into(), vec!["0.8".into(), "0.9".into()])]),
            seeds: vec![1, 2, 3],
            rotors: vec![0, 3],
            alphas: vec![0.0, 0.5],
            onsets: vec![10.0],
        };
        let runs = grid.runs();
        assert_eq!(runs.len(), grid.len());
        assert_eq!(runs.len(), 2 * 3 * (1 + 2 * 2));
        assert_eq!(runs.iter().filter(|r| r.fault.is_none()).count(), 6);
        assert_eq!(grid.settings[1].label, "mismatch.factor=0.9");
        for n in [1, 2, 3, 7, 40] {
            let mut seen = vec![0; runs.len()];
            for k in 0..n {
                let shard = Shard { index: k, count: n };
                for (i, _) in runs.iter().enumerate().filter(|(i, _)| shard.contains(*i)) {
                    seen[i] += 1;
                }
                let selected = shard.select(&runs);
                assert_eq!(selected.len(), (0..runs.len()).filter(|i| i % n == k).count());
            }
            assert!(seen.iter().all(|&c| c == 1), "shards of {n} do not partition the grid");
        }
    }

    #[test]
    fn sweeps_split_at_top_level_commas_only() {
        assert_eq!(split_sweep("0.8,0.9"), vec!["0.8", "0.9"]);
        assert_eq!(split_sweep("[1, 2, 3]"), vec!["[1, 2, 3]"]);
        assert_eq!(split_sweep("[{rotor = 1, alpha = 0.3}],[]"), vec!["[{rotor = 1, alpha = 0.3}]", "[]"]);
        assert_eq!(split_sweep("\"a,b\""), vec!["\"a,b\""]);
        let c = combinations(&[("a".into(), vec!["1".into(), "2".into()]), ("b".into(), vec!["x".into(), "y".into()])]);
        let labels: Vec<&str> = c.iter().map(|s| s.label.as_str()).collect();
        assert_eq!(labels, vec!["a=1;b=x", "a=1;b=y", "a=2;b=x", "a=2;b=y"]);
        assert_eq!(combinations(&[]).len(), 1);
    }
}

#[cfg(test)]
mod mutation_tests;
