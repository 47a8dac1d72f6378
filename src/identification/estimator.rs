//! The estimator (10): `x̂`, `χ̂` driven by the innovation `y − x̂` through the gain
//! `Σ⁻¹[I; 0]`, stepped with backward Euler.
//!
//! ```math
//! \dot{\hat\xi} = F\hat\xi + \begin{bmatrix} b(y)\\0\end{bmatrix} + \Sigma^{-1}\begin{bmatrix} I\\0\end{bmatrix}(y - \hat x).
//! ```
//!
//! ## Why implicit, and how
//! With the block factorisation `Σ⁻¹[I; 0] = [Π + P U Pᵀ; −U Pᵀ]`, `U = S⁻¹ ≈ 3·10⁶`
//! (paper's `Q₀`), the error dynamics have a pole near `−4.5·10⁶ s⁻¹`: an explicit
//! step of 1 ms is unstable by six orders of magnitude. Backward Euler is L-stable
//! (that mode is damped by `1/(1 + 4500)` per step) and first-order accurate on the
//! slow modes (time constants 0.1–1 s here, relative error ≈ `h/(2τ)` ≤ 1 %).
//!
//! Written out with `r = y₊ − x̂₊` (the innovation after the step) and
//! `e₀ = y₊ − x̂ − h(a χ̂ + b)` (before it), backward Euler on eq. (10) is
//! `(I + hΠ + h(P − h a) U Pᵀ) r = e₀`, `χ̂₊ = χ̂ − h U Pᵀ r`, `x̂₊ = y₊ − r`.
//! Woodbury's identity with `D = I + hΠ` and `G = D⁻¹P` eliminates `U` entirely:
//!
//! ```math
//! \bigl(S + h\,G^\top (P - h a)\bigr)\,c = G^\top e_0,\qquad r = D^{-1}\bigl(e_0 - h(P - ha)\,c\bigr),\qquad
//! \hat\chi_+ = \hat\chi - h\,c,
//! ```
//!
//! so only a 6×6 SPD Cholesky factorisation (of `D`) and a 4×4 LU factorisation are
//! needed, both well conditioned (`S ≈ 3·10⁻⁷` is added to `h GᵀP ≈ 10⁻³`), and the
//! stiff gain `U` is never formed (`proofs/identification_implicit_estimator.md`;
//! the tests compare it with backward Euler on the literal 10×10 system).
//! `Σ` is never inverted; `(Π, P, S)` are the factors of its block `LDLᵀ` factorisation.

use nalgebra::{Matrix3, SMatrix, SVector, Vector3, Vector4, Vector6};

use super::model::{Regressor, RigidBodyModel};
use super::riccati::{solve_small, Channel, Layout, RiccatiParams, StructuredRiccati};
use super::IdentificationError;

/// The H∞ identifier of §3.1: Riccati equation (11) and estimator (10) on one clock.
///
/// ```
/// use nalgebra::{Matrix3, Vector3};
/// use rotor_ftc::airframe::presets;
/// use rotor_ftc::identification::{Identifier, RiccatiParams};
/// let mut id = Identifier::from_airframe(&presets::paper_hexarotor(), RiccatiParams::default()).unwrap();
/// let (w, v, r) = (Vector3::zeros(), Vector3::zeros(), Matrix3::identity());
/// let hover = *id.step(0.001, &w, &v, &r).unwrap(); // first sample: initialises x̂
/// assert_eq!(hover[3], 6.05 * rotor_ftc::identification::GRAVITY);
/// for _ in 0..100 {
///     id.step(0.001, &w, &v, &r).unwrap(); // hovering: the estimate stays at trim
/// }
/// assert!((id.wrench()[3] - hover[3]).abs() < 1e-9);
/// ```
#[derive(Debug, Clone)]
pub struct Identifier {
    model: RigidBodyModel,
    riccati: StructuredRiccati,
    state: Vector6<f64>,
    chi: Vector4<f64>,
    wrench: [f64; 4],
    last_regressor: Regressor,
    last_drift: Vector6<f64>,
    started: bool,
}

impl Identifier {
    /// An identifier for `model` with Riccati tuning `params` (use
    /// `RiccatiParams::default()` for the paper's values).
    pub fn new(model: RigidBodyModel, params: RiccatiParams) -> Result<Self, IdentificationError> {
        let riccati = StructuredRiccati::for_inertia(params, model.inertia_inverse())?;
        let chi = model.hover_wrench();
        let last_regressor = model.regressor(&Matrix3::identity());
        Ok(Identifier {
            model,
            riccati,
            state: Vector6::zeros(),
            chi,
            wrench: [chi[0], chi[1], chi[2], chi[3]],
            last_regressor,
            last_drift: Vector6::zeros(),
            started: false,
        })
    }

    /// An identifier for an airframe (its mass and inertia must be given).
    pub fn from_airframe(
        airframe: &crate::airframe::Airframe,
        params: RiccatiParams,
    ) -> Result<Self, IdentificationError> {
        Identifier::new(RigidBodyModel::from_airframe(airframe)?, params)
    }

    /// Start over: `Σ = Σ(0)`, `χ̂ = ` hover trim; the next measurement sets `x̂₀`.
    pub fn reset(&mut self) {
        self.riccati.reset();
        self.chi = self.model.hover_wrench();
        self.wrench = [self.chi[0], self.chi[1], self.chi[2], self.chi[3]];
        self.started = false;
    }

    /// Take the measurement `y = (ω, v)` with attitude `R` (body → world), `dt` seconds
    /// after the previous one, and return the wrench estimate `χ̂ = (τx, τy, τz, T)`.
    ///
    /// The first measurement after [`new`](Self::new) or [`reset`](Self::reset) only
    /// initialises `x̂₀ = y` (the paper's choice, after eq. 9) and returns the hover trim;
    /// its `dt` is not used. Later ones integrate eq. (11) over `dt` with `a(y)`
    /// interpolated between the two samples, then take one backward-Euler step of
    /// eq. (10): `Σ` and the innovation `y − x̂` at the new sample, the measured
    /// signals `a(y)`, `b(y)` at the mean of the two samples. Allocation-free. On error
    /// (non-finite input, `Σ` no longer positive definite) the state is unchanged.
    pub fn step(
        &mut self,
        dt: f64,
        omega: &Vector3<f64>,
        velocity: &Vector3<f64>,
        rotation: &Matrix3<f64>,
    ) -> Result<&[f64; 4], IdentificationError> {
        let finite = omega.iter().chain(velocity.iter()).chain(rotation.iter()).all(|x| x.is_finite());
        if !finite {
            return Err(IdentificationError::NonFiniteMeasurement { time: self.riccati.time() });
        }
        let y = Vector6::new(omega.x, omega.y, omega.z, velocity.x, velocity.y, velocity.z);
        let a = self.model.regressor(rotation);
        let b = self.model.drift(omega);
        if !self.started {
            self.state = y;
            self.last_regressor = a;
            self.last_drift = b;
            self.started = true;
            return Ok(&self.wrench);
        }
        let saved = self.riccati.save();
        self.riccati.step(dt, &self.last_regressor, &a)?;
        // The measured signals a(y), b(y) over the step: the mean of the two samples
        // (second-order accurate; the end values alone leave an O(h) bias).
        let a_mean = self.last_regressor.lerp(&a, 0.5);
        let b_mean = (self.last_drift + b) * 0.5;
        let Some((state, chi)) = implicit_step(&self.riccati, dt, &a_mean, &b_mean, &y, &self.state, &self.chi) else {
            let time = self.riccati.time();
            self.riccati.restore(saved);
            return Err(IdentificationError::SingularStep { time });
        };
        self.state = state;
        self.chi = chi;
        self.last_regressor = a;
        self.last_drift = b;
        self.wrench = [chi[0], chi[1], chi[2], chi[3]];
        Ok(&self.wrench)
    }

    /// The current wrench estimate `χ̂ = (τx, τy, τz, T)` (N·m, N).
    pub fn wrench(&self) -> &[f64; 4] {
        &self.wrench
    }

    /// The current state estimate `x̂ = (ω̂, v̂)`.
    pub fn state_estimate(&self) -> &Vector6<f64> {
        &self.state
    }

    /// The Riccati integrator (to inspect `Σ`).
    pub fn riccati(&self) -> &StructuredRiccati {
        &self.riccati
    }

    /// The model of eqs. (6)–(7) in use.
    pub fn model(&self) -> &RigidBodyModel {
        &self.model
    }
}

internal! {
/// One backward-Euler step of eq. (10) from `(x̂, χ̂)` over `h`: `Σ` (from `riccati`)
/// and `y` at the end of the step, `a`, `b` the measured signals over the step (see the
/// module docs). Works channel by channel when the Riccati state is split. `None` if a
/// factorisation fails.
///
/// Not part of the API: `pub` only with the feature `internals` (the crate's own
/// integration tests and benches), `pub(crate)` otherwise.
item: fn implicit_step(
    riccati: &StructuredRiccati,
    h: f64,
    a: &Regressor,
    b: &Vector6<f64>,
    y: &Vector6<f64>,
    state: &Vector6<f64>,
    chi: &Vector4<f64>,
) -> Option<(Vector6<f64>, Vector4<f64>)> {
    let e0 = y - state - (a.apply(chi) + b) * h;
    let (r, c) = match riccati.layout() {
        Layout::Whole(whole) => channel_step(whole, h, &a.dense(), &e0)?,
        Layout::Split(rotation, translation) => {
            let (r1, c1) = channel_step(rotation, h, &a.inertia_inverse, &e0.fixed_rows::<3>(0).into_owned())?;
            let (r2, c2) = channel_step(translation, h, &a.thrust_column, &e0.fixed_rows::<3>(3).into_owned())?;
            (Vector6::new(r1.x, r1.y, r1.z, r2.x, r2.y, r2.z), Vector4::new(c1.x, c1.y, c1.z, c2.x))
        }
        Layout::Axes(axes, translation) => {
            let mut r = Vector6::zeros();
            let mut c = Vector4::zeros();
            for (i, axis) in axes.iter().enumerate() {
                let ai = SMatrix::<f64, 1, 1>::new(a.inertia_inverse[(i, i)]);
                let (ri, ci) = channel_step(axis, h, &ai, &SVector::<f64, 1>::new(e0[i]))?;
                r[i] = ri[0];
                c[i] = ci[0];
            }
            let (r2, c2) = channel_step(translation, h, &a.thrust_column, &e0.fixed_rows::<3>(3).into_owned())?;
            r.fixed_rows_mut::<3>(3).copy_from(&r2);
            c[3] = c2[0];
            (r, c)
        }
    };
    Some((y - r, chi - c * h))
}
}

/// The block elimination of the module docs on one channel: returns the innovation
/// `r = y₊ − x̂₊` and `c` with `χ̂₊ = χ̂ − h c`.
fn channel_step<const N: usize, const K: usize>(
    ch: &Channel<N, K>,
    h: f64,
    a: &SMatrix<f64, N, K>,
    e0: &SVector<f64, N>,
) -> Option<(SVector<f64, N>, SVector<f64, K>)> {
    let d = (SMatrix::<f64, N, N>::identity() + ch.pi * h).cholesky()?;
    let g = d.solve(&ch.p);
    let x = (ch.p - a * h) * h;
    let m = ch.s + g.transpose() * x;
    let c = solve_small(m, g.transpose() * e0)?;
    let r = d.solve(&(e0 - x * c));
    Some((r, c))
}
