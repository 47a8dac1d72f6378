//! Fault isolation, Algorithm 1 of §3.2: which rotor lost effectiveness, and by how much.
//!
//! ## The problem (eqs. 15–33)
//! The controller commands the actuator effect `W̄ ∈ Rⁿ` (squared rotor speeds, after
//! saturation); the identifier returns the wrench `χ̂ = [τx, τy, τz, T]`. A fault of
//! rotor `i` with factor `α_i ∈ [0, 1]` makes the true wrench `χ = A Λ_i W̄`, with
//! `Λ_i = diag(1, …, α_i, …, 1)` (eq. 5). With `Ŵ = A⁺χ̂` (eq. 16) and an orthonormal
//! basis `N` of `Null(A)` (eq. 17), each hypothesis "rotor `i` is faulty" is the
//! least-squares problem (eqs. 29–30)
//!
//! ```text
//! [N  Γ_i] [ν; 1 − α_i] ≈ W̄ − Ŵ,        Γ_i = W̄_i e_i,
//! ```
//!
//! the faulty rotor is the hypothesis with the smallest residual (eq. 31), the isolated
//! effect is `Ŵ* = Ŵ + N ν*` (eq. 33) and the fault factors are `Λ̂` with `Ŵ* = Λ̂ W̄`.
//! [`isolate_reference`] solves these `n` problems literally with faer pseudo-inverses:
//! it is the oracle.
//!
//! ## The closed form used in the loop ([`Isolator`])
//! Let `P = I − N Nᵀ = A⁺A` (the projector onto the row space of `A`), `p_i = P_ii`
//! (the *leverage* of rotor `i`, `p_i = a_iᵀ(AAᵀ)⁻¹a_i`), and the *deficit*
//! `d⊥ = P(W̄ − Ŵ) = A⁺(A W̄ − χ̂)`. Then, for `W̄_i ≠ 0` and `p_i > 0`
//! (`proofs/isolation_fast_equals_reference.md`):
//!
//! ```text
//! c_i            = d⊥_i / p_i                  (the lost effect (1 − α_i) W̄_i)
//! α_i            = 1 − c_i / W̄_i
//! residual_i     = ‖d⊥ − c_i P e_i‖            (= sqrt(‖d⊥‖² − d⊥_i² / p_i))
//! Ŵ*  (rotor i)  = W̄ − d⊥ − c_i e_i + c_i P e_i
//! ```
//!
//! so one call costs `8n` multiply-adds for `d⊥` and `O(n)` for the residuals, plus `n`
//! for each hypothesis that explains more than 99.99 % of `‖d⊥‖²` (usually one): no
//! factorisation, no allocation. The short form `‖d⊥‖² − d⊥_i²/p_i` of the squared
//! residual is used only when it keeps at least 12 digits; for the hypotheses that explain
//! nearly all of the deficit (the right one, with a good wrench) it would lose half of
//! them to cancellation (`1e-8` relative in the residual), and the residual vector
//! `d⊥ − c_i P e_i` is summed instead.
//!
//! ## Outcomes and confidence
//! `cos φ_k` is the cosine of the angle between the deficit `d⊥` and the direction
//! `P e_k` a fault of rotor `k` would produce; `residual_k² = ‖d⊥‖² (1 − cos² φ_k)`. The
//! **confidence** is the normalised gap between the best and the runner-up hypothesis,
//!
//! ```text
//! confidence = (residual_second² − residual_best²) / ‖d⊥‖²  = cos² φ_best − cos² φ_second ∈ [0, 1],
//! ```
//!
//! scale-free (it does not depend on the units of the wrench or on the size of `W̄`).
//! For an exact wrench and a fault of rotor `i` it equals the rotor's
//! [separation](Isolator::separation) `1 − max_{j≠i} cos² θ_ij` (`θ_ij` the angle between
//! `P e_i` and `P e_j`); it is `0` exactly when the two best hypotheses explain the deficit
//! equally well, as they always do for a parallel pair of columns. See [`Outcome`] for the
//! decision.

//!
//! ## Example
//! ```
//! use rotor_ftc::airframe::presets;
//! use rotor_ftc::isolation::{Isolator, Outcome};
//!
//! let a = presets::paper_hexarotor().allocation_matrix();
//! let isolator = Isolator::new(&a)?;            // factorises A once
//! let mut out = isolator.new_result();          // preallocated buffers
//! let commanded = [1.5e5; 6];                   // W̄ (rad²/s²)
//! let mut actual = commanded;
//! actual[2] *= 0.4;                             // rotor 3 keeps 40 %
//! let wrench = a.wrench(&actual);               // χ̂, here exact
//! isolator.isolate(&commanded, &wrench, &mut out)?; // no allocation
//! let Outcome::Isolated { rotor, alpha } = out.outcome else { panic!("{:?}", out.outcome) };
//! assert_eq!(rotor, 2);
//! assert!((alpha - 0.4).abs() < 1e-9);
//! # Ok::<(), rotor_ftc::isolation::IsolationError>(())
//! ```

pub mod detector;
pub mod monitor;
pub mod reconstruction;
pub mod review;

/// A declared fault, as both decisions report it (the sequential detector's
/// [`detector::DetectorEvent::Declared`] and the paper's [`monitor::FaultMonitor`]);
/// defined in [`monitor`], whose path `isolation::monitor::Declaration` keeps working.
pub use monitor::Declaration;

use faer::Mat;
use thiserror::Error;

use crate::allocation::{AllocationError, AllocationMatrix};

/// A rotor whose leverage `p_i = P_ii` is at most this is *dead* for the isolator: its
/// column is (numerically) zero or in the span of nothing the wrench can see, so no
/// deficit can point at it (e.g. a rotor reconstructed with `α̂ = 0`). `p_i ∈ [0, 1]` is
/// unit-free; `1e-12` is a column a million times shorter than a typical one.
pub const DEAD_LEVERAGE: f64 = 1e-12;

/// The squared residual of a hypothesis is summed from the residual vector (`n` terms)
/// instead of the short form `‖d⊥‖² − d⊥_i²/p_i` when the short form is at most this
/// fraction of `‖d⊥‖²`: there the subtraction would lose more than 4 of the 16 digits.
const EXACT_RESIDUAL_FRACTION: f64 = 1e-4;

/// Why the isolator could not be built or run.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum IsolationError {
    /// The allocation matrix could not be factorised.
    #[error(transparent)]
    Allocation(#[from] AllocationError),
    /// Algorithm 1 needs `rank(A) = 4` (Assumption 4): otherwise part of the wrench
    /// deficit is invisible to every hypothesis.
    #[error("isolator: the allocation matrix has rank {rank}, expected 4 (Assumption 4, eq. 13)")]
    NotSurjective {
        /// Numerical rank found.
        rank: usize,
    },
    /// The commanded effect `W̄` has the wrong number of entries.
    #[error("isolator: commanded effect has {got} entries, expected {expected} (one per rotor)")]
    CommandedLength {
        /// Rotor count of the allocation matrix.
        expected: usize,
        /// Entries given.
        got: usize,
    },
    /// An input is NaN or infinite.
    #[error("isolator: {input}[{index}] is {value}, expected a finite number")]
    NotFinite {
        /// Which input: `"commanded"` or `"wrench"`.
        input: &'static str,
        /// 0-based index into it.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A negative commanded effect (an effect is a squared rotor speed).
    #[error("isolator: the commanded effect of rotor {} is {value}, expected >= 0 (a squared rotor speed, rad^2/s^2)", index + 1)]
    NegativeEffect {
        /// 0-based rotor.
        index: usize,
        /// The value found.
        value: f64,
    },
    /// A setting is out of its range.
    #[error("isolator setting `{name}` is {value}, expected {expected}")]
    InvalidSetting {
        /// The field name.
        name: &'static str,
        /// The value given.
        value: f64,
        /// What is allowed.
        expected: &'static str,
    },
    /// A fault factor outside `[0, 1]` is not acted on (§4.1).
    #[error("fault factor of rotor {} is {alpha}, expected a number in [0, 1] (not acted on)", rotor + 1)]
    AlphaOutOfRange {
        /// 0-based rotor.
        rotor: usize,
        /// The factor given.
        alpha: f64,
    },
    /// A rotor index beyond the rotor count.
    #[error("rotor {} does not exist: the airframe has {rotors} rotors", rotor + 1)]
    RotorOutOfRange {
        /// 0-based rotor.
        rotor: usize,
        /// Rotor count.
        rotors: usize,
    },
    /// A further fault would not be isolable on the reconstructed allocation (Remark 5).
    #[error("a further fault is not isolable: {reason}")]
    NotIsolable {
        /// Why, with 1-based rotor numbers.
        reason: String,
    },
    /// faer's SVD did not converge (reference isolator only).
    #[error("reference isolator: the SVD of [N Γ_{rotor}] did not converge")]
    SvdFailed {
        /// 0-based hypothesis.
        rotor: usize,
    },
}

/// Tolerances of the isolator's decision; all scale-free. See [`Outcome`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct IsolatorSettings {
    /// `confidence ≤ ambiguity_tolerance` ⇒ [`Outcome::Ambiguous`]. Default `1e-9`: an
    /// exactly parallel pair gives a confidence of the order of the rounding error
    /// (`1e-16`), whatever the noise; a merely close pair is left to the caller's
    /// confidence threshold (see [`monitor`]).
    pub ambiguity_tolerance: f64,
    /// The best rotor is [`Outcome::NotIdentifiable`] when `|W̄_i| ≤ min_command_ratio ·
    /// max_k |W̄_k|`: eq. (19) needs `W̄_i ≠ 0`, and `α̂_i − α_i` grows like `1/W̄_i`
    /// (`proofs/isolation_error_bound.md`). Default `1e-3` (a rotor below about 3 % of
    /// the fastest rotor's speed, since `W = ω²`).
    pub min_command_ratio: f64,
    /// `‖d⊥‖ ≤ healthy_tolerance · ‖W̄‖` ⇒ [`Outcome::Healthy`]: the identified wrench is
    /// the commanded one to rounding, every hypothesis fits with `α = 1`. Default `1e-12`.
    pub healthy_tolerance: f64,
}

impl Default for IsolatorSettings {
    fn default() -> Self {
        IsolatorSettings { ambiguity_tolerance: 1e-9, min_command_ratio: 1e-3, healthy_tolerance: 1e-12 }
    }
}

impl IsolatorSettings {
    fn validate(&self) -> Result<(), IsolationError> {
        let fields = [
            ("ambiguity_tolerance", self.ambiguity_tolerance, 1.0),
            ("min_command_ratio", self.min_command_ratio, 1.0),
            ("healthy_tolerance", self.healthy_tolerance, 1.0),
        ];
        for (name, value, max) in fields {
            if !(value.is_finite() && (0.0..max).contains(&value)) {
                return Err(IsolationError::InvalidSetting { name, value, expected: "a number in [0, 1)" });
            }
        }
        Ok(())
    }
}

/// The isolator's verdict on one (W̄, χ̂) pair. Rotors are 0-based.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// `A W̄ = χ̂` to rounding ([`IsolatorSettings::healthy_tolerance`]): nothing is lost.
    Healthy,
    /// Eq. (31)'s argmin is unique: `rotor` with fault factor `alpha` (eq. 32). `alpha` is
    /// the best *explanation*, not a fault declaration: near 1 it is noise; outside
    /// `[0, 1]` it is not physical (§4.1). Deciding is [`monitor`]'s job.
    Isolated {
        /// 0-based rotor.
        rotor: usize,
        /// `α̂` of eq. (32).
        alpha: f64,
    },
    /// The deficit points at `rotor`, but its commanded effect is zero or too small
    /// ([`IsolatorSettings::min_command_ratio`]) to say by how much it failed (eq. 19
    /// needs `W̄_i ≠ 0`).
    NotIdentifiable {
        /// 0-based rotor.
        rotor: usize,
        /// Its commanded effect `W̄_i`.
        commanded: f64,
    },
    /// The two best hypotheses explain the deficit equally well (confidence ≤
    /// [`IsolatorSettings::ambiguity_tolerance`]): e.g. parallel columns, eq. (14) fails.
    Ambiguous {
        /// The best two 0-based rotors (lowest index first on an exact tie).
        rotors: [usize; 2],
        /// Their `α̂`.
        alphas: [f64; 2],
    },
}

/// The output of [`Isolator::isolate`]: preallocated by [`Isolator::new_result`] and
/// overwritten by every call. Rotor indices are 0-based.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct Isolation {
    /// The decision.
    pub outcome: Outcome,
    /// Eq. (31)'s argmin (the lowest index on a tie), whatever the outcome.
    pub best: usize,
    /// The hypothesis with the second smallest residual (the lowest index on a tie).
    pub runner_up: usize,
    /// `‖[N Γ_i][ν*; 1 − α_i*] − (W̄ − Ŵ)‖` for every hypothesis `i` (eq. 31).
    pub residuals: Vec<f64>,
    /// `α_i*` for every hypothesis (eq. 30); `1` for a rotor commanded exactly zero or
    /// dead (the minimum-norm least-squares solution then leaves `α` at 1).
    pub alphas: Vec<f64>,
    /// The isolated effect `Ŵ* = Ŵ + N ν*` of the best hypothesis (eq. 33).
    pub effect: Vec<f64>,
    /// The fault factors `Λ̂` with `Ŵ* = Λ̂ W̄`: `Ŵ*_k / W̄_k`, and `1` where `W̄_k = 0`.
    /// Entry `best` equals `alphas[best]` (the residual is orthogonal to `e_best`).
    pub factors: Vec<f64>,
    /// The normalised residual gap between the best and the runner-up hypothesis (module docs).
    pub confidence: f64,
    /// `‖d⊥‖ = ‖A⁺(A W̄ − χ̂)‖`, the deficit that the hypotheses explain.
    pub deficit_norm: f64,
    /// The deficit `d⊥ = A⁺(A W̄ − χ̂)` itself.
    pub deficit: Vec<f64>,
}

impl Isolation {
    /// Buffers for `n` rotors, before any call: `Healthy`, residuals 0, factors 1.
    pub(crate) fn empty(n: usize) -> Isolation {
        Isolation {
            outcome: Outcome::Healthy,
            best: 0,
            runner_up: 0,
            residuals: vec![0.0; n],
            alphas: vec![1.0; n],
            effect: vec![0.0; n],
            factors: vec![1.0; n],
            confidence: 0.0,
            deficit_norm: 0.0,
            deficit: vec![0.0; n],
        }
    }
}

impl Isolation {
    /// The isolated rotor and `α̂` when the outcome is [`Outcome::Isolated`].
    pub fn isolated(&self) -> Option<(usize, f64)> {
        match self.outcome {
            Outcome::Isolated { rotor, alpha } => Some((rotor, alpha)),
            _ => None,
        }
    }
}

/// How much wrench error an exact single fault can take before eq. (31) picks another
/// rotor ([`Isolator::noise_margin`]). Rotors are 0-based.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseMargin {
    /// `m_i`: the smallest `‖D δ‖` that flips the decision, over `‖D c a_i‖`.
    pub relative: f64,
    /// The rotor whose hypothesis takes over at the margin.
    pub rival: usize,
    /// The smallest flipping error `δ*` for a unit lost effect (`c = 1` rad²/s²), in the
    /// units of `A`'s rows (N·m for τx, τy, τz and N for T): for a loss `c`, `c δ*`.
    pub wrench_per_lost_effect: [f64; 4],
}

/// Everything Algorithm 1 needs that depends on `A` alone, for the closed form of the
/// module docs. Building it factorises `A` once (faer SVD); [`Isolator::isolate`] then
/// costs `O(n)` (plus `O(n)` per hypothesis that fits almost exactly, `O(n²)` at worst)
/// with no factorisation and no allocation.
#[derive(Debug, Clone)]
pub struct Isolator {
    matrix: AllocationMatrix,
    columns: Vec<[f64; 4]>,
    pinv_rows: Vec<[f64; 4]>,
    /// `P = A⁺A`, row-major `n × n` (symmetric).
    projector: Vec<f64>,
    leverage: Vec<f64>,
    separation: Vec<f64>,
    nearest: Vec<usize>,
    settings: IsolatorSettings,
}

impl Isolator {
    /// Precompute `A⁺`, `P = A⁺A`, the leverages `p_i` and separations, with default
    /// [`IsolatorSettings`]. Needs `rank(A) = 4`.
    pub fn new(a: &AllocationMatrix) -> Result<Self, IsolationError> {
        Self::with_settings(a, IsolatorSettings::default())
    }

    /// As [`Isolator::new`], with explicit settings (each must lie in `[0, 1)`).
    pub fn with_settings(a: &AllocationMatrix, settings: IsolatorSettings) -> Result<Self, IsolationError> {
        settings.validate()?;
        let f = a.factorize()?;
        if f.rank() != 4 {
            return Err(IsolationError::NotSurjective { rank: f.rank() });
        }
        let n = a.rotor_count();
        let columns: Vec<[f64; 4]> = (0..n).map(|i| a.column(i)).collect();
        let pinv_rows = f.pseudo_inverse_rows();
        let mut projector = vec![0.0; n * n];
        for r in 0..n {
            for c in 0..n {
                projector[r * n + c] = (0..4).map(|k| pinv_rows[r][k] * columns[c][k]).sum();
            }
        }
        // Symmetrise: P is symmetric in exact arithmetic; this halves its rounding error.
        for r in 0..n {
            for c in r + 1..n {
                let m = 0.5 * (projector[r * n + c] + projector[c * n + r]);
                projector[r * n + c] = m;
                projector[c * n + r] = m;
            }
        }
        let leverage: Vec<f64> = (0..n).map(|i| projector[i * n + i]).collect();
        let mut separation = vec![0.0; n];
        let mut nearest = vec![0; n];
        for i in 0..n {
            let mut worst = 0.0f64;
            for j in (0..n).filter(|&j| j != i) {
                let cos2 = if leverage[i] > DEAD_LEVERAGE && leverage[j] > DEAD_LEVERAGE {
                    projector[i * n + j].powi(2) / (leverage[i] * leverage[j])
                } else {
                    0.0
                };
                if cos2 >= worst {
                    worst = cos2;
                    nearest[i] = j;
                }
            }
            separation[i] = if leverage[i] > DEAD_LEVERAGE { (1.0 - worst).clamp(0.0, 1.0) } else { 0.0 };
        }
        Ok(Isolator { matrix: a.clone(), columns, pinv_rows, projector, leverage, separation, nearest, settings })
    }

    /// Number of rotors `n`.
    pub fn rotor_count(&self) -> usize {
        self.columns.len()
    }

    /// The allocation matrix the isolator was built for.
    pub fn matrix(&self) -> &AllocationMatrix {
        &self.matrix
    }

    /// The settings in use.
    pub fn settings(&self) -> &IsolatorSettings {
        &self.settings
    }

    /// `A⁺` as `n` rows of 4 (eq. 16).
    pub fn pseudo_inverse_rows(&self) -> &[[f64; 4]] {
        &self.pinv_rows
    }

    /// The leverage `p_i = P_ii = 1 − ‖N_{i,:}‖² = a_iᵀ(AAᵀ)⁻¹a_i ∈ [0, 1]` of rotor `i`
    /// (0-based): the squared length of the deficit direction `P e_i` of its fault.
    ///
    /// # Panics
    /// If `rotor ≥ n`, with a message naming the index and the rotor count
    /// (`Isolator::leverage: rotor index 6 is out of range for 6 rotors (0-based, 0 to 5)`);
    /// [`Isolator::try_leverage`] returns an error instead.
    #[track_caller]
    pub fn leverage(&self, rotor: usize) -> f64 {
        self.panic_if_out_of_range("Isolator::leverage", rotor);
        self.leverage[rotor]
    }

    /// [`Isolator::leverage`], or [`IsolationError::RotorOutOfRange`].
    pub fn try_leverage(&self, rotor: usize) -> Result<f64, IsolationError> {
        self.check_rotor(rotor).map(|()| self.leverage[rotor])
    }

    /// `1 − max_{j≠i} cos² θ_ij`, `θ_ij` the angle between the fault directions `P e_i` and
    /// `P e_j`: the confidence of an exact-wrench fault of rotor `i` (0 for a rotor with
    /// a parallel partner or a dead rotor).
    ///
    /// # Panics
    /// If `rotor ≥ n`, with a message naming the index and the rotor count
    /// (`Isolator::separation: rotor index 6 is out of range for 6 rotors (0-based, 0 to 5)`);
    /// [`Isolator::try_separation`] returns an error instead.
    #[track_caller]
    pub fn separation(&self, rotor: usize) -> f64 {
        self.panic_if_out_of_range("Isolator::separation", rotor);
        self.separation[rotor]
    }

    /// [`Isolator::separation`], or [`IsolationError::RotorOutOfRange`].
    pub fn try_separation(&self, rotor: usize) -> Result<f64, IsolationError> {
        self.check_rotor(rotor).map(|()| self.separation[rotor])
    }

    /// The rotor `j ≠ i` whose fault direction is closest to rotor `i`'s (largest
    /// `cos² θ_ij`; on an exact tie, the highest-numbered).
    ///
    /// # Panics
    /// If `rotor ≥ n`, with a message naming the index and the rotor count
    /// (`Isolator::nearest: rotor index 6 is out of range for 6 rotors (0-based, 0 to 5)`);
    /// [`Isolator::try_nearest`] returns an error instead.
    #[track_caller]
    pub fn nearest(&self, rotor: usize) -> usize {
        self.panic_if_out_of_range("Isolator::nearest", rotor);
        self.nearest[rotor]
    }

    /// [`Isolator::nearest`], or [`IsolationError::RotorOutOfRange`].
    pub fn try_nearest(&self, rotor: usize) -> Result<usize, IsolationError> {
        self.check_rotor(rotor).map(|()| self.nearest[rotor])
    }

    #[track_caller]
    fn panic_if_out_of_range(&self, method: &str, rotor: usize) {
        if rotor >= self.rotor_count() {
            crate::allocation::index_out_of_range(method, "rotor index", rotor, self.rotor_count(), "rotors");
        }
    }

    fn check_rotor(&self, rotor: usize) -> Result<(), IsolationError> {
        if rotor >= self.rotor_count() {
            return Err(IsolationError::RotorOutOfRange { rotor, rotors: self.rotor_count() });
        }
        Ok(())
    }

    /// The noise margin of rotor `i` (0-based; `proofs/isolation_noise_margin.md`): the
    /// smallest wrench error `δ` that makes eq. (31) pick another rotor for an otherwise
    /// exact loss of rotor `i`, in the row-equilibrated norm `‖D δ‖`, relative to the
    /// equilibrated size `‖D c a_i‖` of the fault's own wrench deficit (`c` the lost
    /// effect): with `u_k = P e_k / √p_k` and `v = u_i ∓ u_j`,
    ///
    /// ```math
    /// m_i = \min_{j \ne i,\ \pm} \frac{\sqrt{p_i}\,(1 \mp \cos\theta_{ij})}
    /// {\|D^{-1} A^{+\top} v\|\ \|D a_i\|} .
    /// ```
    ///
    /// Unit-free and independent of `c` (the margin for a lost effect `c` is `c · m_i ·
    /// ‖D a_i‖` in equilibrated units); assumes every rival hypothesis is live
    /// (`W̄_j ≠ 0`, as at hover). A dead rotor has margin 0.
    pub fn noise_margin(&self, rotor: usize) -> Result<NoiseMargin, IsolationError> {
        self.check_rotor(rotor)?;
        let (n, i) = (self.rotor_count(), rotor);
        let d = self.matrix.row_scales();
        let col_eq = (0..4).map(|k| (d[k] * self.columns[i][k]).powi(2)).sum::<f64>().sqrt();
        let p_i = self.leverage[i];
        let dead = NoiseMargin { relative: 0.0, rival: self.nearest[i], wrench_per_lost_effect: [0.0; 4] };
        if p_i <= DEAD_LEVERAGE || col_eq == 0.0 {
            return Ok(dead);
        }
        let mut best: Option<(f64, usize, [f64; 4], f64)> = None;
        let mut v = vec![0.0; n];
        for j in (0..n).filter(|&j| j != i && self.leverage[j] > DEAD_LEVERAGE) {
            let p_j = self.leverage[j];
            let cos = self.projector[i * n + j] / (p_i * p_j).sqrt();
            for sign in [1.0, -1.0] {
                // v = u_i − sign u_j; ⟨P e_i, v⟩ = √p_i (1 − sign cos).
                for (r, vr) in v.iter_mut().enumerate() {
                    *vr = self.projector[r * n + i] / p_i.sqrt() - sign * self.projector[r * n + j] / p_j.sqrt();
                }
                let offset = p_i.sqrt() * (1.0 - sign * cos).max(0.0);
                let mut w = [0.0; 4];
                for (k, wk) in w.iter_mut().enumerate() {
                    let at: f64 = v.iter().zip(&self.pinv_rows).map(|(vr, row)| vr * row[k]).sum();
                    *wk = at / d[k];
                }
                let wn = w.iter().map(|x| x * x).sum::<f64>().sqrt();
                if wn == 0.0 {
                    continue;
                }
                let dist = offset / wn;
                if best.as_ref().map_or(true, |b| dist < b.0) {
                    best = Some((dist, j, w, wn));
                }
            }
        }
        let Some((dist, rival, w, wn)) = best else { return Ok(dead) };
        // δ̃* = dist · w/‖w‖ per unit lost effect; δ* = D⁻¹ δ̃*.
        let wrench_per_lost_effect = [0, 1, 2, 3].map(|k| dist * w[k] / wn / d[k]);
        Ok(NoiseMargin { relative: dist / col_eq, rival, wrench_per_lost_effect })
    }

    /// Output buffers sized for this isolator, to pass to [`Isolator::isolate`].
    pub fn new_result(&self) -> Isolation {
        Isolation::empty(self.rotor_count())
    }

    /// [`Isolator::isolate`] with the wrench `χ̂ = [τx, τy, τz, T]` as a nalgebra vector
    /// (the geometry's type; `isolate` takes the array the 1 kHz loop holds).
    pub fn isolate_vector(
        &self,
        commanded: &[f64],
        wrench: &nalgebra::Vector4<f64>,
        out: &mut Isolation,
    ) -> Result<(), IsolationError> {
        self.isolate(commanded, &[wrench.x, wrench.y, wrench.z, wrench.w], out)
    }

    /// Algorithm 1 (eqs. 16, 29–33) in closed form: `commanded` is `W̄` (after
    /// saturation), `wrench` is `χ̂ = [τx, τy, τz, T]`. Writes into `out`, which should
    /// come from [`Isolator::new_result`] (it is resized otherwise, which allocates once).
    /// Refused: a wrong length, a non-finite entry, a negative commanded effect.
    #[allow(clippy::needless_range_loop)] // the loops run over the paper's rotor index i
    pub fn isolate(&self, commanded: &[f64], wrench: &[f64; 4], out: &mut Isolation) -> Result<(), IsolationError> {
        let n = self.rotor_count();
        if commanded.len() != n {
            return Err(IsolationError::CommandedLength { expected: n, got: commanded.len() });
        }
        if let Some((index, &value)) = wrench.iter().enumerate().find(|(_, v)| !v.is_finite()) {
            return Err(IsolationError::NotFinite { input: "wrench", index, value });
        }
        // Wrench deficit A W̄ − χ̂ (checking W̄ on the way), then d⊥ = A⁺ (A W̄ − χ̂) = P (W̄ − Ŵ).
        let mut gap = [-wrench[0], -wrench[1], -wrench[2], -wrench[3]];
        let (mut w_norm2, mut w_max) = (0.0, 0.0f64);
        for (index, (col, &w)) in self.columns.iter().zip(commanded).enumerate() {
            if !w.is_finite() {
                return Err(IsolationError::NotFinite { input: "commanded", index, value: w });
            }
            if w < 0.0 {
                return Err(IsolationError::NegativeEffect { index, value: w });
            }
            gap[0] += col[0] * w;
            gap[1] += col[1] * w;
            gap[2] += col[2] * w;
            gap[3] += col[3] * w;
            w_norm2 += w * w;
            w_max = w_max.max(w.abs());
        }
        if out.residuals.len() != n {
            for buf in [&mut out.residuals, &mut out.alphas, &mut out.effect, &mut out.factors, &mut out.deficit] {
                buf.resize(n, 0.0);
            }
        }
        let mut deficit2 = 0.0;
        for (d, row) in out.deficit.iter_mut().zip(&self.pinv_rows) {
            *d = row[0] * gap[0] + row[1] * gap[1] + row[2] * gap[2] + row[3] * gap[3];
            deficit2 += *d * *d;
        }
        let deficit_norm = deficit2.sqrt();
        out.deficit_norm = deficit_norm;

        // The n hypotheses (eq. 30): lost effect c_i = d⊥_i / p_i, squared residual
        // ‖d⊥ − c_i P e_i‖² = ‖d⊥‖² − d⊥_i c_i. The short form cancels when hypothesis i
        // explains nearly all of the deficit: there the residual vector is summed instead.
        let (mut best, mut best_r2, mut runner_up, mut runner_up_r2) = (0, f64::INFINITY, 0, f64::INFINITY);
        for i in 0..n {
            let (w, p, d) = (commanded[i], self.leverage[i], out.deficit[i]);
            let (r2, alpha) = if lost_is_defined(w, p) {
                let c = d / p;
                let mut r2 = deficit2 - d * c;
                if r2 <= EXACT_RESIDUAL_FRACTION * deficit2 {
                    let p_row = &self.projector[i * n..(i + 1) * n];
                    r2 = out.deficit.iter().zip(p_row).map(|(d, p)| (d - c * p) * (d - c * p)).sum();
                }
                (r2, 1.0 - c / w)
            } else {
                (deficit2, 1.0)
            };
            out.residuals[i] = r2.sqrt();
            out.alphas[i] = alpha;
            if r2 < best_r2 {
                (runner_up, runner_up_r2) = (best, best_r2);
                (best, best_r2) = (i, r2);
            } else if r2 < runner_up_r2 {
                (runner_up, runner_up_r2) = (i, r2);
            }
        }
        if !runner_up_r2.is_finite() {
            // n = 1 cannot happen (rank 4 needs n ≥ 4); keep the output well defined anyway.
            (runner_up, runner_up_r2) = (best, best_r2);
        }
        out.best = best;
        out.runner_up = runner_up;
        out.confidence = if deficit2 > 0.0 { ((runner_up_r2 - best_r2) / deficit2).clamp(0.0, 1.0) } else { 0.0 };

        // Ŵ* = Ŵ + N ν* = W̄ − d⊥ − c e_i + c P e_i (eq. 33) and Λ̂ = Ŵ* / W̄.
        let c = self.lost_effect(best, commanded[best], &out.deficit).unwrap_or(0.0);
        let p_row = &self.projector[best * n..(best + 1) * n];
        for k in 0..n {
            let mut w = commanded[k] - out.deficit[k] + c * p_row[k];
            if k == best {
                w -= c;
            }
            out.effect[k] = w;
            out.factors[k] = if commanded[k] != 0.0 { w / commanded[k] } else { 1.0 };
        }
        if lost_is_defined(commanded[best], self.leverage[best]) {
            // Exact in exact arithmetic (the residual is orthogonal to e_best); state it.
            out.factors[best] = out.alphas[best];
        }

        out.outcome = if deficit_norm <= self.settings.healthy_tolerance * w_norm2.sqrt() {
            Outcome::Healthy
        } else if out.confidence <= self.settings.ambiguity_tolerance {
            let (a, b) = if best < runner_up { (best, runner_up) } else { (runner_up, best) };
            Outcome::Ambiguous { rotors: [a, b], alphas: [out.alphas[a], out.alphas[b]] }
        } else if commanded[best].abs() <= self.settings.min_command_ratio * w_max {
            Outcome::NotIdentifiable { rotor: best, commanded: commanded[best] }
        } else {
            Outcome::Isolated { rotor: best, alpha: out.alphas[best] }
        };
        Ok(())
    }

    /// `c_i = d⊥_i / p_i`, the effect lost by rotor `i` under hypothesis `i`; `None` when
    /// hypothesis `i` cannot explain anything (`W̄_i = 0`, so `Γ_i = 0`; or a dead rotor).
    fn lost_effect(&self, i: usize, commanded: f64, deficit: &[f64]) -> Option<f64> {
        lost_is_defined(commanded, self.leverage[i]).then(|| deficit[i] / self.leverage[i])
    }
}

fn lost_is_defined(commanded: f64, leverage: f64) -> bool {
    commanded != 0.0 && leverage > DEAD_LEVERAGE
}

/// The literal Algorithm 1, for checking [`Isolator`]: eqs. (16), (29)–(33) with faer.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct ReferenceIsolation {
    /// Eq. (31)'s argmin, 0-based (lowest index on a tie).
    pub rotor: usize,
    /// `α̂*` of eq. (32) for that rotor.
    pub alpha: f64,
    /// `α_i*` of eq. (30) for every hypothesis.
    pub alphas: Vec<f64>,
    /// The residual norms of eq. (31).
    pub residuals: Vec<f64>,
    /// `Ŵ = A⁺χ̂` (eq. 16).
    pub identified_effect: Vec<f64>,
    /// `ν*` of eq. (32).
    pub nu: Vec<f64>,
    /// `Ŵ* = Ŵ + N ν*` (eq. 33).
    pub effect: Vec<f64>,
    /// `Λ̂` from `Ŵ* = Λ̂ W̄`: `Ŵ*_k / W̄_k`, and `1` where `W̄_k = 0`.
    pub factors: Vec<f64>,
}

/// Algorithm 1 exactly as written: factorise `A` (N, A⁺), `Ŵ = A⁺χ̂` (eq. 16), then for
/// every `i` the least-squares solution `[ν; 1 − α_i] = [N Γ_i]⁺ (W̄ − Ŵ)` (eq. 30) by
/// faer's SVD pseudo-inverse, its residual, the argmin (eq. 31), `Ŵ* = Ŵ + Nν*` (eq. 33)
/// and `Λ̂`. Allocates and factorises `n + 1` times: for tests and for the CLI's
/// cross-check, not for the loop.
#[allow(clippy::needless_range_loop)] // the loops run over the paper's rotor index i
pub fn isolate_reference(
    a: &AllocationMatrix,
    commanded: &[f64],
    wrench: &[f64; 4],
) -> Result<ReferenceIsolation, IsolationError> {
    let n = a.rotor_count();
    if commanded.len() != n {
        return Err(IsolationError::CommandedLength { expected: n, got: commanded.len() });
    }
    if let Some((index, &value)) = commanded.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(IsolationError::NotFinite { input: "commanded", index, value });
    }
    if let Some((index, &value)) = wrench.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(IsolationError::NotFinite { input: "wrench", index, value });
    }
    let f = a.factorize()?;
    let null = f.null_basis();
    let m = null.ncols();
    let chi = Mat::from_fn(4, 1, |r, _| wrench[r]);
    let w_hat = f.pseudo_inverse() * &chi;
    let rhs = Mat::from_fn(n, 1, |k, _| commanded[k] - w_hat[(k, 0)]);

    let mut residuals = Vec::with_capacity(n);
    let mut alphas = Vec::with_capacity(n);
    let mut solutions = Vec::with_capacity(n);
    for i in 0..n {
        // [N Γ_i], Γ_i = W̄_i e_i (eq. 29).
        let system = Mat::from_fn(n, m + 1, |r, c| {
            if c < m {
                null[(r, c)]
            } else if r == i {
                commanded[i]
            } else {
                0.0
            }
        });
        let svd = system.svd();
        #[cfg(test)]
        let svd = if mutation_tests::svd_fails_for(i) { Err(faer::linalg::svd::SvdError::NoConvergence) } else { svd };
        let x = match svd {
            Ok(svd) => svd.pseudoinverse() * &rhs, // eq. (30)
            Err(_) if commanded[i] != 0.0 => {
                // faer's SVD does not always converge on the graded [N Γ_i] (seen on a random
                // 11-rotor matrix with W̄_i ≈ 9e4 beside orthonormal N): solve the same least
                // squares with the column e_i and the unknown (1 − α) W̄_i, then divide.
                let unit = Mat::from_fn(n, m + 1, |r, c| if c < m { null[(r, c)] } else { f64::from(r == i) });
                let svd = unit.svd().map_err(|_| IsolationError::SvdFailed { rotor: i })?;
                let mut x = svd.pseudoinverse() * &rhs;
                x[(m, 0)] /= commanded[i];
                x
            }
            Err(_) => return Err(IsolationError::SvdFailed { rotor: i }),
        };
        let residual = &system * &x - &rhs;
        residuals.push((0..n).map(|k| residual[(k, 0)].powi(2)).sum::<f64>().sqrt());
        alphas.push(1.0 - x[(m, 0)]);
        solutions.push(x);
    }
    let mut rotor = 0;
    for i in 1..n {
        if residuals[i] < residuals[rotor] {
            rotor = i;
        }
    }
    let x = &solutions[rotor];
    let nu: Vec<f64> = (0..m).map(|c| x[(c, 0)]).collect();
    let effect: Vec<f64> = (0..n).map(|k| w_hat[(k, 0)] + (0..m).map(|c| null[(k, c)] * nu[c]).sum::<f64>()).collect();
    let factors = (0..n).map(|k| if commanded[k] != 0.0 { effect[k] / commanded[k] } else { 1.0 }).collect();
    Ok(ReferenceIsolation {
        rotor,
        alpha: alphas[rotor],
        alphas,
        residuals,
        identified_effect: (0..n).map(|k| w_hat[(k, 0)]).collect(),
        nu,
        effect,
        factors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;

    fn faulty_wrench(a: &AllocationMatrix, w: &[f64], rotor: usize, alpha: f64) -> [f64; 4] {
        let mut actual = w.to_vec();
        actual[rotor] *= alpha;
        a.wrench(&actual)
    }

    #[test]
    fn hexarotor_exact_fault_is_isolated_by_both() {
        let a = presets::paper_hexarotor().allocation_matrix();
        let iso = Isolator::new(&a).unwrap();
        let w = [1.5e5, 1.4e5, 1.6e5, 1.45e5, 1.55e5, 1.5e5];
        let chi = faulty_wrench(&a, &w, 0, 0.3);
        let mut out = iso.new_result();
        iso.isolate(&w, &chi, &mut out).unwrap();
        let (rotor, alpha) = out.isolated().unwrap();
        assert_eq!(rotor, 0);
        assert!((alpha - 0.3).abs() < 1e-9, "alpha {alpha}");
        let r = isolate_reference(&a, &w, &chi).unwrap();
        assert_eq!(r.rotor, 0);
        assert!((r.alpha - 0.3).abs() < 1e-9, "reference alpha {}", r.alpha);
        // Ŵ* = Λ_0 W̄ exactly (Theorem 1).
        for k in 0..6 {
            let expect = if k == 0 { 0.3 * w[0] } else { w[k] };
            assert!((out.effect[k] - expect).abs() < 1e-9 * 1.5e5);
            assert!((r.effect[k] - expect).abs() < 1e-9 * 1.5e5);
        }
        assert!((out.confidence - iso.separation(0)).abs() < 1e-9);
        // The right hypothesis fits exactly: its residual is summed from the residual
        // vector; the short form ‖d⊥‖² − d⊥_i²/p_i would leave about √ε ‖d⊥‖ ≈ 1e-8 ‖d⊥‖.
        assert!(out.residuals[0] <= 1e-12 * out.deficit_norm, "{} vs {}", out.residuals[0], out.deficit_norm);
        assert!(out.residuals[1] > 0.1 * out.deficit_norm);
    }

    #[test]
    fn no_deficit_is_healthy() {
        let a = presets::paper_hexarotor().allocation_matrix();
        let iso = Isolator::new(&a).unwrap();
        let w = [1.5e5; 6];
        let mut out = iso.new_result();
        iso.isolate(&w, &a.wrench(&w), &mut out).unwrap();
        assert_eq!(out.outcome, Outcome::Healthy);
    }

    /// n = 4 (a quadrotor, A invertible, N empty) goes through the same code: P = I, the
    /// fault directions are orthogonal (separation 1) and both isolators recover the fault.
    #[test]
    fn quadrotor_without_redundancy_is_isolated() {
        let (kt, kd, r) = (6.5e-5, 1.7e-6, 0.3);
        let a = AllocationMatrix::from_columns([
            [-kt * r, kt * r, kd, kt],
            [kt * r, kt * r, -kd, kt],
            [kt * r, -kt * r, kd, kt],
            [-kt * r, -kt * r, -kd, kt],
        ]);
        let iso = Isolator::new(&a).unwrap();
        for i in 0..4 {
            assert!((iso.leverage(i) - 1.0).abs() < 1e-12);
            assert!((iso.separation(i) - 1.0).abs() < 1e-12);
        }
        let w = [1.4e5, 1.5e5, 1.6e5, 1.5e5];
        let chi = faulty_wrench(&a, &w, 3, 0.25);
        let mut out = iso.new_result();
        iso.isolate(&w, &chi, &mut out).unwrap();
        assert_eq!(out.isolated().map(|(r, _)| r), Some(3));
        assert!((out.alphas[3] - 0.25).abs() < 1e-9);
        let reference = isolate_reference(&a, &w, &chi).unwrap();
        assert_eq!(reference.rotor, 3);
        assert!((reference.alpha - 0.25).abs() < 1e-9);
        assert!(reference.nu.is_empty());
    }

    #[test]
    fn rank_deficient_matrix_and_bad_settings_are_refused() {
        // Every rotor on the x axis: no roll torque, rank 3.
        let a =
            AllocationMatrix::from_columns((0..6).map(|k| [0.0, 0.1 * (k as f64 - 2.5), 0.01 * (-1f64).powi(k), 1.0]));
        assert_eq!(Isolator::new(&a).unwrap_err(), IsolationError::NotSurjective { rank: 3 });
        let hex = presets::paper_hexarotor().allocation_matrix();
        let bad = IsolatorSettings { min_command_ratio: 1.5, ..Default::default() };
        assert_eq!(
            Isolator::with_settings(&hex, bad).unwrap_err().to_string(),
            "isolator setting `min_command_ratio` is 1.5, expected a number in [0, 1)"
        );
    }

    #[test]
    fn bad_inputs_are_errors() {
        let a = presets::paper_hexarotor().allocation_matrix();
        let iso = Isolator::new(&a).unwrap();
        let mut out = iso.new_result();
        assert_eq!(
            iso.isolate(&[1.0; 5], &[0.0; 4], &mut out),
            Err(IsolationError::CommandedLength { expected: 6, got: 5 })
        );
        let mut w = [1.0; 6];
        w[2] = f64::NAN;
        assert!(matches!(
            iso.isolate(&w, &[0.0; 4], &mut out),
            Err(IsolationError::NotFinite { input: "commanded", index: 2, .. })
        ));
        assert!(matches!(
            iso.isolate(&[1.0; 6], &[0.0, f64::INFINITY, 0.0, 0.0], &mut out),
            Err(IsolationError::NotFinite { input: "wrench", index: 1, .. })
        ));
    }

    #[test]
    fn a_negative_commanded_effect_is_refused_naming_the_rotor_1_based() {
        let a = presets::paper_hexarotor().allocation_matrix();
        let iso = Isolator::new(&a).unwrap();
        let mut out = iso.new_result();
        let mut w = [1.5e5; 6];
        w[3] = -1.0;
        let e = iso.isolate(&w, &a.wrench(&[1.5e5; 6]), &mut out).unwrap_err();
        assert_eq!(e, IsolationError::NegativeEffect { index: 3, value: -1.0 });
        assert_eq!(
            e.to_string(),
            "isolator: the commanded effect of rotor 4 is -1, expected >= 0 (a squared rotor speed, rad^2/s^2)"
        );
        // Zero (a stopped rotor), and the zero of either sign, are effects.
        w[3] = 0.0;
        iso.isolate(&w, &a.wrench(&w), &mut out).unwrap();
        w[3] = -0.0;
        iso.isolate(&w, &a.wrench(&w), &mut out).unwrap();
    }
}

#[cfg(test)]
mod mutation_tests;
