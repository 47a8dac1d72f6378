//! The statistics a designer needs from a campaign's rows, per group of rows with the same
//! scenario, settings and FTC switch (so that several campaigns, e.g. one with and one
//! without FTC, can be merged and compared).
//!
//! Definitions (loss = `1 − α`):
//! - **correct isolation**: the first declared rotor is the faulty one and nothing was
//!   declared before the onset (`isolated_rotor = rotor` and not `false_alarm`);
//!   accuracy per rotor × α is the share of such runs;
//! - **latency**: the rows' `latency_s` (first correct declaration − onset): median, 95th
//!   percentile, maximum;
//! - **α̂ error**: `α̂ − α` over correctly isolated runs with an installed factor;
//! - **false alarms per flight hour**: declarations in fault-free runs divided by the
//!   hours during which the loop could declare (from the FTC start; the total fault-free
//!   flight hours are stated too), with the exact one-sided 95 % Poisson upper bound
//!   ([`poisson_upper_bound`], `proofs/campaign_poisson_upper_bound.md`);
//! - **survival**: a faulty run that did not diverge; per α, and compared with and
//!   without FTC when both groups exist for the same scenario and settings;
//! - **smallest loss detected**: the smallest loss (`α < 1`) at which every run was
//!   correctly isolated (and the smallest at which any run was); **largest loss
//!   survived**: the largest at which every run survived.
//!
//! Percentiles are nearest-rank (`p`-th: the `⌈p n / 100⌉`-th smallest value); the
//! median of an even count is the mean of the two middle values.
//!
//! Rotors are 0-based here and written 1-based (the JSON serialiser converts).

use std::collections::BTreeMap;

use serde::{Serialize, Serializer};

use super::run::RunRow;

fn one_based<S: Serializer>(rotor: &usize, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_u64(*rotor as u64 + 1)
}

/// Summary of a sample of numbers.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Distribution {
    /// How many values.
    pub count: usize,
    /// Smallest.
    pub min: f64,
    /// Mean.
    pub mean: f64,
    /// Median.
    pub median: f64,
    /// 95th percentile (nearest rank).
    pub p95: f64,
    /// Largest.
    pub max: f64,
}

/// The nearest-rank `p`-th percentile (`0 < p ≤ 100`) of `sorted` (ascending, non-empty).
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    let n = sorted.len();
    let rank = ((p / 100.0) * n as f64).ceil() as usize;
    sorted[rank.clamp(1, n) - 1]
}

/// The [`Distribution`] of the finite `values`, or `None` if there is none.
pub fn distribution(values: impl IntoIterator<Item = f64>) -> Option<Distribution> {
    let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    let median = if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) };
    Some(Distribution {
        count: n,
        min: v[0],
        mean: v.iter().sum::<f64>() / n as f64,
        median,
        p95: percentile(&v, 95.0),
        max: v[n - 1],
    })
}

/// The exact one-sided upper confidence bound `μ_u` on the mean of a Poisson count after
/// observing `k` events: the `μ` with `P(N ≤ k; μ) = 1 − confidence`
/// (`proofs/campaign_poisson_upper_bound.md`; `k = 0` gives `−ln(1 − confidence)`, 2.996
/// at 95 %). Bisection to `10⁻¹⁰` relative.
pub fn poisson_upper_bound(k: u64, confidence: f64) -> f64 {
    let target = (1.0 - confidence).ln();
    // ln P(N ≤ k; μ) by log-sum-exp of the terms −μ + j ln μ − ln j!.
    let log_cdf = |mu: f64| -> f64 {
        let ln_mu = mu.ln();
        let mut ln_fact = 0.0;
        let mut terms = Vec::with_capacity(k as usize + 1);
        for j in 0..=k {
            if j > 0 {
                ln_fact += (j as f64).ln();
            }
            terms.push(-mu + j as f64 * ln_mu - ln_fact);
        }
        let m = terms.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
        m + terms.iter().map(|t| (t - m).exp()).sum::<f64>().ln()
    };
    // P(N ≤ k; μ) falls from 1 (μ → 0) to 0: bracket and bisect.
    let (mut lo, mut hi) = (0.0f64, k as f64 + 10.0 * (k as f64 + 1.0).sqrt() + 10.0);
    while log_cdf(hi) > target {
        hi *= 2.0;
    }
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if log_cdf(mid) > target {
            lo = mid;
        } else {
            hi = mid;
        }
        if hi - lo <= 1e-10 * hi {
            break;
        }
    }
    0.5 * (lo + hi)
}

/// A share of runs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Rate {
    /// Runs counted.
    pub runs: usize,
    /// Runs with the property.
    pub count: usize,
    /// `count / runs` (NaN → null without runs).
    pub rate: Option<f64>,
}

impl Rate {
    fn of(runs: usize, count: usize) -> Rate {
        Rate { runs, count, rate: (runs > 0).then(|| count as f64 / runs as f64) }
    }
}

/// Isolation accuracy of one rotor × α cell.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AccuracyCell {
    /// The faulty rotor (0-based; written 1-based).
    #[serde(serialize_with = "one_based")]
    pub rotor: usize,
    /// Its fault factor.
    pub alpha: f64,
    /// Correct isolations among the cell's runs.
    pub correct: Rate,
}

/// A share per fault factor.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ByAlpha {
    /// The fault factor.
    pub alpha: f64,
    /// The share.
    pub share: Rate,
}

/// False alarms in fault-free flight.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FalseAlarms {
    /// Fault-free runs.
    pub fault_free_runs: usize,
    /// Their total flight time, h.
    pub fault_free_flight_h: f64,
    /// Their time with the loop able to declare (from the FTC start), h.
    pub monitored_h: f64,
    /// Declarations in fault-free runs.
    pub declarations: usize,
    /// Fault-free runs with at least one declaration.
    pub runs_with_false_alarm: usize,
    /// `declarations / monitored_h` (null without monitored time).
    pub per_flight_hour: Option<f64>,
    /// Exact one-sided 95 % upper bound on the rate, per hour (null without monitored time).
    pub upper_95_per_flight_hour: Option<f64>,
    /// Faulty runs with a declaration before the onset.
    pub faulty_runs_with_early_declaration: usize,
}

/// The statistics of one group (same scenario, settings and FTC switch).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct GroupStats {
    /// Scenario name.
    pub scenario: String,
    /// Settings label.
    pub settings: String,
    /// FTC on.
    pub ftc: bool,
    /// All rows of the group.
    pub runs: usize,
    /// Rows with a fault.
    pub faulty_runs: usize,
    /// Accuracy per rotor × α (rotor-major, α ascending).
    pub accuracy: Vec<AccuracyCell>,
    /// Correct isolations per α (all rotors).
    pub detection_by_alpha: Vec<ByAlpha>,
    /// Correct isolations among all faulty runs.
    pub detection: Rate,
    /// Latency of the first correct declaration, s.
    pub latency_s: Option<Distribution>,
    /// `α̂ − α` over correct isolations.
    pub alpha_error: Option<Distribution>,
    /// `|α̂ − α|` over correct isolations.
    pub alpha_abs_error: Option<Distribution>,
    /// `|α̂ − α|` over correct isolations of runs that did not diverge (a diverging
    /// vehicle's last installed factor says little about the detector).
    pub alpha_abs_error_survived: Option<Distribution>,
    /// False alarms.
    pub false_alarms: FalseAlarms,
    /// Declarations naming a healthy rotor, in all runs.
    pub wrong_declarations: usize,
    /// Runs with at least one such declaration.
    pub runs_with_wrong_declarations: usize,
    /// Survival per α.
    pub survival_by_alpha: Vec<ByAlpha>,
    /// Survival among all faulty runs.
    pub survival: Rate,
    /// Smallest loss `1 − α` (α < 1) at which every run was correctly isolated.
    pub smallest_loss_always_detected: Option<f64>,
    /// Smallest loss at which at least one run was.
    pub smallest_loss_ever_detected: Option<f64>,
    /// Largest loss at which every run survived.
    pub largest_loss_always_survived: Option<f64>,
    /// Rows whose run or loop stopped early for another reason than divergence.
    pub failures: usize,
}

/// Survival with and without FTC for one scenario and settings.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SurvivalComparison {
    /// Scenario name.
    pub scenario: String,
    /// Settings label.
    pub settings: String,
    /// With FTC, all faulty runs.
    pub with_ftc: Rate,
    /// Without FTC.
    pub without_ftc: Rate,
    /// Per α: `(α, with, without)`.
    pub by_alpha: Vec<(f64, Rate, Rate)>,
}

/// Everything [`statistics`] finds.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CampaignStats {
    /// Rows in all.
    pub runs: usize,
    /// Per group, FTC first.
    pub groups: Vec<GroupStats>,
    /// Where a scenario and settings were flown both with and without FTC.
    pub comparisons: Vec<SurvivalComparison>,
}

/// Correct isolation (module docs).
pub fn correct(row: &RunRow) -> bool {
    match row.fault {
        Some(f) => {
            let v = &row.verdict;
            (v.isolated_rotor == Some(f.rotor) || v.isolated_partner == Some(f.rotor)) && !v.false_alarm
        }
        None => false,
    }
}

fn alphas(rows: &[&RunRow]) -> Vec<f64> {
    let mut a: Vec<f64> = rows.iter().filter_map(|r| r.fault.map(|f| f.alpha)).collect();
    a.sort_by(f64::total_cmp);
    a.dedup();
    a
}

fn by_alpha(rows: &[&RunRow], property: impl Fn(&RunRow) -> bool) -> Vec<ByAlpha> {
    alphas(rows)
        .into_iter()
        .map(|alpha| {
            let cell: Vec<&&RunRow> = rows.iter().filter(|r| r.fault.is_some_and(|f| f.alpha == alpha)).collect();
            ByAlpha { alpha, share: Rate::of(cell.len(), cell.iter().filter(|r| property(r)).count()) }
        })
        .collect()
}

fn group(rows: &[&RunRow]) -> GroupStats {
    let faulty: Vec<&RunRow> = rows.iter().copied().filter(|r| r.fault.is_some()).collect();
    let clean: Vec<&RunRow> = rows.iter().copied().filter(|r| r.fault.is_none()).collect();
    let mut rotors: Vec<usize> = faulty.iter().filter_map(|r| r.fault.map(|f| f.rotor)).collect();
    rotors.sort_unstable();
    rotors.dedup();
    let alpha_list = alphas(&faulty);
    let mut accuracy = Vec::new();
    for &rotor in &rotors {
        for &alpha in &alpha_list {
            let cell: Vec<&RunRow> = faulty
                .iter()
                .copied()
                .filter(|r| r.fault.is_some_and(|f| f.rotor == rotor && f.alpha == alpha))
                .collect();
            if !cell.is_empty() {
                accuracy.push(AccuracyCell {
                    rotor,
                    alpha,
                    correct: Rate::of(cell.len(), cell.iter().filter(|r| correct(r)).count()),
                });
            }
        }
    }
    let detection_by_alpha = by_alpha(&faulty, correct);
    let survival_by_alpha = by_alpha(&faulty, |r| !r.diverged);
    let error = |r: &&RunRow| Some(r.verdict.alpha_hat? - r.fault?.alpha);
    let errors: Vec<f64> = faulty.iter().filter(|r| correct(r)).filter_map(error).collect();
    let errors_survived: Vec<f64> =
        faulty.iter().filter(|r| correct(r) && !r.diverged).filter_map(error).map(f64::abs).collect();
    // A fold from +0 (`sum` starts from −0, which prints as "-0.000" without runs).
    let monitored_h = clean.iter().fold(0.0, |a, r| a + r.monitored_s) / 3600.0;
    let declarations: usize = clean.iter().map(|r| r.verdict.declarations).sum();
    let false_alarms = FalseAlarms {
        fault_free_runs: clean.len(),
        fault_free_flight_h: clean.iter().map(|r| r.flight_s).filter(|t| t.is_finite()).sum::<f64>() / 3600.0,
        monitored_h,
        declarations,
        runs_with_false_alarm: clean.iter().filter(|r| r.verdict.false_alarm).count(),
        per_flight_hour: (monitored_h > 0.0).then(|| declarations as f64 / monitored_h),
        upper_95_per_flight_hour: (monitored_h > 0.0)
            .then(|| poisson_upper_bound(declarations as u64, 0.95) / monitored_h),
        faulty_runs_with_early_declaration: faulty.iter().filter(|r| r.verdict.false_alarm).count(),
    };
    let loss = |a: f64| 1.0 - a;
    let all = |v: &[ByAlpha]| -> Vec<f64> {
        v.iter().filter(|b| b.share.runs > 0 && b.share.count == b.share.runs).map(|b| b.alpha).collect()
    };
    let min_loss = |a: Vec<f64>| a.into_iter().filter(|&a| a < 1.0).map(loss).reduce(f64::min);
    GroupStats {
        scenario: rows[0].scenario.clone(),
        settings: rows[0].settings.clone(),
        ftc: rows[0].ftc,
        runs: rows.len(),
        faulty_runs: faulty.len(),
        accuracy,
        detection: Rate::of(faulty.len(), faulty.iter().filter(|r| correct(r)).count()),
        smallest_loss_always_detected: min_loss(all(&detection_by_alpha)),
        smallest_loss_ever_detected: min_loss(
            detection_by_alpha.iter().filter(|b| b.share.count > 0).map(|b| b.alpha).collect(),
        ),
        largest_loss_always_survived: all(&survival_by_alpha).into_iter().map(loss).reduce(f64::max),
        detection_by_alpha,
        latency_s: distribution(faulty.iter().filter_map(|r| r.verdict.latency_s)),
        alpha_error: distribution(errors.iter().copied()),
        alpha_abs_error: distribution(errors.iter().map(|e| e.abs())),
        alpha_abs_error_survived: distribution(errors_survived),
        false_alarms,
        wrong_declarations: rows.iter().map(|r| r.verdict.wrong_declarations).sum(),
        runs_with_wrong_declarations: rows.iter().filter(|r| r.verdict.wrong_declarations > 0).count(),
        survival: Rate::of(faulty.len(), faulty.iter().filter(|r| !r.diverged).count()),
        survival_by_alpha,
        failures: rows.iter().filter(|r| !r.failure.is_empty()).count(),
    }
}

/// The statistics of `rows` (module docs), groups ordered by scenario, settings, FTC first.
pub fn statistics(rows: &[RunRow]) -> CampaignStats {
    let mut groups: BTreeMap<(String, String, bool), Vec<&RunRow>> = BTreeMap::new();
    for r in rows {
        groups.entry((r.scenario.clone(), r.settings.clone(), !r.ftc)).or_default().push(r);
    }
    let stats: Vec<GroupStats> = groups.values().map(|g| group(g)).collect();
    let mut comparisons = Vec::new();
    for w in stats.iter().filter(|g| g.ftc) {
        let Some(o) = stats.iter().find(|g| !g.ftc && g.scenario == w.scenario && g.settings == w.settings) else {
            continue;
        };
        let by_alpha = w
            .survival_by_alpha
            .iter()
            .filter_map(|a| {
                let b = o.survival_by_alpha.iter().find(|b| b.alpha == a.alpha)?;
                Some((a.alpha, a.share.clone(), b.share.clone()))
            })
            .collect();
        comparisons.push(SurvivalComparison {
            scenario: w.scenario.clone(),
            settings: w.settings.clone(),
            with_ftc: w.survival.clone(),
            without_ftc: o.survival.clone(),
            by_alpha,
        });
    }
    CampaignStats { runs: rows.len(), groups: stats, comparisons }
}

#[cfg(test)]
pub(super) mod mutation_tests;
