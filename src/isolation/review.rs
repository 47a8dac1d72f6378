//! The design review of an airframe, as `rotor-ftc check` reports it (and
//! `rotor_ftc.check` in Python): the assumption checker's report ([`crate::allocation::assumptions`]),
//! then what the loop can do with it: each rotor's separation (the exact-wrench
//! confidence of its fault, eq. 31), nearest rotor and noise margin (at hover with a loss
//! to `α = 0.5` when the mass is known), the controllability index ACAI healthy and after
//! each single loss ([`crate::allocation::acai`]), the double-fault pairs ([`crate::allocation::double_fault`])
//! and notes in words.
//!
//! Rotor indices are 0-based in memory, in every field (`tilted_rotors`,
//! `coincident_rotors`, `nearest_rotor`, the double-fault pairs and the checker's own
//! [`AssumptionReport`]), like everywhere in the library; with the `serde` feature they
//! serialise 1-based, as people read them (`check --json`, Python's `check`), and the notes
//! (text) name rotors 1-based. [`DesignReview::report_one_based`] gives the checker's
//! report 1-based for a table. The review reads no file: it needs no cargo feature.

#[cfg(feature = "serde")]
use serde::Serialize;
use thiserror::Error;

use super::monitor::MonitorConfig;
use super::{IsolationError, Isolator};
use crate::airframe::Airframe;
use crate::allocation::acai::{self, FacetNormals};
#[cfg(feature = "serde")]
use crate::allocation::assumptions::one_based;
use crate::allocation::assumptions::{self, AssumptionReport};
use crate::allocation::reduced::{self, AttitudeMode};
use crate::allocation::{double_fault, AllocationError, AllocationMatrix};

/// The fault factor at which the noise margin at hover is stated: `α = 0.5`.
pub const NOISE_MARGIN_ALPHA: f64 = 0.5;

/// A thrust axis whose horizontal component exceeds this (the axis is a unit vector)
/// is reported as tilted.
pub const TILT_TOLERANCE: f64 = 1e-9;

/// Why the review could not be made.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum ReviewError {
    /// `alpha` is not a fault factor.
    #[error("alpha: expected a fault factor in [0, 1], got {0}")]
    Alpha(f64),
    /// The checker, ACAI or the double-fault analysis failed.
    #[error(transparent)]
    Allocation(#[from] AllocationError),
    /// The isolator could not be built on the airframe.
    #[error(transparent)]
    Isolation(#[from] IsolationError),
}

/// The noise margin of one rotor at hover, `α = 0.5` (physical units).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
pub struct HoverMargin {
    /// `‖D δ*‖` for the hover loss (row-equilibrated units).
    pub equilibrated: f64,
    /// `‖(δ*_τx, δ*_τy, δ*_τz)‖`, N·m.
    pub torque_n_m: f64,
    /// `|δ*_T|`, N.
    pub thrust_n: f64,
}

/// The review's figures beyond the checker (arrays in rotor order; rotor indices 0-based,
/// serialised 1-based).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
pub struct ReviewFigures {
    /// Theorem 1's verdict (the checker's `isolable`).
    pub isolable_in_exact_arithmetic: bool,
    /// Isolable, and every rotor's separation reaches the monitor's `min_confidence`.
    pub isolable_by_loop: bool,
    /// The monitor's confidence threshold.
    pub min_confidence: f64,
    /// `1 − max_j cos²` between rotor `i`'s fault direction and any other (eq. 31).
    pub separation: Option<Vec<f64>>,
    /// The rotor whose fault direction is nearest (0-based; serialised 1-based).
    #[cfg_attr(feature = "serde", serde(serialize_with = "one_based::opt_list"))]
    pub nearest_rotor: Option<Vec<usize>>,
    /// The smallest wrench error that flips the isolator, over the fault's own deficit.
    pub noise_margin: Option<Vec<f64>>,
    /// That error for a loss to [`NOISE_MARGIN_ALPHA`] at hover (needs the mass).
    pub noise_margin_hover: Option<Vec<Option<HoverMargin>>>,
    /// ACAI of the healthy airframe (Du et al. 2015).
    pub acai: Option<f64>,
    /// ACAI after the total loss of each rotor.
    pub acai_after_loss: Option<Vec<f64>>,
    /// The partial-loss factor asked for, if any.
    pub alpha: Option<f64>,
    /// ACAI with each rotor at `alpha` of its effect.
    pub acai_with_alpha: Option<Vec<f64>>,
    /// Why ACAI was not computed.
    pub acai_skipped: Option<String>,
    /// The ACAI without yaw after the complete loss of each rotor (the margin on thrust,
    /// roll and pitch alone, same units as `acai`; [`crate::allocation::reduced`]).
    pub acai_after_loss_without_yaw: Option<Vec<f64>>,
    /// Whether the loss of each rotor needs yaw given up: the rule of
    /// [`crate::allocation::reduced`] (full ACAI below the threshold, ACAI without yaw > 0).
    pub needs_yaw_given_up: Option<Vec<bool>>,
    /// The predicted spin rate at hover after each loss that needs yaw given up, rad/s (body
    /// z, FRD), from the in-plane rotor drag `k_d` when it is known; `null` otherwise.
    pub spin_rate_at_hover_rad_s: Option<Vec<Option<f64>>>,
    /// Pairs whose positive losses can produce the same deficit (0-based; serialised
    /// 1-based).
    #[cfg_attr(feature = "serde", serde(serialize_with = "one_based::pairs"))]
    pub double_fault_ambiguous_pairs: Vec<[usize; 2]>,
    /// Pairs with losses of either sign that can (0-based; serialised 1-based).
    #[cfg_attr(feature = "serde", serde(serialize_with = "one_based::pairs"))]
    pub double_fault_algebraic_pairs: Vec<[usize; 2]>,
}

/// The whole review of one airframe (rotor indices 0-based in memory, serialised
/// 1-based; module docs).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
pub struct DesignReview {
    /// The airframe's name.
    pub name: String,
    /// Where it came from: `preset`, or the path it was read from.
    pub source: String,
    /// Every field of the checker's report (0-based in memory; serialised 1-based).
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub report: AssumptionReport,
    /// Rotors whose thrust axis is not along body z (0-based; serialised 1-based).
    #[cfg_attr(feature = "serde", serde(serialize_with = "one_based::list"))]
    pub tilted_rotors: Vec<usize>,
    /// Pairs of rotors at the same position (0-based; serialised 1-based).
    #[cfg_attr(feature = "serde", serde(serialize_with = "one_based::pairs"))]
    pub coincident_rotors: Vec<[usize; 2]>,
    /// The figures beyond the checker.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub figures: ReviewFigures,
    /// The notes, in words.
    pub notes: Vec<String>,
}

impl DesignReview {
    /// The review of `airframe` (read from `source`), with the ACAI after a partial loss
    /// to `alpha ∈ [0, 1]` of each rotor when given; no spin-rate prediction
    /// ([`DesignReview::with_rotor_drag`] gives one).
    pub fn new(airframe: &Airframe, source: &str, alpha: Option<f64>) -> Result<DesignReview, ReviewError> {
        Self::with_rotor_drag(airframe, source, alpha, None)
    }

    /// [`DesignReview::new`] with the in-plane rotor drag `k_d` (N/(rad/s · m/s)) when
    /// known: then each loss that needs yaw given up gets its predicted spin rate at hover,
    /// `r* = A_z W_h / (k_d Σ √W_h d²)` ([`crate::allocation::reduced::spin_rate_at_hover`]).
    pub fn with_rotor_drag(
        airframe: &Airframe,
        source: &str,
        alpha: Option<f64>,
        rotor_drag: Option<f64>,
    ) -> Result<DesignReview, ReviewError> {
        if let Some(a) = alpha {
            if !(0.0..=1.0).contains(&a) {
                return Err(ReviewError::Alpha(a));
            }
        }
        let report = assumptions::check(&airframe.allocation_matrix())?;
        let (figures, review_notes) = figures(airframe, &report, alpha, rotor_drag)?;
        let tilted = tilted_rotors(airframe);
        let mut notes = notes(&report, &tilted);
        let coincident = airframe.coincident_pairs();
        if !coincident.is_empty() {
            notes.push(format!(
                "rotors {} share a position (coaxial pairs of a table without heights): accepted; \
                 the check needs only their columns, which differ by spin",
                pair_list(&one_based_pairs(&coincident))
            ));
        }
        notes.extend(review_notes);
        Ok(DesignReview {
            name: airframe.name().to_string(),
            source: source.to_string(),
            report,
            tilted_rotors: tilted,
            coincident_rotors: coincident,
            figures,
            notes,
        })
    }

    /// The checker's report with every rotor index 1-based, for a table people read.
    pub fn report_one_based(&self) -> AssumptionReport {
        one_based_report(&self.report)
    }
}

/// Everything the review computes beyond the assumption checker, and its notes.
fn figures(
    airframe: &Airframe,
    report: &AssumptionReport,
    alpha: Option<f64>,
    rotor_drag: Option<f64>,
) -> Result<(ReviewFigures, Vec<String>), ReviewError> {
    let a = airframe.allocation_matrix();
    let n = a.rotor_count();
    let min_confidence = MonitorConfig::default().min_confidence;
    let mut notes = Vec::new();
    // The separations and relative margins are scale-free, also per row: the fault
    // directions P e_i live in Row(A) = Row(D A) (P = A⁺A = (DA)⁺(DA)), and the margins are
    // measured in the equilibrated metric ‖D δ‖. So build the isolator on D A, whose
    // rows all have unit norm: no k_t (down to the smallest normal number) overflows the
    // pseudo-inverse, and rows of very different sizes (arms of 1e-16 m beside a thrust
    // row of order 1e-4) keep their accuracy. For the absolute figures, with A of full
    // row rank: (DA)⁺ (D G) = A⁺ G, and the flipping error is δ*(A) = D⁻¹ δ*(DA).
    let scales = a.row_scales();
    let isolator = if report.surjective {
        Some(Isolator::new(&AllocationMatrix::from_faer(a.equilibrated().as_ref())?)?)
    } else {
        None
    };
    let hover = airframe.mass().map(acai::hover_wrench);
    let hover_effect: Option<Vec<f64>> = match (&isolator, hover) {
        (Some(iso), Some(g)) => {
            Some(iso.pseudo_inverse_rows().iter().map(|r| (0..4).map(|k| r[k] * scales[k] * g[k]).sum()).collect())
        }
        _ => None,
    };
    let (mut separation, mut nearest, mut noise, mut noise_hover) = (None, None, None, None);
    if let Some(iso) = &isolator {
        let margins = (0..n).map(|i| iso.noise_margin(i)).collect::<Result<Vec<_>, _>>()?;
        separation = Some((0..n).map(|i| iso.separation(i)).collect::<Vec<_>>());
        nearest = Some((0..n).map(|i| iso.nearest(i)).collect::<Vec<_>>());
        noise = Some(margins.iter().map(|m| m.relative).collect::<Vec<_>>());
        noise_hover = hover_effect.as_ref().map(|w| {
            margins
                .iter()
                .enumerate()
                .map(|(i, m)| {
                    let c = (1.0 - NOISE_MARGIN_ALPHA) * w[i];
                    // A hover effect that overflows (k_t near the smallest normal number)
                    // has no margin to show: `-`, not `inf / inf`.
                    (c > 0.0 && c.is_finite())
                        .then(|| {
                            // δ*(A) = D⁻¹ δ*(DA), for the lost effect c.
                            let d: [f64; 4] = std::array::from_fn(|k| c * m.wrench_per_lost_effect[k] / scales[k]);
                            let eq = (0..4).map(|k| (scales[k] * d[k]).powi(2)).sum::<f64>().sqrt();
                            HoverMargin {
                                equilibrated: eq,
                                torque_n_m: (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt(),
                                thrust_n: d[3].abs(),
                            }
                        })
                        .filter(|h| h.equilibrated.is_finite() && h.torque_n_m.is_finite() && h.thrust_n.is_finite())
                })
                .collect::<Vec<_>>()
        });
    }
    let isolable_by_loop =
        report.isolable && separation.as_ref().is_some_and(|s| s.iter().all(|&x| x >= min_confidence));

    // Controllability (ACAI) needs the mass and every rotor's speed limits.
    let (mut acai_healthy, mut after_loss, mut with_alpha, mut skipped) = (None, None, None, None);
    let (mut without_yaw, mut needs_reduced, mut spin) = (None, None, None);
    match (hover, airframe.effect_limits()) {
        (Some(g), Ok(limits)) => {
            let normals = FacetNormals::new(&a);
            acai_healthy = normals.index(&limits, &g).ok();
            let lost = |al: f64| -> Option<Vec<f64>> {
                (0..n).map(|i| normals.index(&acai::with_loss(&limits, i, al).ok()?, &g).ok()).collect()
            };
            after_loss = lost(0.0);
            (without_yaw, needs_reduced, spin) = yaw_given_up(airframe, &limits, &g, after_loss.as_deref(), rotor_drag);
            if let Some(al) = alpha {
                with_alpha = lost(al);
            }
            if acai_healthy.is_none() {
                skipped = Some(if report.surjective {
                    raw_rank_lost(&a, &scales, &limits, &g)
                } else {
                    "rank A <= 2: the attainable set has no facets".to_string()
                });
            }
        }
        (None, _) => skipped = Some("the airframe has no mass (needed for the hover wrench m g)".into()),
        (_, Err(e)) => skipped = Some(format!("no speed limits ({e})")),
    }
    if let Some(why) = &skipped {
        notes.push(format!("controllability index (ACAI) skipped: {why}"));
    }

    let df = double_fault::double_faults(&a)?;
    let figures = ReviewFigures {
        isolable_in_exact_arithmetic: report.isolable,
        isolable_by_loop,
        min_confidence,
        separation,
        nearest_rotor: nearest,
        noise_margin: noise,
        noise_margin_hover: noise_hover,
        acai: acai_healthy,
        acai_after_loss: after_loss,
        alpha,
        acai_with_alpha: with_alpha,
        acai_skipped: skipped,
        acai_after_loss_without_yaw: without_yaw,
        needs_yaw_given_up: needs_reduced,
        spin_rate_at_hover_rad_s: spin,
        double_fault_ambiguous_pairs: df.physical,
        double_fault_algebraic_pairs: df.algebraic,
    };
    Ok((figures, notes))
}

/// Why the ACAI finds no facet of an `A` of rank 4 (after row equilibration): its rows,
/// whose norms are `1 / scales`, differ in size beyond what the facet search resolves in
/// raw wrench units (degenerate k_t, k_d or arms). Says so with the row norms, and
/// whether the rotors can lift the hover wrench `g` at all (`Σ max(A_Tk, 0) hi_k < m g`:
/// hover is not attainable, whatever the index would be).
fn raw_rank_lost(a: &AllocationMatrix, scales: &[f64; 4], limits: &[[f64; 2]], g: &[f64; 4]) -> String {
    let m = a.as_faer();
    let norms = scales.map(|d| 1.0 / d);
    let mut why = format!(
        "rank A = 4 only after row equilibration: the rows of A (tau_x, tau_y, tau_z, T) have norms \
         {:.3e}, {:.3e}, {:.3e}, {:.3e}, too far apart for the facet search in raw wrench units \
         (degenerate k_t, k_d or arms)",
        norms[0], norms[1], norms[2], norms[3]
    );
    let lift: f64 = limits.iter().enumerate().map(|(k, [_, hi])| m[(3, k)].max(0.0) * hi).sum();
    if lift < g[3] {
        why.push_str(&format!(
            "; the rotors give at most {lift:.3e} N of thrust against m g = {:.3} N: hover is NOT attainable",
            g[3]
        ));
    }
    why
}

/// Per rotor, after its complete loss: the ACAI without yaw, whether the rule gives up yaw
/// (from the full ACAI `after_loss`), and the predicted spin at hover where it does and
/// `rotor_drag` is known.
#[allow(clippy::type_complexity)]
fn yaw_given_up(
    airframe: &Airframe,
    limits: &[[f64; 2]],
    g: &[f64; 4],
    after_loss: Option<&[f64]>,
    rotor_drag: Option<f64>,
) -> (Option<Vec<f64>>, Option<Vec<bool>>, Option<Vec<Option<f64>>>) {
    let a = airframe.allocation_matrix();
    let n = a.rotor_count();
    let lost_limits = |i: usize| acai::with_loss(limits, i, 0.0).ok();
    let without: Option<Vec<f64>> = (0..n).map(|i| reduced::acai_without_yaw(&a, &lost_limits(i)?, g).ok()).collect();
    let needs: Option<Vec<bool>> = without.as_ref().zip(after_loss).map(|(w, f)| {
        w.iter().zip(f).map(|(w, f)| reduced::mode_from_indices(*f, *w, g[3]) == AttitudeMode::Reduced).collect()
    });
    let radii: Vec<f64> = airframe.rotors().iter().map(|r| r.position.xy().norm()).collect();
    let spin = needs.as_ref().map(|needs| {
        (0..n)
            .map(|i| {
                let kd = rotor_drag.filter(|_| needs[i])?;
                let mut factors = vec![1.0; n];
                factors[i] = 0.0;
                let lost = a.try_with_fault_factors(&factors).ok()?;
                reduced::spin_rate_at_hover(&lost, &lost_limits(i)?, g, kd, &radii).ok()
            })
            .collect()
    });
    (without, needs, spin)
}

/// The report with every rotor index 1-based, for output.
fn one_based_report(r: &AssumptionReport) -> AssumptionReport {
    let mut out = r.clone();
    out.parallel_pairs = one_based_pairs(&r.parallel_pairs);
    out.rank_deficient_row_deletions = one_based_pairs(&r.rank_deficient_row_deletions);
    out.zero_columns = r.zero_columns.iter().map(|k| k + 1).collect();
    out.margins.pairwise_worst = r.margins.pairwise_worst.map(|[i, j]| [i + 1, j + 1]);
    out.margins.row_deletion_worst = r.margins.row_deletion_worst.map(|[i, j]| [i + 1, j + 1]);
    out
}

/// 0-based pairs of the library → 1-based pairs for people (text, tables).
pub fn one_based_pairs(p: &[[usize; 2]]) -> Vec<[usize; 2]> {
    p.iter().map(|[i, j]| [i + 1, j + 1]).collect()
}

/// 0-based rotors of the library → 1-based rotor numbers for people (text, tables).
pub fn one_based_list(p: &[usize]) -> Vec<usize> {
    p.iter().map(|i| i + 1).collect()
}

/// 0-based rotors whose thrust axis is not along body z.
fn tilted_rotors(airframe: &Airframe) -> Vec<usize> {
    let rotors = airframe.rotors();
    (0..rotors.len()).filter(|&i| rotors[i].axis.xy().norm() > TILT_TOLERANCE).collect()
}

/// Rotor numbers in words, as given (already 1-based: [`one_based_list`]): `1, 3, 4`.
pub fn rotor_list(items: &[usize]) -> String {
    items.iter().map(|i| i.to_string()).collect::<Vec<_>>().join(", ")
}

/// Rotor pairs in words, as given (already 1-based: [`one_based_pairs`]): `[1, 4], [2, 5]`.
pub fn pair_list(items: &[[usize; 2]]) -> String {
    items.iter().map(|[i, j]| format!("[{i}, {j}]")).collect::<Vec<_>>().join(", ")
}

fn notes(report: &AssumptionReport, tilted: &[usize]) -> Vec<String> {
    let mut notes = Vec::new();
    if !tilted.is_empty() {
        notes.push(format!(
            "rotors {} have tilted thrust axes: their lateral force k_t (a_x, a_y) is outside model (1), \
             which has thrust along body -z only; the check uses the torques and the -z thrust component",
            rotor_list(&one_based_list(tilted))
        ));
    }
    if report.surjective && !report.paper_rotor_count {
        notes.push(format!(
            "n = {} < 6 violates the paper's Assumption 3, but the proof of Theorem 1 needs only rank A = 4 \
             (proofs/least_rotor_count.md)",
            report.rotors
        ));
    }
    if report.surjective && !report.redundant {
        notes.push(
            "n = 4: A is invertible, W = A^-1 [tau; T] directly; isolation is trivial, but no rotor is redundant, \
             so a lost rotor cannot be compensated"
                .into(),
        );
    }
    notes
}
