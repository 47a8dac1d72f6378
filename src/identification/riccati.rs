//! The Riccati equation (11) of the H∞ identifier, integrated in structured form.
//!
//! Eq. (11) is the information form of an H∞ filter for `ξ = (x, χ)`:
//!
//! $$ \dot\Sigma = -\Sigma F - F^\top\Sigma + \begin{bmatrix} I & 0 \\ 0 & -\gamma^{-2} Q\end{bmatrix}
//!    - \Sigma \begin{bmatrix} I & 0 \\ 0 & KK^\top\end{bmatrix}\Sigma, \qquad
//!    F = \begin{bmatrix} 0 & a(y) \\ 0 & 0\end{bmatrix},\ \Sigma(0) = \mathrm{diag}(P_0, Q_0). $$
//!
//! ## Why not integrate the 10×10 `Σ` directly
//! With the paper's `Q₀ = 3·10⁻⁷ I` and `Q = Σ₂ᵀΣ₁⁻²Σ₂`, the block `Σ₃` stays near
//! `3·10⁻⁷` while the terms of `Σ̇₃` are of order 20 and cancel to rounding: any
//! integrator of the full `Σ` loses all digits of `Σ₃` in the first step (the literal
//! integrator in [`super::reference`] shows it). The cancellation is exact algebra, so
//! it is done once, on paper (`proofs/identification_structured_riccati.md`):
//! with `Π = Σ₁⁻¹`, `P = Σ₁⁻¹Σ₂` and the Schur complement `S = Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂`,
//!
//! $$ \dot\Pi = I - \Pi^2 + P W P^\top,\qquad \dot P = -a - \Pi P - P W S,\qquad
//!    \dot S = P^\top P - \gamma^{-2} Q - S W S, $$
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
//! Everything is fixed-size nalgebra on the stack: no allocation.

use nalgebra::{Matrix4, Matrix6, SMatrix};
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

/// The structured state `(Π, P, S) = (Σ₁⁻¹, Σ₁⁻¹Σ₂, Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂)`.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Blocks {
    pi: Matrix6<f64>,
    p: Matrix6x4,
    s: Matrix4<f64>,
}

impl Blocks {
    fn axpy(&self, h: f64, d: &Blocks) -> Blocks {
        Blocks { pi: self.pi + d.pi * h, p: self.p + d.p * h, s: self.s + d.s * h }
    }
}

/// Eq. (11) integrated as `(Π, P, S)`; see the module docs.
#[derive(Debug, Clone, PartialEq)]
pub struct StructuredRiccati {
    params: RiccatiParams,
    /// Coefficient of `PᵀP` in `Ṡ`: `1 − γ⁻²` for the paper's `Q`, `1` for a constant `Q`.
    ptp_coefficient: f64,
    /// `γ⁻² Q` for a constant `Q` (zero for the paper's).
    scaled_q: Matrix4<f64>,
    /// Paper's `Q` with `γ = 1`: `Ṡ = −S W S`, stepped exactly.
    exact_s: bool,
    state: Blocks,
    time: f64,
}

impl StructuredRiccati {
    /// Start at `Σ(0) = diag(P₀, Q₀)`: `Π = P₀⁻¹`, `P = 0`, `S = Q₀`.
    pub fn new(params: RiccatiParams) -> Result<Self, RiccatiError> {
        params.validate()?;
        let g2 = params.gamma.powi(-2);
        let (ptp_coefficient, scaled_q) = match params.weight {
            ChiWeight::Paper => (1.0 - g2, Matrix4::zeros()),
            ChiWeight::Constant(q) => (1.0, q * g2),
        };
        let exact_s = ptp_coefficient == 0.0 && scaled_q == Matrix4::zeros();
        let mut r =
            StructuredRiccati { params, ptp_coefficient, scaled_q, exact_s, state: Self::initial(&params)?, time: 0.0 };
        r.reset();
        Ok(r)
    }

    fn initial(params: &RiccatiParams) -> Result<Blocks, RiccatiError> {
        let pi = params
            .p0
            .cholesky()
            .map(|c| c.inverse())
            .ok_or(RiccatiError::Parameter { name: "p0", expected: "a finite symmetric positive definite matrix" })?;
        Ok(Blocks { pi: (pi + pi.transpose()) * 0.5, p: Matrix6x4::zeros(), s: params.q0 })
    }

    /// Back to `Σ(0)` and `t = 0`.
    pub fn reset(&mut self) {
        // Invariant: `new` validated `p0`, so `initial` cannot fail here.
        if let Ok(b) = Self::initial(&self.params) {
            self.state = b;
        }
        self.time = 0.0;
    }

    /// The parameters in use.
    pub fn params(&self) -> &RiccatiParams {
        &self.params
    }

    /// Time integrated so far, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// `Π = Σ₁⁻¹` (6×6, symmetric positive definite).
    pub fn sigma1_inverse(&self) -> &Matrix6<f64> {
        &self.state.pi
    }

    /// `P = Σ₁⁻¹Σ₂` (6×4). The paper's weight is `Q = PᵀP`.
    pub fn coupling(&self) -> &Matrix6x4 {
        &self.state.p
    }

    /// The Schur complement `S = Σ₃ − Σ₂ᵀΣ₁⁻¹Σ₂` (4×4, symmetric positive definite).
    pub fn schur(&self) -> &Matrix4<f64> {
        &self.state.s
    }

    /// The weight `Q` of eq. (9) at the current time.
    pub fn chi_weight(&self) -> Matrix4<f64> {
        match self.params.weight {
            ChiWeight::Paper => self.state.p.transpose() * self.state.p,
            ChiWeight::Constant(q) => q,
        }
    }

    /// Rebuild the full `Σ` (eq. 12 partition): `Σ₁ = Π⁻¹`, `Σ₂ = Σ₁P`, `Σ₃ = S + PᵀΣ₁P`.
    /// For tests and inspection; the identifier itself never forms `Σ`.
    pub fn sigma(&self) -> Matrix10 {
        let Blocks { pi, p, s } = self.state;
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

    /// The right-hand sides of `(Π, P, S)` at the regressor `a` (dense 6×4).
    fn rhs(&self, x: &Blocks, a: &Matrix6x4) -> Blocks {
        let w = &self.params.kkt;
        let pw = x.p * w;
        let pi = Matrix6::identity() - x.pi * x.pi + pw * x.p.transpose();
        let p = -a - x.pi * x.p - pw * x.s;
        let mut s = -(x.s * w * x.s);
        if self.ptp_coefficient != 0.0 {
            s += x.p.transpose() * x.p * self.ptp_coefficient;
        }
        s -= self.scaled_q;
        Blocks { pi, p, s }
    }

    /// Advance by `dt` with the regressor going linearly from `a_start` (at `t`) to
    /// `a_end` (at `t + dt`). On error the state is left unchanged.
    pub fn step(&mut self, dt: f64, a_start: &Regressor, a_end: &Regressor) -> Result<(), RiccatiError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RiccatiError::Step { dt });
        }
        let a0 = a_start.dense();
        let a1 = a_end.dense();
        if !a0.iter().chain(a1.iter()).all(|v| v.is_finite()) {
            return Err(RiccatiError::NonFinite { time: self.time });
        }
        let am = (a0 + a1) * 0.5;
        let x = &self.state;
        let k1 = self.rhs(x, &a0);
        let k2 = self.rhs(&x.axpy(0.5 * dt, &k1), &am);
        let k3 = self.rhs(&x.axpy(0.5 * dt, &k2), &am);
        let k4 = self.rhs(&x.axpy(dt, &k3), &a1);
        let h6 = dt / 6.0;
        let mut next = Blocks {
            pi: x.pi + (k1.pi + (k2.pi + k3.pi) * 2.0 + k4.pi) * h6,
            p: x.p + (k1.p + (k2.p + k3.p) * 2.0 + k4.p) * h6,
            s: x.s + (k1.s + (k2.s + k3.s) * 2.0 + k4.s) * h6,
        };
        if self.exact_s {
            // Ṡ = −S W S ⇔ d(S⁻¹)/dt = W: S₊ = (S⁻¹ + hW)⁻¹ = (I + h S W)⁻¹ S.
            let m = Matrix4::identity() + x.s * self.params.kkt * dt;
            if let Some(s) = m.lu().solve(&x.s) {
                next.s = s;
            }
        }
        next.pi = (next.pi + next.pi.transpose()) * 0.5;
        next.s = (next.s + next.s.transpose()) * 0.5;
        let time = self.time + dt;
        let fail = |block| RiccatiError::NotPositiveDefinite { time, block, gamma: self.params.gamma };
        if !next.pi.iter().chain(next.p.iter()).chain(next.s.iter()).all(|v| v.is_finite()) {
            return Err(fail("Sigma (non-finite entries)"));
        }
        if next.s.cholesky().is_none() {
            return Err(fail("S = Sigma3 - Sigma2' Sigma1^-1 Sigma2"));
        }
        if next.pi.cholesky().is_none() {
            return Err(fail("Sigma1"));
        }
        self.state = next;
        self.time = time;
        Ok(())
    }
}
