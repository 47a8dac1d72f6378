//! The design search behind `rotor-ftc design`: from "is my frame fault tolerant?" to
//! "which frame is". Over a [`DesignSpace`] — the base airframe's arm positions, `k_t`,
//! `k_d`, mass and speed limits kept — it searches the spin pattern, the rotor tilt and
//! reversible motors, and returns ranked [`Design`]s (airframe + [`Objectives`]).
//!
//! ## The objectives (each what `check` computes on the written airframe)
//! * worst post-loss ACAI with yaw (primary): `min_i ρ(G)` with rotor `i` lost
//!   ([`crate::allocation::acai`], the hover wrench `G = (0, 0, 0, m g)`);
//! * worst post-loss ACAI without yaw: `min_i ρ₃(P G)` ([`crate::allocation::reduced`]);
//! * isolability by the loop: the least separation `min_i (1 − max_j cos²)` of the fault
//!   directions (eq. 31, [`crate::isolation::Isolator::separation`] on `D A`, as the review);
//! * the count of physically ambiguous double faults ([`crate::allocation::double_fault`]);
//! * the cost: hover efficiency `η = m g / Σ_i k_t |W_i|` (weight over the thrust the
//!   rotors must make, `W = A⁺ G` the loop's minimum-norm hover allocation; the issue's
//!   "thrust needed ÷ weight" is `1/η`, printed beside it) and the hover speed margin
//!   `min_i (ω_max,i − √W_i) / ω_max,i`.
//!
//! Constraints: hover attainable healthy (`ρ(G) > 0`) and `η ≥ min_efficiency`.
//!
//! ## Reversible motors
//! With reversible fraction `f` a rotor's effect ranges over `[−f ω_max², ω_max²]` (thrust
//! down to `−f` times its maximum); the columns do not change, only the bounds, and the
//! ACAI's support function `h(n) = Σ_k max(⟨n, a_k⟩ lo_k, ⟨n, a_k⟩ hi_k)` holds for any
//! `lo_k ≤ hi_k` (`proofs/design_signed_bounds.md`). The airframe file has no signed
//! bounds, so `check` on a reversible design's file reports the unsigned figures.
//!
//! ## The search (deterministic, no random numbers)
//! * **Spins**: every one of the `2ⁿ` assignments, reduced to one per class of the frame's
//!   symmetries — the rotations and reflections about body `z` that map the rotor
//!   positions (and coefficients) onto themselves, a reflection reversing every spin, and
//!   the global reversal of every spin with every tilt, which mirrors yaw. Every objective
//!   is invariant under these maps (`proofs/design_symmetry.md`).
//! * **Tilt** about the arm (the thrust leans along the tangent `e_t`, angle `α_i`) and/or
//!   about the tangent (the thrust leans outwards along the arm `e_r`, angle `β_i`):
//!   `a_i = sin β_i cos α_i e_r + sin α_i e_t − cos α_i cos β_i e_z`. The grid: magnitudes
//!   `θ = step, 2 step, …, tilt_max` (and `tilt_max` itself), times the sign patterns —
//!   `±(−1)^i` for the alternating pattern, all `2ⁿ` for per-rotor — on one axis at a
//!   time, plus the flat frame. Then local refinement of the best [`REFINED`] grid
//!   points: coordinate search on every rotor's angle(s) (one shared magnitude for the
//!   alternating pattern) within `±tilt_max`, steps `step/2` halved down to `step/16`,
//!   accepting only improvements of the rank key.
//! * **Rank key**, lexicographic: feasible, worst ACAI with yaw, worst ACAI without yaw,
//!   efficiency (values within `RANK_TOLERANCE · m g` of 0 count as 0, so rounding does not
//!   order designs that are all on the boundary).

#[cfg(feature = "plots")]
#[cfg_attr(docsrs, doc(cfg(feature = "plots")))]
pub mod figure;
mod symmetry;

use std::sync::atomic::{AtomicUsize, Ordering};

use nalgebra::{Matrix4, Vector3, Vector4};
#[cfg(feature = "serde")]
use serde::Serialize;
use thiserror::Error;

pub use symmetry::{canonical_spin_classes, symmetries, Symmetry};

use crate::airframe::{Airframe, AirframeError, Rotor, Spin};
use crate::allocation::acai::{self, FacetNormals};
use crate::allocation::{double_fault, reduced, AllocationError, AllocationMatrix, RANK_TOLERANCE};
use crate::isolation::monitor::MonitorConfig;
use crate::isolation::Isolator;

/// The default largest tilt, degrees.
pub const DEFAULT_TILT_MAX_DEG: f64 = 30.0;
/// The default grid step of the tilt magnitude, degrees.
pub const DEFAULT_TILT_STEP_DEG: f64 = 2.5;
/// How many of the best distinct grid points the local refinement starts from, by default.
pub const REFINED: usize = 64;
/// The refinement's last step, as a fraction of the grid step (`step/2, step/4, …`).
pub const REFINE_FINEST: f64 = 1.0 / 16.0;
/// A post-loss ACAI with yaw below this fraction of the healthy one is "at the edge".
pub const EDGE_FRACTION: f64 = 0.01;
/// The reversible fraction of the comparison every result carries when the search
/// itself has none: what thrust down to −0.3 × max would give the same frame.
pub const REVERSIBLE_REFERENCE: f64 = 0.3;
/// The most rotors for the exhaustive spin search and the per-rotor sign patterns (`2ⁿ`).
pub const MAX_EXHAUSTIVE_ROTORS: usize = 12;
/// The default number of ranked designs returned.
pub const DEFAULT_KEEP: usize = 10;

/// Why the search could not run.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum DesignError {
    /// A setting of the design space is out of range.
    #[error("design space: `{name}` is {value}, expected {expected}")]
    Setting {
        /// The setting (the CLI flag without dashes).
        name: &'static str,
        /// The value given, in words.
        value: String,
        /// What is allowed.
        expected: String,
    },
    /// The base airframe lacks something the search needs.
    #[error("design base `{name}`: {what}")]
    Base {
        /// The airframe's name.
        name: String,
        /// What is missing.
        what: String,
    },
    /// A candidate airframe could not be built.
    #[error(transparent)]
    Airframe(#[from] AirframeError),
    /// An allocation computation failed.
    #[error(transparent)]
    Allocation(#[from] AllocationError),
    /// The figure could not be drawn.
    #[error("design figure: cannot draw: {0}")]
    Plot(String),
}

/// Which spin patterns to search.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum SpinSearch {
    /// The base's spins only.
    Keep,
    /// Every assignment, one per symmetry class.
    All,
}

/// About which axes the rotors may tilt.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum TiltAxes {
    /// No tilt: every thrust axis along body −z.
    None,
    /// About the arm (`α`: the thrust leans along the tangent).
    Arm,
    /// About the tangent (`β`: the thrust leans outwards along the arm).
    Tangent,
    /// Both.
    Both,
}

impl TiltAxes {
    fn arm(self) -> bool {
        matches!(self, TiltAxes::Arm | TiltAxes::Both)
    }
    fn tangent(self) -> bool {
        matches!(self, TiltAxes::Tangent | TiltAxes::Both)
    }
}

/// How the tilt signs are chosen.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum TiltPattern {
    /// One shared magnitude with alternating sign `±(−1)^i` around the ring.
    Alternating,
    /// Every sign pattern on the grid, every rotor's own angle in the refinement.
    PerRotor,
}

/// What to search: the base airframe (positions, coefficients, mass, speed limits kept)
/// and the choices.
#[derive(Debug, Clone)]
pub struct DesignSpace {
    /// The frame whose arms are kept.
    pub base: Airframe,
    /// The spin patterns.
    pub spins: SpinSearch,
    /// The tilt axes.
    pub tilt_axes: TiltAxes,
    /// The tilt sign patterns.
    pub tilt_pattern: TiltPattern,
    /// The largest tilt, degrees (`0 < tilt_max ≤ 60`).
    pub tilt_max_deg: f64,
    /// The grid step of the magnitude, degrees (`0 < step ≤ tilt_max`).
    pub tilt_step_deg: f64,
    /// Refine the best grid points locally.
    pub refine: bool,
    /// How many of the best distinct grid points the refinement starts from.
    pub refine_starts: usize,
    /// Reversible motors: thrust down to `−f` × max, `f ∈ (0, 1]`.
    pub reversible: Option<f64>,
    /// The least hover efficiency `η = m g / Σ k_t |W_i|`, in `[0, 1]`.
    pub min_efficiency: f64,
    /// How many ranked designs to return.
    pub keep: usize,
}

impl DesignSpace {
    /// The default search on `base`: every spin class, tilt about both axes, per-rotor
    /// signs, `tilt_max` 30°, step 2.5°, refined, no reversible motors, no efficiency bound.
    pub fn new(base: Airframe) -> DesignSpace {
        DesignSpace {
            base,
            spins: SpinSearch::All,
            tilt_axes: TiltAxes::Both,
            tilt_pattern: TiltPattern::PerRotor,
            tilt_max_deg: DEFAULT_TILT_MAX_DEG,
            tilt_step_deg: DEFAULT_TILT_STEP_DEG,
            refine: true,
            refine_starts: REFINED,
            reversible: None,
            min_efficiency: 0.0,
            keep: DEFAULT_KEEP,
        }
    }

    /// Check every setting and the base (what [`search`] checks first).
    pub fn validate(&self) -> Result<(), DesignError> {
        let setting = |name, value: f64, expected: &str| {
            Err(DesignError::Setting { name, value: value.to_string(), expected: expected.into() })
        };
        if !(self.tilt_max_deg.is_finite() && self.tilt_max_deg > 0.0 && self.tilt_max_deg <= 60.0) {
            return setting("tilt-max", self.tilt_max_deg, "an angle in (0, 60] degrees");
        }
        if !(self.tilt_step_deg.is_finite() && self.tilt_step_deg > 0.0 && self.tilt_step_deg <= self.tilt_max_deg) {
            return setting("tilt-step", self.tilt_step_deg, "an angle in (0, tilt-max] degrees");
        }
        if self.tilt_max_deg / self.tilt_step_deg > 1000.0 {
            return setting("tilt-step", self.tilt_step_deg, "at most 1000 grid steps up to tilt-max");
        }
        if let Some(f) = self.reversible {
            if !(f.is_finite() && f > 0.0 && f <= 1.0) {
                return setting("reversible", f, "a fraction in (0, 1] of the maximum thrust");
            }
        }
        if !(self.min_efficiency.is_finite() && (0.0..=1.0).contains(&self.min_efficiency)) {
            return setting("min-efficiency", self.min_efficiency, "a number in [0, 1] (weight / thrust needed)");
        }
        if self.keep == 0 {
            return setting("keep", 0.0, "at least 1 design");
        }
        let n = self.base.rotor_count();
        let base_err = |what: String| Err(DesignError::Base { name: self.base.name().to_string(), what });
        if n < 4 {
            return base_err(format!("{n} rotors; the search needs at least 4"));
        }
        if self.base.mass().is_none() {
            return base_err("no mass: the objectives need the hover wrench m g".into());
        }
        self.base.effect_limits()?;
        if n > MAX_EXHAUSTIVE_ROTORS
            && (self.spins == SpinSearch::All
                || (self.tilt_axes != TiltAxes::None && self.tilt_pattern == TiltPattern::PerRotor))
        {
            return base_err(format!(
                "{n} rotors; the exhaustive spin search and per-rotor tilt signs take 2^n patterns, at most \
                 {MAX_EXHAUSTIVE_ROTORS} rotors (use --spins keep and --tilt-pattern alternating)"
            ));
        }
        if self.tilt_axes != TiltAxes::None {
            if let Some(i) = self.base.rotors().iter().position(|r| r.position.xy().norm() < 1e-9) {
                return base_err(format!("rotor {} sits on the body z axis: it has no arm to tilt about", i + 1));
            }
        }
        Ok(())
    }

    /// The grid's magnitudes, radians: `step, 2 step, …` below `tilt_max`, then `tilt_max`.
    pub fn magnitudes(&self) -> Vec<f64> {
        let mut out = Vec::new();
        let mut k = 1.0;
        while k * self.tilt_step_deg < self.tilt_max_deg - 1e-9 {
            out.push((k * self.tilt_step_deg).to_radians());
            k += 1.0;
        }
        out.push(self.tilt_max_deg.to_radians());
        out
    }

    /// The resolution in words, for the report.
    pub fn resolution(&self) -> String {
        let spins = match self.spins {
            SpinSearch::Keep => "the base's spins".to_string(),
            SpinSearch::All => "every spin assignment up to the frame's symmetries".to_string(),
        };
        if self.tilt_axes == TiltAxes::None {
            return format!("{spins}; no tilt");
        }
        let axes = match self.tilt_axes {
            TiltAxes::Arm => "about the arm",
            TiltAxes::Tangent => "about the tangent",
            _ => "about the arm or the tangent (one axis per grid point; both in the refinement)",
        };
        let pattern = match self.tilt_pattern {
            TiltPattern::Alternating => "alternating signs, one shared magnitude",
            TiltPattern::PerRotor => "every sign pattern on the grid, per-rotor angles in the refinement",
        };
        let refine = if self.refine {
            format!(
                "; the best {} grid points refined by coordinate search down to {:.3} deg",
                self.refine_starts,
                self.tilt_step_deg * REFINE_FINEST
            )
        } else {
            String::new()
        };
        format!(
            "{spins}; tilt {axes}, {pattern}, grid step {} deg up to {} deg{refine}",
            self.tilt_step_deg, self.tilt_max_deg
        )
    }
}

/// One rotor's tilt, radians: `arm` about the arm (`α`), `tangent` about the tangent (`β`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[cfg_attr(feature = "serde", derive(Serialize))]
pub struct Tilt {
    /// `α`, rad: positive leans the thrust along `e_t` (towards increasing azimuth).
    pub arm: f64,
    /// `β`, rad: positive leans the thrust outwards along the arm.
    pub tangent: f64,
}

/// The thrust axis of a rotor at `position` tilted by `tilt` (module docs), normalised to
/// the fixed point of the airframe's own normalisation, so that writing and reading it
/// back gives the same bits.
pub fn tilted_axis(position: &Vector3<f64>, tilt: Tilt) -> Vector3<f64> {
    let phi = position.y.atan2(position.x);
    let (er, et) = (Vector3::new(phi.cos(), phi.sin(), 0.0), Vector3::new(-phi.sin(), phi.cos(), 0.0));
    let (sa, ca) = tilt.arm.sin_cos();
    let (sb, cb) = tilt.tangent.sin_cos();
    let mut a = er * (sb * ca) + et * sa - Vector3::z() * (ca * cb);
    // `validate_rotor` normalises as (a / max|a_k|).normalize(): iterate to its fixed point.
    for _ in 0..8 {
        let next = (a / a.amax()).normalize();
        if next == a {
            break;
        }
        a = next;
    }
    a
}

/// Whether a design holds yaw after every single loss, and how clearly.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "kebab-case"))]
pub enum YawMargin {
    /// Some loss leaves the hover wrench on or outside the attainable set with yaw.
    None,
    /// Every loss keeps it inside, but by less than [`EDGE_FRACTION`] of the healthy ACAI.
    Edge,
    /// Every loss keeps it inside by at least [`EDGE_FRACTION`] of the healthy ACAI.
    Clear,
}

impl YawMargin {
    /// The classification of a worst post-loss ACAI `worst` against the healthy `healthy`
    /// and the hover thrust `m g` (zero within `RANK_TOLERANCE · m g`).
    pub fn classify(worst: f64, healthy: f64, weight: f64) -> YawMargin {
        if worst <= RANK_TOLERANCE * weight {
            YawMargin::None
        } else if worst < EDGE_FRACTION * healthy {
            YawMargin::Edge
        } else {
            YawMargin::Clear
        }
    }

    /// The word in tables.
    pub fn as_str(self) -> &'static str {
        match self {
            YawMargin::None => "none",
            YawMargin::Edge => "edge",
            YawMargin::Clear => "clear",
        }
    }
}

/// The objectives of one design (arrays in rotor order).
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
pub struct Objectives {
    /// ACAI of the healthy frame.
    pub acai_healthy: f64,
    /// ACAI with yaw after the complete loss of each rotor.
    pub acai_after_loss: Vec<f64>,
    /// Their minimum (the primary objective).
    pub worst_acai_after_loss: f64,
    /// ACAI without yaw after the complete loss of each rotor.
    pub acai_after_loss_without_yaw: Vec<f64>,
    /// Their minimum.
    pub worst_acai_without_yaw: f64,
    /// The worst post-loss ACAI relative to the healthy one.
    pub relative_margin: f64,
    /// The margin in words.
    pub yaw_margin: YawMargin,
    /// The least separation of the fault directions (`None`: `A` not surjective).
    pub least_separation: Option<f64>,
    /// Isolable, and every separation reaches the monitor's threshold.
    pub isolable_by_loop: bool,
    /// Physically ambiguous double-fault pairs.
    pub ambiguous_double_faults: usize,
    /// `η = m g / Σ k_t |W_i|` at the minimum-norm hover allocation.
    pub efficiency: f64,
    /// `1/η`: the thrust needed over the weight.
    pub thrust_per_weight: f64,
    /// `min_i (ω_max − ω_i)/ω_max` at that allocation.
    pub hover_speed_margin: f64,
    /// The reversible fraction of the comparison below (the search's, or
    /// [`REVERSIBLE_REFERENCE`]).
    pub reversible_fraction: f64,
    /// The worst post-loss ACAI with yaw of the same frame with reversible motors at
    /// that fraction.
    pub worst_acai_reversible: f64,
}

/// One design: the airframe and what it scores.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(Serialize))]
pub struct Design {
    /// Spins in rotor order, as `ccw`/`cw` words joined (`ccw cw ccw …`).
    pub spins: String,
    /// Tilt about the arm per rotor, degrees.
    pub tilt_arm_deg: Vec<f64>,
    /// Tilt about the tangent per rotor, degrees.
    pub tilt_tangent_deg: Vec<f64>,
    /// The reversible fraction the objectives assume, if any.
    pub reversible: Option<f64>,
    /// The objectives.
    pub objectives: Objectives,
    /// The airframe (not serialised: the TOML file is its form).
    #[cfg_attr(feature = "serde", serde(skip))]
    pub airframe: Airframe,
}

/// The search's result.
#[derive(Debug, Clone)]
#[cfg_attr(feature = "serde", derive(Serialize))]
pub struct SearchReport {
    /// The best designs, best first, distinct in their objectives.
    pub designs: Vec<Design>,
    /// The Pareto front of (worst post-loss ACAI with yaw, efficiency), by efficiency
    /// from high to low.
    pub front: Vec<Design>,
    /// The base frame as given.
    pub base: Design,
    /// The best design of the alternating pattern alone (same grid), for comparison.
    pub best_alternating: Option<Design>,
    /// The frame's symmetries found (rotations and reflections, identity included).
    pub symmetries: usize,
    /// Spin classes searched.
    pub spin_classes: usize,
    /// Candidates evaluated.
    pub evaluated: usize,
    /// What was searched, in words.
    pub resolution: String,
}

/// Screening figures of a candidate (rank key material).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Score {
    feasible: bool,
    worst: f64,
    without_yaw: f64,
    efficiency: f64,
}

impl Score {
    /// Lexicographic rank key: larger is better.
    fn better(&self, o: &Score) -> bool {
        let key = |s: &Score| (s.feasible as u8, s.worst, s.without_yaw, s.efficiency);
        key(self).partial_cmp(&key(o)) == Some(std::cmp::Ordering::Greater)
    }
}

/// A candidate: spin signs and tilts, with its score.
#[derive(Debug, Clone)]
struct Candidate {
    spins: Vec<Spin>,
    tilts: Vec<Tilt>,
    alternating: bool,
    score: Score,
}

/// The evaluation context shared by every candidate.
struct Evaluator<'a> {
    base: &'a Airframe,
    limits: Vec<[f64; 2]>,
    g: [f64; 4],
    min_efficiency: f64,
}

impl<'a> Evaluator<'a> {
    fn new(base: &'a Airframe, reversible: Option<f64>, min_efficiency: f64) -> Result<Self, DesignError> {
        let limits = signed_limits(&base.effect_limits()?, reversible);
        let mass = base.mass().ok_or_else(|| DesignError::Base { name: base.name().into(), what: "no mass".into() })?;
        Ok(Evaluator { base, limits, g: acai::hover_wrench(mass), min_efficiency })
    }

    fn matrix(&self, spins: &[Spin], tilts: &[Tilt]) -> AllocationMatrix {
        AllocationMatrix::from_columns(
            self.base
                .rotors()
                .iter()
                .zip(spins.iter().zip(tilts))
                .map(|(r, (s, t))| rotor(r, *s, *t).allocation_column()),
        )
    }

    fn score(&self, spins: &[Spin], tilts: &[Tilt]) -> Score {
        let a = self.matrix(spins, tilts);
        let zero = |x: f64| if x.abs() <= RANK_TOLERANCE * self.g[3] { 0.0 } else { x };
        let normals = FacetNormals::new(&a);
        let healthy = normals.index(&self.limits, &self.g).unwrap_or(f64::NEG_INFINITY);
        let (mut worst, mut without) = (f64::INFINITY, f64::INFINITY);
        for i in 0..a.rotor_count() {
            let lost = lose(&self.limits, i);
            worst = worst.min(normals.index(&lost, &self.g).unwrap_or(f64::NEG_INFINITY));
            without = without.min(reduced::acai_without_yaw(&a, &lost, &self.g).unwrap_or(f64::NEG_INFINITY));
        }
        let efficiency = hover_allocation(&a, &self.g).map_or(0.0, |w| efficiency(self.base, &w, self.g[3]));
        Score {
            feasible: healthy > 0.0 && efficiency >= self.min_efficiency,
            worst: zero(worst),
            without_yaw: zero(without),
            efficiency,
        }
    }

    fn candidate(&self, spins: &[Spin], tilts: Vec<Tilt>, alternating: bool) -> Candidate {
        let score = self.score(spins, &tilts);
        Candidate { spins: spins.to_vec(), tilts, alternating, score }
    }
}

/// A copy of `base` with spin `spin` and its axis tilted by `tilt`.
fn rotor(base: &Rotor, spin: Spin, tilt: Tilt) -> Rotor {
    let mut r = base.clone();
    r.spin = spin;
    r.axis = tilted_axis(&base.position, tilt);
    r
}

/// `limits` with every lower bound at `−f hi` when `f` is given (reversible motors).
pub fn signed_limits(limits: &[[f64; 2]], reversible: Option<f64>) -> Vec<[f64; 2]> {
    match reversible {
        Some(f) => limits.iter().map(|[_, hi]| [-f * hi, *hi]).collect(),
        None => limits.to_vec(),
    }
}

fn lose(limits: &[[f64; 2]], i: usize) -> Vec<[f64; 2]> {
    let mut out = limits.to_vec();
    out[i] = [0.0, 0.0];
    out
}

/// The minimum-norm hover allocation `W = A⁺ G = (DA)ᵀ ((DA)(DA)ᵀ)⁻¹ D G` (on the
/// row-equilibrated `D A`, the same solution); `None` when `A` is not surjective.
pub fn hover_allocation(a: &AllocationMatrix, g: &[f64; 4]) -> Option<Vec<f64>> {
    let da = a.equilibrated();
    let d = a.row_scales();
    let n = a.rotor_count();
    let mut m = Matrix4::<f64>::zeros();
    for r in 0..4 {
        for c in 0..4 {
            m[(r, c)] = (0..n).map(|k| da[(r, k)] * da[(c, k)]).sum();
        }
    }
    let y = m.try_inverse()? * Vector4::new(d[0] * g[0], d[1] * g[1], d[2] * g[2], d[3] * g[3]);
    let w: Vec<f64> = (0..n).map(|k| (0..4).map(|r| da[(r, k)] * y[r]).sum()).collect();
    w.iter().all(|x| x.is_finite()).then_some(w)
}

/// `η = m g / Σ k_t |W_i|`.
fn efficiency(base: &Airframe, w: &[f64], weight: f64) -> f64 {
    let thrust: f64 = base.rotors().iter().zip(w).map(|(r, x)| r.thrust_coefficient * x.abs()).sum();
    if thrust > 0.0 {
        weight / thrust
    } else {
        0.0
    }
}

/// Every objective of the airframe `airframe` with the effect limits of reversible
/// fraction `reversible` (none: its own limits), with the computations `check` makes.
pub fn objectives(airframe: &Airframe, reversible: Option<f64>) -> Result<Objectives, DesignError> {
    let a = airframe.allocation_matrix();
    let n = a.rotor_count();
    let mass =
        airframe.mass().ok_or_else(|| DesignError::Base { name: airframe.name().into(), what: "no mass".into() })?;
    let g = acai::hover_wrench(mass);
    let own = airframe.effect_limits()?;
    let limits = signed_limits(&own, reversible);
    let normals = FacetNormals::new(&a);
    let index = |l: &[[f64; 2]]| normals.index(l, &g).unwrap_or(f64::NEG_INFINITY);
    let healthy = index(&limits);
    let mut after = Vec::with_capacity(n);
    let mut without = Vec::with_capacity(n);
    for i in 0..n {
        let lost = acai::with_loss(&limits, i, 0.0)
            .map_err(|e| DesignError::Base { name: airframe.name().into(), what: e.to_string() })?;
        after.push(index(&lost));
        without.push(reduced::acai_without_yaw(&a, &lost, &g).unwrap_or(f64::NEG_INFINITY));
    }
    let worst = after.iter().copied().fold(f64::INFINITY, f64::min);
    let worst_without = without.iter().copied().fold(f64::INFINITY, f64::min);
    let reference = reversible.unwrap_or(REVERSIBLE_REFERENCE);
    let rev = signed_limits(&own, Some(reference));
    let worst_rev = (0..n).map(|i| index(&lose(&rev, i))).fold(f64::INFINITY, f64::min);

    // Separation as the review computes it: the isolator on D A.
    let report = crate::allocation::assumptions::check(&a)?;
    let least_separation = if report.surjective {
        let iso = Isolator::new(&AllocationMatrix::from_faer(a.equilibrated().as_ref())?)
            .map_err(|e| DesignError::Base { name: airframe.name().into(), what: e.to_string() })?;
        Some((0..n).map(|i| iso.separation(i)).fold(f64::INFINITY, f64::min))
    } else {
        None
    };
    let min_confidence = MonitorConfig::default().min_confidence;
    let isolable_by_loop = report.isolable && least_separation.is_some_and(|s| s >= min_confidence);
    let df = double_fault::double_faults(&a)?;
    let w = hover_allocation(&a, &g);
    let eta = w.as_ref().map_or(0.0, |w| efficiency(airframe, w, g[3]));
    let speed_margin = w.as_ref().map_or(f64::NEG_INFINITY, |w| {
        airframe
            .rotors()
            .iter()
            .zip(w)
            .map(|(r, x)| {
                let max = r.max_speed.unwrap_or(f64::INFINITY);
                (max - x.max(0.0).sqrt()) / max
            })
            .fold(f64::INFINITY, f64::min)
    });
    Ok(Objectives {
        acai_healthy: healthy,
        acai_after_loss: after,
        worst_acai_after_loss: worst,
        acai_after_loss_without_yaw: without,
        worst_acai_without_yaw: worst_without,
        relative_margin: if healthy > 0.0 { worst / healthy } else { 0.0 },
        yaw_margin: YawMargin::classify(worst, healthy, g[3]),
        least_separation,
        isolable_by_loop,
        ambiguous_double_faults: df.physical.len(),
        efficiency: eta,
        thrust_per_weight: if eta > 0.0 { 1.0 / eta } else { f64::INFINITY },
        hover_speed_margin: speed_margin,
        reversible_fraction: reference,
        worst_acai_reversible: worst_rev,
    })
}

/// The airframe of spins `spins` and tilts `tilts` on the arms of `base`, named `name`.
pub fn build_airframe(base: &Airframe, name: &str, spins: &[Spin], tilts: &[Tilt]) -> Result<Airframe, DesignError> {
    let rotors: Vec<Rotor> =
        base.rotors().iter().zip(spins.iter().zip(tilts)).map(|(r, (s, t))| rotor(r, *s, *t)).collect();
    let mut b = Airframe::builder(name).aero(base.aero());
    if let Some(m) = base.mass() {
        b = b.mass(m);
    }
    if let Some(j) = base.inertia() {
        b = b.inertia(j);
    }
    for r in rotors {
        b = b.rotor(r);
    }
    Ok(b.build()?)
}

/// `ccw cw ccw …`.
pub fn spin_words(spins: &[Spin]) -> String {
    spins.iter().map(|s| s.as_str()).collect::<Vec<_>>().join(" ")
}

/// The tilts of the base's own axes (its `α`, `β` read back from each axis).
fn base_tilts(base: &Airframe) -> Vec<Tilt> {
    base.rotors()
        .iter()
        .map(|r| {
            let phi = r.position.y.atan2(r.position.x);
            let (er, et) = (Vector3::new(phi.cos(), phi.sin(), 0.0), Vector3::new(-phi.sin(), phi.cos(), 0.0));
            let arm = r.axis.dot(&et).clamp(-1.0, 1.0).asin();
            let tangent = (r.axis.dot(&er)).atan2(-r.axis.z);
            Tilt { arm, tangent }
        })
        .collect()
}

fn design(
    base: &Airframe,
    name: &str,
    spins: &[Spin],
    tilts: &[Tilt],
    reversible: Option<f64>,
) -> Result<Design, DesignError> {
    let airframe = build_airframe(base, name, spins, tilts)?;
    let objectives = objectives(&airframe, reversible)?;
    Ok(Design {
        spins: spin_words(spins),
        tilt_arm_deg: tilts.iter().map(|t| t.arm.to_degrees()).collect(),
        tilt_tangent_deg: tilts.iter().map(|t| t.tangent.to_degrees()).collect(),
        reversible,
        objectives,
        airframe,
    })
}

/// The grid of one spin class: the flat frame, then every (axis, sign pattern, magnitude).
fn grid(space: &DesignSpace, ev: &Evaluator, spins: &[Spin], magnitudes: &[f64]) -> Vec<Candidate> {
    let n = spins.len();
    let flat = vec![Tilt::default(); n];
    let mut out = vec![ev.candidate(spins, flat, true)];
    let alternating: Vec<i32> = (0..n).map(|i| if i.is_multiple_of(2) { 1 } else { -1 }).collect();
    let patterns: Vec<(Vec<i32>, bool)> = match space.tilt_pattern {
        TiltPattern::Alternating => vec![(alternating.clone(), true), (alternating.iter().map(|s| -s).collect(), true)],
        TiltPattern::PerRotor => (0..1u32 << n)
            .map(|bits| {
                let p: Vec<i32> = (0..n).map(|i| if bits >> i & 1 == 1 { -1 } else { 1 }).collect();
                let alt = p == alternating || p.iter().zip(&alternating).all(|(a, b)| a == &-b);
                (p, alt)
            })
            .collect(),
    };
    let mut axes = Vec::new();
    if space.tilt_axes.arm() {
        axes.push(true);
    }
    if space.tilt_axes.tangent() {
        axes.push(false);
    }
    for &arm in &axes {
        for (p, alt) in &patterns {
            for &m in magnitudes {
                let tilts: Vec<Tilt> = p
                    .iter()
                    .map(|&s| {
                        let x = s as f64 * m;
                        if arm {
                            Tilt { arm: x, tangent: 0.0 }
                        } else {
                            Tilt { arm: 0.0, tangent: x }
                        }
                    })
                    .collect();
                out.push(ev.candidate(spins, tilts, *alt));
            }
        }
    }
    out
}

/// Coordinate search from `start` (module docs).
fn refine(space: &DesignSpace, ev: &Evaluator, start: &Candidate, evaluated: &mut usize) -> Candidate {
    let max = space.tilt_max_deg.to_radians();
    let mut best = start.clone();
    let mut step = 0.5 * space.tilt_step_deg.to_radians();
    let finest = space.tilt_step_deg.to_radians() * REFINE_FINEST * (1.0 - 1e-9);
    let n = best.tilts.len();
    // Variables: (rotor or None for the shared magnitude, arm axis?).
    let mut vars: Vec<(Option<usize>, bool)> = Vec::new();
    for arm in [true, false] {
        if (arm && !space.tilt_axes.arm()) || (!arm && !space.tilt_axes.tangent()) {
            continue;
        }
        if start.alternating && space.tilt_pattern == TiltPattern::Alternating {
            vars.push((None, arm));
        } else {
            vars.extend((0..n).map(|i| (Some(i), arm)));
        }
    }
    let alt = |i: usize| if i.is_multiple_of(2) { 1.0 } else { -1.0 };
    while step >= finest {
        let mut improved = false;
        for &(rotor, arm) in &vars {
            for dir in [1.0, -1.0] {
                let mut tilts = best.tilts.clone();
                let moved = |t: &mut Tilt, sign: f64| {
                    let x = if arm { &mut t.arm } else { &mut t.tangent };
                    *x = (*x + sign * dir * step).clamp(-max, max);
                };
                match rotor {
                    Some(i) => moved(&mut tilts[i], 1.0),
                    None => {
                        // The shared magnitude: the sign pattern's phase from rotor 1.
                        let phase = {
                            let x = if arm { tilts[0].arm } else { tilts[0].tangent };
                            if x < 0.0 {
                                -1.0
                            } else {
                                1.0
                            }
                        };
                        for (i, t) in tilts.iter_mut().enumerate() {
                            moved(t, phase * alt(i));
                        }
                    }
                }
                if tilts == best.tilts {
                    continue;
                }
                let c = ev.candidate(&best.spins, tilts, best.alternating && rotor.is_none());
                *evaluated += 1;
                if c.score.better(&best.score) {
                    best = c;
                    improved = true;
                }
            }
        }
        if !improved {
            step *= 0.5;
        }
    }
    best
}

/// The indices of the non-dominated points of `(worst, efficiency)`, both maximised,
/// among the feasible ones; by efficiency from high to low, equal points once.
fn pareto(points: &[(f64, f64)]) -> Vec<usize> {
    let mut order: Vec<usize> = (0..points.len()).collect();
    order.sort_by(|&i, &j| points[j].1.total_cmp(&points[i].1).then(points[j].0.total_cmp(&points[i].0)));
    let mut out = Vec::new();
    let mut best_worst = f64::NEG_INFINITY;
    for i in order {
        if points[i].0 > best_worst {
            best_worst = points[i].0;
            out.push(i);
        }
    }
    out
}

/// Search `space` (module docs). `progress(done, total)` is called after each spin class
/// (from any thread with the `parallel` feature; the pool is the caller's).
pub fn search(space: &DesignSpace, progress: &(dyn Fn(usize, usize) + Sync)) -> Result<SearchReport, DesignError> {
    space.validate()?;
    let base = &space.base;
    let n = base.rotor_count();
    let syms = symmetries(base);
    let classes: Vec<Vec<Spin>> = match space.spins {
        SpinSearch::Keep => vec![base.rotors().iter().map(|r| r.spin).collect()],
        SpinSearch::All => canonical_spin_classes(n, &syms),
    };
    let ev = Evaluator::new(base, space.reversible, space.min_efficiency)?;
    let magnitudes = if space.tilt_axes == TiltAxes::None { Vec::new() } else { space.magnitudes() };
    let done = AtomicUsize::new(0);
    let total = classes.len();
    let per_class = |spins: &Vec<Spin>| {
        let g = grid(space, &ev, spins, &magnitudes);
        progress(done.fetch_add(1, Ordering::Relaxed) + 1, total);
        g
    };
    #[cfg(feature = "parallel")]
    let grids: Vec<Vec<Candidate>> = {
        use rayon::prelude::*;
        classes.par_iter().map(per_class).collect()
    };
    #[cfg(not(feature = "parallel"))]
    let grids: Vec<Vec<Candidate>> = classes.iter().map(per_class).collect();
    let mut all: Vec<Candidate> = grids.into_iter().flatten().collect();
    let mut evaluated = all.len();

    // Rank: the grid's best distinct points, refined.
    let rank = |v: &mut Vec<Candidate>| {
        v.sort_by(|a, b| {
            if a.score.better(&b.score) {
                std::cmp::Ordering::Less
            } else if b.score.better(&a.score) {
                std::cmp::Ordering::Greater
            } else {
                std::cmp::Ordering::Equal
            }
        })
    };
    rank(&mut all);
    if space.refine && space.tilt_axes != TiltAxes::None {
        let starts: Vec<Candidate> = distinct(&all, space.refine_starts, ev.g[3]).into_iter().cloned().collect();
        for s in &starts {
            let r = refine(space, &ev, s, &mut evaluated);
            all.push(r);
        }
        // The best alternating point refined with its shared magnitude too.
        if let Some(alt) = all.iter().find(|c| c.alternating && c.score.feasible).cloned() {
            let mut sub = space.clone();
            sub.tilt_pattern = TiltPattern::Alternating;
            let r = refine(&sub, &ev, &alt, &mut evaluated);
            all.push(r);
        }
        rank(&mut all);
    }
    let feasible: Vec<&Candidate> = all.iter().filter(|c| c.score.feasible).collect();
    let name = |k: usize| format!("{} design {k}", base.name());
    let mut designs = Vec::new();
    for (k, c) in distinct_refs(&feasible, space.keep, ev.g[3]).into_iter().enumerate() {
        designs.push(design(base, &name(k + 1), &c.spins, &c.tilts, space.reversible)?);
    }
    let points: Vec<(f64, f64)> = feasible.iter().map(|c| (c.score.worst, c.score.efficiency)).collect();
    let mut front = Vec::new();
    for (k, i) in pareto(&points).into_iter().enumerate() {
        let c = feasible[i];
        front.push(design(base, &format!("{} front {}", base.name(), k + 1), &c.spins, &c.tilts, space.reversible)?);
    }
    let best_alternating = match feasible.iter().find(|c| c.alternating) {
        Some(c) => {
            Some(design(base, &format!("{} best alternating", base.name()), &c.spins, &c.tilts, space.reversible)?)
        }
        None => None,
    };
    let base_spins: Vec<Spin> = base.rotors().iter().map(|r| r.spin).collect();
    let base_design = Design {
        spins: spin_words(&base_spins),
        tilt_arm_deg: base_tilts(base).iter().map(|t| t.arm.to_degrees()).collect(),
        tilt_tangent_deg: base_tilts(base).iter().map(|t| t.tangent.to_degrees()).collect(),
        reversible: space.reversible,
        objectives: objectives(base, space.reversible)?,
        airframe: base.clone(),
    };
    Ok(SearchReport {
        designs,
        front,
        base: base_design,
        best_alternating,
        symmetries: syms.len(),
        spin_classes: classes.len(),
        evaluated,
        resolution: space.resolution(),
    })
}

/// Two scores equal to 1e-9 relative in every figure (equivalent designs).
fn same(a: &Score, b: &Score, weight: f64) -> bool {
    let close = |x: f64, y: f64, scale: f64| (x - y).abs() <= 1e-9 * scale;
    close(a.worst, b.worst, weight)
        && close(a.without_yaw, b.without_yaw, weight)
        && close(a.efficiency, b.efficiency, 1.0)
}

fn distinct(sorted: &[Candidate], k: usize, weight: f64) -> Vec<&Candidate> {
    let refs: Vec<&Candidate> = sorted.iter().collect();
    distinct_refs(&refs, k, weight)
}

fn distinct_refs<'c>(sorted: &[&'c Candidate], k: usize, weight: f64) -> Vec<&'c Candidate> {
    let mut out: Vec<&Candidate> = Vec::new();
    for c in sorted {
        if out.len() == k {
            break;
        }
        if !out.iter().any(|o| same(&o.score, &c.score, weight)) {
            out.push(c);
        }
    }
    out
}

#[cfg(test)]
mod tests;
