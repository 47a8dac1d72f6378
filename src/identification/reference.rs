//! Eq. (11) exactly as printed, on the full 10×10 `Σ` with faer: the oracle the
//! structured integrator of [`super::riccati`] is tested against.
//!
//! Classical RK4 on
//! `Σ̇ = −ΣF − FᵀΣ + diag(I, −γ⁻²Q) − Σ diag(I, KKᵀ) Σ`, with the paper's
//! `Q = Σ₂ᵀΣ₁⁻²Σ₂` evaluated from the stage's own `Σ` (Cholesky solve with `Σ₁`).
//! An oracle for small steps, short horizons and a well-conditioned `Q₀`: with the
//! paper's `Q₀ = 3·10⁻⁷ I` it keeps the Schur complement `S` only to about 1e-4
//! relative at 1 kHz, `S` being a small difference of `O(0.3)` entries of `Σ` (see
//! [`super::riccati`]). It allocates (about 33 µs a step); it is not for the 1 kHz loop.

use faer::linalg::solvers::Solve;
use faer::{Mat, MatRef, Side};

use super::model::Regressor;
use super::riccati::{ChiWeight, RiccatiError, RiccatiParams};

/// The literal 10×10 integrator of eq. (11).
#[derive(Debug, Clone)]
pub struct ReferenceRiccati {
    params: RiccatiParams,
    sigma: Mat<f64>,
    time: f64,
}

fn to_faer<const R: usize, const C: usize>(m: &nalgebra::SMatrix<f64, R, C>) -> Mat<f64> {
    Mat::from_fn(R, C, |i, j| m[(i, j)])
}

impl ReferenceRiccati {
    /// Start at `Σ(0) = diag(P₀, Q₀)`.
    pub fn new(params: RiccatiParams) -> Result<Self, RiccatiError> {
        params.validate()?;
        let mut sigma = Mat::<f64>::zeros(10, 10);
        sigma.as_mut().submatrix_mut(0, 0, 6, 6).copy_from(to_faer(&params.p0));
        sigma.as_mut().submatrix_mut(6, 6, 4, 4).copy_from(to_faer(&params.q0));
        Ok(ReferenceRiccati { params, sigma, time: 0.0 })
    }

    /// The current `Σ`.
    pub fn sigma(&self) -> MatRef<'_, f64> {
        self.sigma.as_ref()
    }

    /// Time integrated so far, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The right-hand side of eq. (11) at `Σ` and the regressor `a`.
    pub fn rhs(&self, sigma: MatRef<'_, f64>, a: &Regressor) -> Result<Mat<f64>, RiccatiError> {
        let mut f = Mat::<f64>::zeros(10, 10);
        f.as_mut().submatrix_mut(0, 6, 6, 4).copy_from(to_faer(&a.dense()));
        let mut g = Mat::<f64>::zeros(10, 10);
        g.as_mut().submatrix_mut(0, 0, 6, 6).copy_from(Mat::<f64>::identity(6, 6));
        g.as_mut().submatrix_mut(6, 6, 4, 4).copy_from(to_faer(&self.params.kkt));
        let q = match self.params.weight {
            ChiWeight::Paper => {
                let s1 = sigma.submatrix(0, 0, 6, 6);
                let s2 = sigma.submatrix(0, 6, 6, 4);
                let llt = s1.llt(Side::Lower).map_err(|_| RiccatiError::NotPositiveDefinite {
                    time: self.time,
                    block: "Sigma1",
                    gamma: self.params.gamma,
                })?;
                let x = llt.solve(s2); // Σ₁⁻¹Σ₂
                x.transpose() * &x // Σ₂ᵀΣ₁⁻²Σ₂
            }
            ChiWeight::Constant(q) => to_faer(&q),
        };
        let mut c = Mat::<f64>::zeros(10, 10);
        c.as_mut().submatrix_mut(0, 0, 6, 6).copy_from(Mat::<f64>::identity(6, 6));
        c.as_mut().submatrix_mut(6, 6, 4, 4).copy_from(q * (-self.params.gamma.powi(-2)));
        Ok(-(sigma * &f) - f.transpose() * sigma + c - sigma * &g * sigma)
    }

    /// One RK4 step of length `dt`, `a` interpolated linearly from `a_start` to `a_end`
    /// (the same convention as the structured integrator). Errors if `Σ` is no longer
    /// positive definite afterwards.
    pub fn step(&mut self, dt: f64, a_start: &Regressor, a_end: &Regressor) -> Result<(), RiccatiError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(RiccatiError::Step { dt });
        }
        let am = a_start.lerp(a_end, 0.5);
        let s = self.sigma.as_ref();
        let k1 = self.rhs(s, a_start)?;
        let k2 = self.rhs((s + &k1 * (0.5 * dt)).as_ref(), &am)?;
        let k3 = self.rhs((s + &k2 * (0.5 * dt)).as_ref(), &am)?;
        let k4 = self.rhs((s + &k3 * dt).as_ref(), a_end)?;
        let next = s + (k1 + (k2 + k3) * 2.0 + k4) * (dt / 6.0);
        let next = (&next + next.transpose()) * 0.5;
        if next.llt(Side::Lower).is_err() {
            return Err(RiccatiError::NotPositiveDefinite {
                time: self.time + dt,
                block: "Sigma",
                gamma: self.params.gamma,
            });
        }
        self.sigma = next;
        self.time += dt;
        Ok(())
    }
}
