//! The Riccati equation (11) of the H∞ identifier, integrated in structured form.
//!
//! Eq. (11) is the information form of an H∞ filter for `ξ = (x, χ)`:
//!
//! ```math
//! \dot\Sigma = -\Sigma F - F^\top\Sigma + \begin{bmatrix} I & 0 \\ 0 & -\gamma^{-2} Q\end{bmatrix} -
//! \Sigma \begin{bmatrix} I & 0 \\ 0 & KK^\top\end{bmatrix}\Sigma, \qquad
//! F = \begin{bmatrix} 0 & a(y) \\ 0 & 0\end{bmatrix},\ \Sigma(0) = \mathrm{diag}(P_0, Q_0).
//! ```
//!
//! ## Why not integrate the 10×10 `Σ` directly
//! With the paper's `Q₀ = 3·10⁻⁷ I` and `Q = Σ₂ᵀΣ₁⁻²Σ₂`, `Σ₃` grows to `O(0.3)` while
//! the Schur complement `S = Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂`, which sets the wrench gain `S⁻¹`, stays
//! near `3·10⁻⁷`: integrating `Σ` carries `S` as a difference of numbers a million
//! times larger, and the truncation error on the `O(20)` terms of `Σ̇` lands in it
//! (the literal RK4 of [`super::reference`] keeps `S` to about 1e-4 relative at
//! 1 kHz, measured in `tests/identification_riccati.rs`; at 33 µs a step it is also far
//! too slow). The cancellation is exact algebra, so it is done once, on paper
//! (`proofs/identification_structured_riccati.md`):
//! with `Π = Σ₁⁻¹`, `P = Σ₁⁻¹Σ₂` and the Schur complement `S = Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂`,
//!
//! ```math
//! \dot\Pi = I - \Pi^2 + P W P^\top,\qquad \dot P = -a - \Pi P - P W S,\qquad
//! \dot S = P^\top P - \gamma^{-2} Q - S W S,
//! ```
//!
//! with `W = KKᵀ`. Every `a`-term of `Σ̇₃` has cancelled; the right-hand sides are
//! polynomial (no solve inside a stage), and nothing in them is large or stiff.
//! With the paper's `Q = PᵀP` the `S` equation is `Ṡ = (1 − γ⁻²) PᵀP − S W S`: for
//! `γ = 1`, `Ṡ = −S W S`, solved exactly over a step as `S₊ = (I + h S W)⁻¹ S`.
//! `(Π, P, S)` determine `Σ` (`Σ₁ = Π⁻¹`, `Σ₂ = Π⁻¹P`, `Σ₃ = S + PᵀΠ⁻¹P`) and
//! `Σ ≻ 0 ⇔ Π ≻ 0 and S ≻ 0` (`proofs/identification_schur_positive_definite.md`).
//! `Π` cannot lose definiteness (`λ_min(Π) ≥ min(1, λ_min(P₀⁻¹))`), `S` can: with a
//! constant `Q` above what `γ` allows, or with `γ < 1` and the paper's `Q`. Both are
//! checked by a Cholesky factorisation after every step, and a failure is an error.
//!
//! ## The step
//! Classical Runge–Kutta (RK4) on `(Π, P, S)` with `a` interpolated linearly between
//! the two samples that bound the step; `Π` and `S` are symmetrised after each step
//! (their right-hand sides are symmetric, so this only removes rounding).
//! Everything is fixed-size nalgebra on the stack: no allocation. When the parameters
//! are block diagonal (the paper's are), the equations split into independent
//! channels, rotation and translation, and the rotation further into its three axes
//! when `M` is diagonal ([`StructuredRiccati`], `proofs/identification_channel_decoupling.md`);
//! nalgebra rather than faer because faer's overhead on 3×3 to 6×6 products is larger
//! than the work (measured in `benches/identification.rs`).

use nalgebra::{Matrix3, Matrix4, Matrix6, SMatrix};
use thiserror::Error;

use super::model::Regressor;

/// 6×4 matrices (`Σ₂`, `P`, `a`).
pub type Matrix6x4 = SMatrix<f64, 6, 4>;
/// 10×10 matrices (`Σ`).
pub type Matrix10 = SMatrix<f64, 10, 10>;

/// Paper's `Q₀` (eq. 11, §4): `3·10⁻⁷ I₄`.
pub const PAPER_Q0: f64 = 3e-7;
/// Paper's `KKᵀ` (§4): `10 I₄`.
pub const PAPER_KKT: f64 = 10.0;

/// The weight `Q` of the identification error in eq. (9) and in eq. (11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ChiWeight {
    /// The paper's time-varying `Q = Σ₂ᵀΣ₁⁻²Σ₂ = PᵀP`, for which `γ* = 1` (§3.1).
    Paper,
    /// A constant symmetric positive semi-definite `Q`.
    Constant(Matrix4<f64>),
}

/// The tuning of eqs. (8)–(11).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RiccatiParams {
    /// `P₀ ≻ 0`: weight of the initial state error in eq. (9); `Σ₁(0) = P₀`.
    pub p0: Matrix6<f64>,
    /// `Q₀ ≻ 0`: weight of the initial wrench error in eq. (9); `Σ₃(0) = Q₀`.
    pub q0: Matrix4<f64>,
    /// `W = KKᵀ ⪰ 0` of eq. (8): how fast the wrench may drift.
    pub kkt: Matrix4<f64>,
    /// The error weight `Q` of eq. (9).
    pub weight: ChiWeight,
    /// The attenuation level `γ > 0` of eq. (9).
    pub gamma: f64,
}

impl Default for RiccatiParams {
    /// The paper's values: `P₀ = I`, `Q₀ = 3·10⁻⁷ I`, `KKᵀ = 10 I`, `Q = Σ₂ᵀΣ₁⁻²Σ₂`, `γ = 1`.
    fn default() -> Self {
        RiccatiParams {
            p0: Matrix6::identity(),
            q0: Matrix4::identity() * PAPER_Q0,
            kkt: Matrix4::identity() * PAPER_KKT,
            weight: ChiWeight::Paper,
            gamma: 1.0,
        }
    }
}

/// What went wrong with the Riccati equation.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum RiccatiError {
    /// A parameter is out of range.
    #[error("identifier parameter `{name}`: expected {expected}")]
    Parameter {
        /// The parameter (`p0`, `q0`, `kkt`, `Q`, `gamma`).
        name: &'static str,
        /// What was expected.
        expected: &'static str,
    },
    /// A step length that is not finite and positive.
    #[error("identifier step: expected a finite time step > 0 s, got {dt}")]
    Step {
        /// The step given.
        dt: f64,
    },
    /// `Σ` stopped being positive definite: `γ` is below the attainable level.
    #[error(
        "Riccati equation (11): Sigma lost positive definiteness at t = {time:.6} s ({block} is not positive \
         definite): gamma = {gamma} is below the attainable level for this weight Q (raise gamma or lower Q)"
    )]
    NotPositiveDefinite {
        /// Time since the start, s.
        time: f64,
        /// `S = Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂` or `Σ₁⁻¹`.
        block: &'static str,
        /// The `γ` in use.
        gamma: f64,
    },
    /// A regressor with a non-finite entry was given.
    #[error("Riccati equation (11): the regressor a(y) has a non-finite entry at t = {time:.6} s")]
    NonFinite {
        /// Time since the start, s.
        time: f64,
    },
}

fn is_symmetric<const N: usize>(m: &SMatrix<f64, N, N>) -> bool {
    let scale = m.abs().max();
    m.iter().all(|x| x.is_finite()) && (m - m.transpose()).abs().max() <= 1e-12 * scale
}

impl RiccatiParams {
    /// Check every parameter: `P₀, Q₀` symmetric positive definite, `KKᵀ` and a constant
    /// `Q` symmetric positive semi-definite, `γ` finite and positive.
    pub fn validate(&self) -> Result<(), RiccatiError> {
        let spd = |name, ok: bool| {
            if ok {
                Ok(())
            } else {
                Err(RiccatiError::Parameter { name, expected: "a finite symmetric positive definite matrix" })
            }
        };
        spd("p0", is_symmetric(&self.p0) && self.p0.cholesky().is_some())?;
        spd("q0", is_symmetric(&self.q0) && self.q0.cholesky().is_some())?;
        let psd = |m: &Matrix4<f64>| {
            is_symmetric(m) && m.symmetric_eigenvalues().iter().all(|&l| l >= -1e-12 * m.abs().max())
        };
        if !psd(&self.kkt) {
            return Err(RiccatiError::Parameter {
                name: "kkt",
                expected: "a finite symmetric positive semi-definite 4x4 matrix",
            });
        }
        if let ChiWeight::Constant(q) = &self.weight {
            if !psd(q) {
                return Err(RiccatiError::Parameter {
                    name: "Q",
                    expected: "a finite symmetric positive semi-definite 4x4 matrix",
                });
            }
        }
        if !(self.gamma.is_finite() && self.gamma > 0.0) {
            return Err(RiccatiError::Parameter { name: "gamma", expected: "a finite number > 0" });
        }
        Ok(())
    }
}

internal! {
/// One channel of the structured state `(Π, P, S) = (Σ₁⁻¹, Σ₁⁻¹Σ₂, Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂)`
/// with `N` states and `K` parameters: the whole of eq. (11) is `Channel<6, 4>`; when
/// it decouples (see [`StructuredRiccati`]) it is a rotational `Channel<3, 3>` and a
/// translational `Channel<3, 1>`.
///
/// Not part of the API: `pub` only with the feature `internals` (the crate's own
/// integration tests and benches), `pub(crate)` otherwise.
#[derive(Debug, Clone, Copy, PartialEq)]
item: struct Channel<const N: usize, const K: usize> {
    /// `Π = Σ₁⁻¹` (of this channel).
    pub pi: SMatrix<f64, N, N>,
    /// `P = Σ₁⁻¹Σ₂`.
    pub p: SMatrix<f64, N, K>,
    /// `S = Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂`.
    pub s: SMatrix<f64, K, K>,
}
}

/// The constants of one channel's right-hand side.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct ChannelConstants<const K: usize> {
    /// `W = KKᵀ` (this channel's block).
    w: SMatrix<f64, K, K>,
    /// `γ⁻² Q` for a constant `Q` (zero for the paper's).
    scaled_q: SMatrix<f64, K, K>,
    /// Coefficient of `PᵀP` in `Ṡ`: `1 − γ⁻²` (paper's `Q`) or `1` (constant `Q`).
    ptp: f64,
    /// Paper's `Q` with `γ = 1`: `Ṡ = −S W S`, stepped exactly.
    exact_s: bool,
}

impl<const N: usize, const K: usize> Channel<N, K> {
    fn axpy(&self, h: f64, d: &Self) -> Self {
        Channel { pi: self.pi + d.pi * h, p: self.p + d.p * h, s: self.s + d.s * h }
    }

    /// `Π̇ = I − Π² + PWPᵀ`, `Ṗ = −a − ΠP − PWS`, `Ṡ = c PᵀP − γ⁻²Q − SWS`.
    fn rhs(&self, k: &ChannelConstants<K>, a: &SMatrix<f64, N, K>) -> Self {
        let pw = self.p * k.w;
        let pi = SMatrix::<f64, N, N>::identity() - self.pi * self.pi + pw * self.p.transpose();
        let p = -a - self.pi * self.p - pw * self.s;
        let mut s = -(self.s * k.w * self.s);
        if k.ptp != 0.0 {
            s += self.p.transpose() * self.p * k.ptp;
        }
        s -= k.scaled_q;
        Channel { pi, p, s }
    }

    /// One RK4 step with `a` at the start, middle and end of the step.
    fn rk4(
        &self,
        k: &ChannelConstants<K>,
        dt: f64,
        a0: &SMatrix<f64, N, K>,
        am: &SMatrix<f64, N, K>,
        a1: &SMatrix<f64, N, K>,
    ) -> Self {
        let k1 = self.rhs(k, a0);
        let k2 = self.axpy(0.5 * dt, &k1).rhs(k, am);
        let k3 = self.axpy(0.5 * dt, &k2).rhs(k, am);
        let k4 = self.axpy(dt, &k3).rhs(k, a1);
        let h6 = dt / 6.0;
        let mut next = Channel {
            pi: self.pi + (k1.pi + (k2.pi + k3.pi) * 2.0 + k4.pi) * h6,
            p: self.p + (k1.p + (k2.p + k3.p) * 2.0 + k4.p) * h6,
            s: self.s + (k1.s + (k2.s + k3.s) * 2.0 + k4.s) * h6,
        };
        if k.exact_s {
            // Ṡ = −S W S ⇔ d(S⁻¹)/dt = W: S₊ = (S⁻¹ + hW)⁻¹ = (I + h S W)⁻¹ S.
            let m = SMatrix::<f64, K, K>::identity() + self.s * k.w * dt;
            if let Some(s) = solve_small(m, self.s) {
                next.s = s;
            }
        }
        next.pi = (next.pi + next.pi.transpose()) * 0.5;
        next.s = (next.s + next.s.transpose()) * 0.5;
        next
    }

    /// `None` if fine, else the block that is not (finite and) positive definite.
    fn defect(&self) -> Option<&'static str> {
        if !self.pi.iter().chain(self.p.iter()).chain(self.s.iter()).all(|v| v.is_finite()) {
            return Some("Sigma (non-finite entries)");
        }
        if self.s.cholesky().is_none() {
            return Some("S = Sigma3 - Sigma2' Sigma1^-1 Sigma2");
        }
        if self.pi.cholesky().is_none() {
            return Some("Sigma1");
        }
        None
    }
}

/// `(Π, P, S)` whole, or split into independent channels.
// The variants differ in size (the 6×4 whole is the largest): kept inline, on the
// stack, because boxing would allocate.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) enum Blocks {
    /// As `Decoupled`, with the rotation split further into three scalar channels
    /// (diagonal `M`, and diagonal rotational blocks of `P₀`, `Q₀`, `KKᵀ`, `Q`).
    Axes {
        axes: [Channel<1, 1>; 3],
        axis_constants: [ChannelConstants<1>; 3],
        translation: Channel<3, 1>,
        translation_constants: ChannelConstants<1>,
    },
    /// The general case: `Channel<6, 4>`.
    Coupled(Channel<6, 4>, ChannelConstants<4>),
    /// Rotation (`ω`, `τ`; `a = M⁻¹`) and translation (`v`, `T`; `a = −R e₃/m`).
    Decoupled {
        rotation: Channel<3, 3>,
        rotation_constants: ChannelConstants<3>,
        translation: Channel<3, 1>,
        translation_constants: ChannelConstants<1>,
    },
}

internal! {
/// A view of the structured state, channel by channel.
///
/// Not part of the API: `pub` only with the feature `internals` (the crate's own
/// integration tests and benches), `pub(crate)` otherwise.
#[derive(Debug, Clone, Copy)]
item: enum Layout<'a> {
    /// One 6×4 channel.
    Whole(&'a Channel<6, 4>),
    /// Rotation (3×3) and translation (3×1).
    Split(&'a Channel<3, 3>, &'a Channel<3, 1>),
    /// Three scalar rotational axes and the translation.
    Axes(&'a [Channel<1, 1>; 3], &'a Channel<3, 1>),
}
}

/// Whether a matrix is zero off its two diagonal blocks (split after row `r`, column `c`).
fn block_diagonal<const R: usize, const C: usize>(m: &SMatrix<f64, R, C>, r: usize, c: usize) -> bool {
    (0..R).all(|i| (0..C).all(|j| (i < r) == (j < c) || m[(i, j)] == 0.0))
}

fn sub<const R: usize, const C: usize, const RR: usize, const CC: usize>(
    m: &SMatrix<f64, RR, CC>,
    r: usize,
    c: usize,
) -> SMatrix<f64, R, C> {
    m.fixed_view::<R, C>(r, c).into_owned()
}

/// Eq. (11) integrated as `(Π, P, S)`; see the module docs.
///
/// When `P₀` has no (ω, v) coupling and `Q₀`, `KKᵀ` and a constant `Q` none between
/// `τ` and `T`, every block stays so for all time, because `a(y)` is block diagonal
/// (`proofs/identification_channel_decoupling.md`): the state is then held as two
/// channels, rotational 3×3/3×3 and translational 3×3/3×1, about three times
/// cheaper than the 6×4 whole. The paper's values decouple. Otherwise the 6×4 form
/// is integrated; the tests check that both agree where both apply.
#[derive(Debug, Clone, PartialEq)]
pub struct StructuredRiccati {
    params: RiccatiParams,
    initial: Blocks,
    state: Blocks,
    time: f64,
}

impl StructuredRiccati {
    /// Start at `Σ(0) = diag(P₀, Q₀)`: `Π = P₀⁻¹`, `P = 0`, `S = Q₀`.
    pub fn new(params: RiccatiParams) -> Result<Self, RiccatiError> {
        Self::with_layout(params, true)
    }

    /// As [`new`](Self::new), but never split into channels (for tests and benches).
    pub fn new_coupled(params: RiccatiParams) -> Result<Self, RiccatiError> {
        Self::with_layout(params, false)
    }

    /// As [`new`](Self::new) for a body whose `M⁻¹` is known: when `M` is diagonal
    /// (principal axes) and the rotational blocks of the parameters are diagonal too,
    /// the rotation splits into three scalar channels. Every regressor given to
    /// [`step`](Self::step) must then have this diagonal `M⁻¹` (checked).
    pub fn for_inertia(params: RiccatiParams, inertia_inverse: &Matrix3<f64>) -> Result<Self, RiccatiError> {
        let mut r = Self::with_layout(params, true)?;
        let diagonal3 = |m: &Matrix3<f64>| (0..3).all(|i| (0..3).all(|j| i == j || m[(i, j)] == 0.0));
        if let Blocks::Decoupled { rotation, rotation_constants: k, translation, translation_constants } = r.initial {
            if diagonal3(inertia_inverse)
                && diagonal3(&rotation.pi)
                && diagonal3(&rotation.s)
                && diagonal3(&k.w)
                && diagonal3(&k.scaled_q)
            {
                let axis = |i: usize| Channel {
                    pi: SMatrix::<f64, 1, 1>::new(rotation.pi[(i, i)]),
                    p: SMatrix::<f64, 1, 1>::zeros(),
                    s: SMatrix::<f64, 1, 1>::new(rotation.s[(i, i)]),
                };
                let constants = |i: usize| ChannelConstants {
                    w: SMatrix::<f64, 1, 1>::new(k.w[(i, i)]),
                    scaled_q: SMatrix::<f64, 1, 1>::new(k.scaled_q[(i, i)]),
                    ptp: k.ptp,
                    exact_s: k.exact_s,
                };
                r.initial = Blocks::Axes {
                    axes: [axis(0), axis(1), axis(2)],
                    axis_constants: [constants(0), constants(1), constants(2)],
                    translation,
                    translation_constants,
                };
                r.state = r.initial;
            }
        }
        Ok(r)
    }

    fn with_layout(params: RiccatiParams, allow_split: bool) -> Result<Self, RiccatiError> {
        params.validate()?;
        let g2 = params.gamma.powi(-2);
        let (ptp, scaled_q) = match params.weight {
            ChiWeight::Paper => (1.0 - g2, Matrix4::zeros()),
            ChiWeight::Constant(q) => (1.0, q * g2),
        };
        let exact_s = ptp == 0.0 && scaled_q == Matrix4::zeros();
        let pi = params
            .p0
            .cholesky()
            .map(|c| c.inverse())
            .ok_or(RiccatiError::Parameter { name: "p0", expected: "a finite symmetric positive definite matrix" })?;
        let pi = (pi + pi.transpose()) * 0.5;
        let split = allow_split
            && block_diagonal(&params.p0, 3, 3)
            && block_diagonal(&params.q0, 3, 3)
            && block_diagonal(&params.kkt, 3, 3)
            && block_diagonal(&scaled_q, 3, 3);
        let initial = if split {
            let k3 = ChannelConstants { w: sub(&params.kkt, 0, 0), scaled_q: sub(&scaled_q, 0, 0), ptp, exact_s };
            let k1 = ChannelConstants { w: sub(&params.kkt, 3, 3), scaled_q: sub(&scaled_q, 3, 3), ptp, exact_s };
            Blocks::Decoupled {
                rotation: Channel { pi: sub(&pi, 0, 0), p: SMatrix::zeros(), s: sub(&params.q0, 0, 0) },
                rotation_constants: k3,
                translation: Channel { pi: sub(&pi, 3, 3), p: SMatrix::zeros(), s: sub(&params.q0, 3, 3) },
                translation_constants: k1,
            }
        } else {
            let whole = Channel { pi, p: Matrix6x4::zeros(), s: params.q0 };
            Blocks::Coupled(whole, ChannelConstants { w: params.kkt, scaled_q, ptp, exact_s })
        };
        Ok(StructuredRiccati { params, initial, state: initial, time: 0.0 })
    }

    /// The state and time, to [`restore`](Self::restore) after a failed estimator step.
    pub(crate) fn save(&self) -> (Blocks, f64) {
        (self.state, self.time)
    }

    /// Undo steps back to a [`save`](Self::save)d point.
    pub(crate) fn restore(&mut self, saved: (Blocks, f64)) {
        (self.state, self.time) = saved;
    }

    /// Back to `Σ(0)` and `t = 0`.
    pub fn reset(&mut self) {
        self.state = self.initial;
        self.time = 0.0;
    }

    /// The parameters in use.
    pub fn params(&self) -> &RiccatiParams {
        &self.params
    }

    /// Whether the state is held as independent channels (see the type's docs).
    pub fn is_decoupled(&self) -> bool {
        !matches!(self.state, Blocks::Coupled(..))
    }

    /// Time integrated so far, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    internal! {
    /// The whole state as one `Channel<6, 4>` (assembled from the channels if split).
    item: fn whole(&self) -> Channel<6, 4> {
        match &self.state {
            Blocks::Coupled(c, _) => *c,
            Blocks::Axes { axes, translation, .. } => {
                let mut c = Channel { pi: Matrix6::zeros(), p: Matrix6x4::zeros(), s: Matrix4::zeros() };
                for (i, a) in axes.iter().enumerate() {
                    c.pi[(i, i)] = a.pi[(0, 0)];
                    c.p[(i, i)] = a.p[(0, 0)];
                    c.s[(i, i)] = a.s[(0, 0)];
                }
                c.pi.fixed_view_mut::<3, 3>(3, 3).copy_from(&translation.pi);
                c.p.fixed_view_mut::<3, 1>(3, 3).copy_from(&translation.p);
                c.s.fixed_view_mut::<1, 1>(3, 3).copy_from(&translation.s);
                c
            }
            Blocks::Decoupled { rotation, translation, .. } => {
                let mut c = Channel { pi: Matrix6::zeros(), p: Matrix6x4::zeros(), s: Matrix4::zeros() };
                c.pi.fixed_view_mut::<3, 3>(0, 0).copy_from(&rotation.pi);
                c.pi.fixed_view_mut::<3, 3>(3, 3).copy_from(&translation.pi);
                c.p.fixed_view_mut::<3, 3>(0, 0).copy_from(&rotation.p);
                c.p.fixed_view_mut::<3, 1>(3, 3).copy_from(&translation.p);
                c.s.fixed_view_mut::<3, 3>(0, 0).copy_from(&rotation.s);
                c.s.fixed_view_mut::<1, 1>(3, 3).copy_from(&translation.s);
                c
            }
        }
    }

    }

    internal! {
    /// The channels, as held.
    item: fn layout(&self) -> Layout<'_> {
        match &self.state {
            Blocks::Coupled(c, _) => Layout::Whole(c),
            Blocks::Decoupled { rotation, translation, .. } => Layout::Split(rotation, translation),
            Blocks::Axes { axes, translation, .. } => Layout::Axes(axes, translation),
        }
    }
    }

    /// `Π = Σ₁⁻¹` (6×6, symmetric positive definite).
    pub fn sigma1_inverse(&self) -> Matrix6<f64> {
        self.whole().pi
    }

    /// `P = Σ₁⁻¹Σ₂` (6×4). The paper's weight is `Q = PᵀP`.
    pub fn coupling(&self) -> Matrix6x4 {
        self.whole().p
    }

    /// The Schur complement `S = Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂` (4×4, symmetric positive definite).
    pub fn schur(&self) -> Matrix4<f64> {
        self.whole().s
    }

    /// The weight `Q` of eq. (9) at the current time.
    pub fn chi_weight(&self) -> Matrix4<f64> {
        match self.params.weight {
            ChiWeight::Paper => {
                let p = self.coupling();
                p.transpose() * p
            }
            ChiWeight::Constant(q) => q,
        }
    }

    /// Rebuild the full `Σ` (eq. 12 partition): `Σ₁ = Π⁻¹`, `Σ₂ = Σ₁P`, `Σ₃ = S + PᵀΣ₁P`.
    /// For tests and inspection; the identifier itself never forms `Σ`.
    pub fn sigma(&self) -> Matrix10 {
        let Channel { pi, p, s } = self.whole();
        // Invariant: Π is checked positive definite after every step (and at start).
        let s1 = pi.cholesky().map(|c| c.inverse()).unwrap_or_else(|| Matrix6::from_element(f64::NAN));
        let s1 = (s1 + s1.transpose()) * 0.5;
        let s2 = s1 * p;
        let s3 = s + p.transpose() * s2;
        let mut m = Matrix10::zeros();
        m.fixed_view_mut::<6, 6>(0, 0).copy_from(&s1);
        m.fixed_view_mut::<6, 4>(0, 6).copy_from(&s2);
        m.fixed_view_mut::<4, 6>(6, 0).copy_from(&s2.transpose());
        m.fixed_view_mut::<4, 4>(6, 6).copy_from(&((s3 + s3.transpose()) * 0.5));
        m
    }

    /// Advance by `dt` with the regressor going linearly from `a_start` (at `t`) to
    /// `a_end` (at `t + dt`). On error the state is left unchanged.
    pub fn step(&mut self, dt: f64, a_start: &Regressor, a_end: &Regressor) -> Result<(), RiccatiError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RiccatiError::Step { dt });
        }
        let finite = |r: &Regressor| r.inertia_inverse.iter().chain(r.thrust_column.iter()).all(|v| v.is_finite());
        if !(finite(a_start) && finite(a_end)) {
            return Err(RiccatiError::NonFinite { time: self.time });
        }
        let a_mid = a_start.lerp(a_end, 0.5);
        let (next, defect) = match &self.state {
            Blocks::Coupled(c, k) => {
                let n = c.rk4(k, dt, &a_start.dense(), &a_mid.dense(), &a_end.dense());
                (Blocks::Coupled(n, *k), n.defect())
            }
            Blocks::Axes { axes, axis_constants, translation, translation_constants } => {
                let m = &a_end.inertia_inverse;
                if !(0..3).all(|i| (0..3).all(|j| i == j || m[(i, j)] == 0.0 && a_start.inertia_inverse[(i, j)] == 0.0))
                {
                    return Err(RiccatiError::Parameter {
                        name: "inertia",
                        expected: "the diagonal inverse inertia given to StructuredRiccati::for_inertia",
                    });
                }
                let mut next = [axes[0]; 3];
                let mut defect = None;
                for i in 0..3 {
                    let a = |r: &Regressor| SMatrix::<f64, 1, 1>::new(r.inertia_inverse[(i, i)]);
                    next[i] = axes[i].rk4(&axis_constants[i], dt, &a(a_start), &a(&a_mid), &a(a_end));
                    defect = defect.or(next[i].defect());
                }
                let (a0, am, a1) = (&a_start.thrust_column, &a_mid.thrust_column, &a_end.thrust_column);
                let t = translation.rk4(translation_constants, dt, a0, am, a1);
                let defect = defect.or(t.defect());
                let next = Blocks::Axes {
                    axes: next,
                    axis_constants: *axis_constants,
                    translation: t,
                    translation_constants: *translation_constants,
                };
                (next, defect)
            }
            Blocks::Decoupled { rotation, rotation_constants, translation, translation_constants } => {
                let (a0, am, a1) = (&a_start.inertia_inverse, &a_mid.inertia_inverse, &a_end.inertia_inverse);
                let r = rotation.rk4(rotation_constants, dt, a0, am, a1);
                let (a0, am, a1) = (&a_start.thrust_column, &a_mid.thrust_column, &a_end.thrust_column);
                let t = translation.rk4(translation_constants, dt, a0, am, a1);
                let defect = r.defect().or(t.defect());
                let next = Blocks::Decoupled {
                    rotation: r,
                    rotation_constants: *rotation_constants,
                    translation: t,
                    translation_constants: *translation_constants,
                };
                (next, defect)
            }
        };
        let time = self.time + dt;
        if let Some(block) = defect {
            return Err(RiccatiError::NotPositiveDefinite { time, block, gamma: self.params.gamma });
        }
        self.state = next;
        self.time = time;
        Ok(())
    }
}

/// Solve `A X = B` for a small square `A` by Gaussian elimination with partial
/// pivoting (generic in the sizes, allocation-free). `None` when a pivot is zero or
/// the result is not finite.
pub(crate) fn solve_small<const K: usize, const M: usize>(
    mut a: SMatrix<f64, K, K>,
    mut b: SMatrix<f64, K, M>,
) -> Option<SMatrix<f64, K, M>> {
    for col in 0..K {
        let pivot = (col..K).max_by(|&i, &j| a[(i, col)].abs().total_cmp(&a[(j, col)].abs()))?;
        if a[(pivot, col)] == 0.0 {
            return None;
        }
        a.swap_rows(col, pivot);
        b.swap_rows(col, pivot);
        let inv = 1.0 / a[(col, col)];
        for row in col + 1..K {
            let f = a[(row, col)] * inv;
            if f != 0.0 {
                for k in col..K {
                    a[(row, k)] -= f * a[(col, k)];
                }
                for k in 0..M {
                    b[(row, k)] -= f * b[(col, k)];
                }
            }
        }
    }
    for col in (0..K).rev() {
        let inv = 1.0 / a[(col, col)];
        for k in 0..M {
            let mut v = b[(col, k)];
            for j in col + 1..K {
                v -= a[(col, j)] * b[(j, k)];
            }
            b[(col, k)] = v * inv;
        }
    }
    b.iter().all(|v| v.is_finite()).then_some(b)
}
