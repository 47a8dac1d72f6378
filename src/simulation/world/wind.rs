//! The wind (`[wind]`): a mean wind, Dryden turbulence and discrete `1 − cos` gusts, in
//! the world frame (NED), seeded from the run's seed ([`Stream::Wind`]).
//!
//! ## Turbulence: Dryden, MIL-F-8785C low altitude
//! With `σ_u = σ_v = turbulence` (the horizontal components, m/s) and the reference
//! altitude `h` (ft, at least 10 ft, as the specification asks):
//! `σ_w = σ_u (0.177 + 0.000823 h)^0.4`, `L_w = h`, `L_u = L_v = h / (0.177 + 0.000823 h)^1.2`
//! (MIL-F-8785C §3.7.2.3; MIL-HDBK-1797 Appendix A gives the same). The time scale of each
//! spectrum is `T = L / V` with `V` the air speed; a hovering vehicle has none, so this
//! model uses `V = max(mean wind, 1 m/s)` for the whole run (the floor: 1 m/s).
//!
//! The components (u along the mean wind's direction, v across it, both horizontal; w down)
//! are the outputs of the Dryden shaping filters driven by unit white noise,
//!
//! ```math
//! H_u(s) = \frac{σ_u\sqrt{2T_u}}{1 + T_u s},\qquad
//! H_{v,w}(s) = σ\sqrt{T}\,\frac{1 + \sqrt3\,T s}{(1 + T s)^2},
//! ```
//!
//! whose autocorrelations are `σ² e^{−τ/T}` and `σ² e^{−τ/T}(1 − τ/(2T))`. Each filter is
//! a linear state `x' = F x + G ξ`, `y = C x`; with `P` its stationary covariance
//! (closed form, `proofs/world_dryden_discretisation.md`), the exact discretisation over
//! the step `h` is `x_{k+1} = Φ x_k + L ν_k`, `Φ = e^{F h}`, `L Lᵀ = P − Φ P Φᵀ`,
//! `ν_k ~ N(0, I)`, started from `x_0 ~ N(0, P)`: the sampled process is stationary with
//! exactly the continuous process's variance and autocorrelation at every multiple of `h`.
//!
//! ## Gusts
//! Discrete gusts `A/2 (1 − cos(2π (t − t₀)/d))` for `t₀ ≤ t ≤ t₀ + d`, horizontal in a
//! direction uniform on the circle, at the times of a Poisson process of mean interval
//! `gust_interval` (the next gust is drawn when the previous one ends).

use nalgebra::{Matrix2, Vector2, Vector3};
use rand::rngs::StdRng;
use rand::Rng;
use rand_distr::StandardNormal;

use super::draws::{world_rng, Stream};

/// Feet per metre.
const FT_PER_M: f64 = 1.0 / 0.3048;
/// The air-speed floor of the turbulence's time scale, m/s.
pub const AIRSPEED_FLOOR: f64 = 1.0;

/// The wind of a scenario (`[wind]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WindSettings {
    /// Mean wind speed, m/s.
    pub mean: f64,
    /// Direction the wind blows towards, degrees from north (x) towards east (y).
    pub direction_deg: f64,
    /// Dryden σ of the horizontal components, m/s.
    pub turbulence: f64,
    /// Reference altitude of the Dryden model, m (at least 10 ft = 3.048 m).
    pub altitude: f64,
    /// Gust amplitude `A`, m/s (0: no gusts).
    pub gust_amplitude: f64,
    /// Gust duration `d`, s.
    pub gust_duration: f64,
    /// Mean time between gusts, s.
    pub gust_interval: f64,
}

impl WindSettings {
    /// Still air (the paper's world).
    pub const CALM: WindSettings = WindSettings {
        mean: 0.0,
        direction_deg: 0.0,
        turbulence: 0.0,
        altitude: 10.0,
        gust_amplitude: 0.0,
        gust_duration: 2.0,
        gust_interval: 20.0,
    };

    /// True when the wind is zero at all times.
    pub fn is_calm(&self) -> bool {
        self.mean == 0.0 && self.turbulence == 0.0 && self.gust_amplitude == 0.0
    }

    /// `(σ_u, σ_v, σ_w)` and `(L_u, L_v, L_w)` (m) of the Dryden low-altitude model (module docs).
    pub fn dryden(&self) -> ([f64; 3], [f64; 3]) {
        let h_ft = (self.altitude * FT_PER_M).max(10.0);
        let k = 0.177 + 0.000823 * h_ft;
        let s = self.turbulence;
        let l_uv = h_ft / k.powf(1.2) / FT_PER_M;
        ([s, s, s * k.powf(0.4)], [l_uv, l_uv, h_ft / FT_PER_M])
    }

    /// The air speed `V` of the spectra's time scale, m/s: `max(mean, 1)`.
    pub fn airspeed(&self) -> f64 {
        self.mean.max(AIRSPEED_FLOOR)
    }
}

/// One Dryden component as an exactly discretised two-state filter (module docs); the
/// first-order `u` uses the first state only.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DrydenFilter {
    phi: Matrix2<f64>,
    noise: Matrix2<f64>,
    output: Vector2<f64>,
    stationary: Matrix2<f64>,
    x: Vector2<f64>,
}

impl DrydenFilter {
    /// The first-order (longitudinal) filter of σ and time scale `T` = L/V (s), step `h`:
    /// `x' = −x/T + ξ`, `P = T/2`, `y = σ √(2/T) x`.
    pub fn first_order(sigma: f64, time_scale: f64, h: f64) -> Self {
        let t = time_scale;
        let a = (-h / t).exp();
        let p = t / 2.0;
        let phi = Matrix2::new(a, 0.0, 0.0, 0.0);
        let stationary = Matrix2::new(p, 0.0, 0.0, 0.0);
        let noise = Matrix2::new((p * (1.0 - a * a)).sqrt(), 0.0, 0.0, 0.0);
        DrydenFilter {
            phi,
            noise,
            output: Vector2::new(sigma * (2.0 / t).sqrt(), 0.0),
            stationary,
            x: Vector2::zeros(),
        }
    }

    /// The second-order (lateral, vertical) filter: `x₁' = x₂`,
    /// `x₂' = −x₁/T² − 2x₂/T + ξ`, `y = σ √T (x₁/T² + √3 x₂/T)`, `P = diag(T³/4, T/4)`.
    pub fn second_order(sigma: f64, time_scale: f64, h: f64) -> Self {
        let t = time_scale;
        let f = Matrix2::new(0.0, 1.0, -1.0 / (t * t), -2.0 / t);
        let phi = (f * h).exp();
        let stationary = Matrix2::new(t * t * t / 4.0, 0.0, 0.0, t / 4.0);
        let q = stationary - phi * stationary * phi.transpose();
        let q = (q + q.transpose()) * 0.5;
        // Invariant: Q = P − Φ P Φᵀ = ∫₀ʰ e^{Fs} G Gᵀ e^{Fᵀs} ds is positive definite for h > 0;
        // should rounding make it semi-definite, the lower-triangular square root by hand.
        let noise = match q.cholesky() {
            Some(c) => c.l(),
            None => {
                let l11 = q[(0, 0)].max(0.0).sqrt();
                let l21 = if l11 > 0.0 { q[(1, 0)] / l11 } else { 0.0 };
                Matrix2::new(l11, 0.0, l21, (q[(1, 1)] - l21 * l21).max(0.0).sqrt())
            }
        };
        let output = Vector2::new(1.0 / (t * t), 3f64.sqrt() / t) * sigma * t.sqrt();
        DrydenFilter { phi, noise, output, stationary, x: Vector2::zeros() }
    }

    /// The stationary variance of the output, `C P Cᵀ` (σ² by construction).
    pub fn variance(&self) -> f64 {
        (self.output.transpose() * self.stationary * self.output)[(0, 0)]
    }

    /// Draw the state from its stationary law `N(0, P)`.
    fn start(&mut self, rng: &mut StdRng) {
        let p = &self.stationary;
        let n = Vector2::new(rng.sample::<f64, _>(StandardNormal), rng.sample::<f64, _>(StandardNormal));
        self.x = Vector2::new(p[(0, 0)].sqrt() * n.x, p[(1, 1)].sqrt() * n.y);
    }

    /// The output now, then advance one step.
    pub fn next(&mut self, rng: &mut StdRng) -> f64 {
        let y = self.output.dot(&self.x);
        let n = Vector2::new(rng.sample::<f64, _>(StandardNormal), rng.sample::<f64, _>(StandardNormal));
        self.x = self.phi * self.x + self.noise * n;
        y
    }
}

/// The wind at the vehicle, advanced one step at a time (allocation-free).
#[derive(Debug, Clone)]
pub struct Wind {
    settings: WindSettings,
    rng: StdRng,
    mean: Vector3<f64>,
    along: Vector3<f64>,
    across: Vector3<f64>,
    filters: [DrydenFilter; 3],
    next_gust: f64,
    gust_direction: Vector3<f64>,
    now: Vector3<f64>,
}

impl Wind {
    /// The wind of `settings` at step `h`, seeded by the run's `seed`.
    pub fn new(settings: WindSettings, h: f64, seed: u64) -> Self {
        let mut rng = world_rng(seed, Stream::Wind);
        let dir = settings.direction_deg.to_radians();
        let along = Vector3::new(dir.cos(), dir.sin(), 0.0);
        let across = Vector3::new(-dir.sin(), dir.cos(), 0.0);
        let (sigma, length) = settings.dryden();
        let v = settings.airspeed();
        let mut filters = [
            DrydenFilter::first_order(sigma[0], length[0] / v, h),
            DrydenFilter::second_order(sigma[1], length[1] / v, h),
            DrydenFilter::second_order(sigma[2], length[2] / v, h),
        ];
        if settings.turbulence > 0.0 {
            filters.iter_mut().for_each(|f| f.start(&mut rng));
        }
        let mut wind = Wind {
            settings,
            mean: along * settings.mean,
            along,
            across,
            filters,
            next_gust: f64::INFINITY,
            gust_direction: Vector3::zeros(),
            now: Vector3::zeros(),
            rng,
        };
        if settings.gust_amplitude > 0.0 {
            wind.draw_gust(0.0);
        }
        wind.now = wind.mean;
        wind
    }

    fn draw_gust(&mut self, after: f64) {
        let u: f64 = self.rng.random();
        self.next_gust = after - self.settings.gust_interval * (1.0 - u).ln();
        let angle = self.rng.random::<f64>() * std::f64::consts::TAU;
        self.gust_direction = Vector3::new(angle.cos(), angle.sin(), 0.0);
    }

    /// The wind at time `t` (world, m/s), advancing the turbulence by one step. Call once
    /// per step with increasing `t`.
    pub fn sample(&mut self, t: f64) -> Vector3<f64> {
        let mut w = self.mean;
        if self.settings.turbulence > 0.0 {
            let [u, v, d] = &mut self.filters;
            let rng = &mut self.rng;
            w += self.along * u.next(rng) + self.across * v.next(rng) + Vector3::new(0.0, 0.0, d.next(rng));
        }
        if self.settings.gust_amplitude > 0.0 {
            let d = self.settings.gust_duration;
            let s = t - self.next_gust;
            if s >= 0.0 && s <= d {
                let a = self.settings.gust_amplitude * 0.5 * (1.0 - (std::f64::consts::TAU * s / d).cos());
                w += self.gust_direction * a;
            } else if s > d {
                let end = self.next_gust + d;
                self.draw_gust(end);
            }
        }
        self.now = w;
        w
    }

    /// The last sample (the mean wind before the first).
    pub fn now(&self) -> Vector3<f64> {
        self.now
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn the_filters_have_the_dryden_variance_by_construction() {
        for t in [0.5, 5.0, 36.0] {
            assert!((DrydenFilter::first_order(1.3, t, 1e-3).variance() / 1.69 - 1.0).abs() < 1e-12);
            assert!((DrydenFilter::second_order(1.3, t, 1e-3).variance() / 1.69 - 1.0).abs() < 1e-12);
        }
    }

    /// Sample autocorrelation against the Dryden forms, `e^{−τ/T}` and
    /// `e^{−τ/T}(1 − τ/(2T))`, at lags 0, T/2, T, 2T (from 400 T of samples).
    #[test]
    fn sampled_turbulence_has_the_dryden_autocorrelation() {
        let (t, h, sigma) = (0.5, 0.01, 2.0);
        let n = (400.0 * t / h) as usize;
        for (second, form) in [(false, 0), (true, 1)] {
            let mut f =
                if second { DrydenFilter::second_order(sigma, t, h) } else { DrydenFilter::first_order(sigma, t, h) };
            let mut rng = StdRng::seed_from_u64(11);
            f.start(&mut rng);
            let y: Vec<f64> = (0..n).map(|_| f.next(&mut rng)).collect();
            for lag_t in [0.0, 0.5, 1.0, 2.0] {
                let lag = (lag_t * t / h).round() as usize;
                let r: f64 = (0..n - lag).map(|k| y[k] * y[k + lag]).sum::<f64>() / (n - lag) as f64 / (sigma * sigma);
                let tau = lag as f64 * h / t;
                let expected = if form == 0 { (-tau).exp() } else { (-tau).exp() * (1.0 - tau / 2.0) };
                assert!((r - expected).abs() < 0.08, "second {second}, lag {lag_t} T: {r} vs {expected}");
            }
        }
    }

    #[test]
    fn dryden_low_altitude_scales() {
        let w = WindSettings { turbulence: 1.0, altitude: 10.0, ..WindSettings::CALM };
        let (s, l) = w.dryden();
        let h = 10.0 / 0.3048;
        let k: f64 = 0.177 + 0.000823 * h;
        assert_eq!(s[0], 1.0);
        assert!((s[2] - k.powf(0.4)).abs() < 1e-12 && s[2] < 1.0);
        assert!((l[2] - 10.0).abs() < 1e-9);
        assert!((l[0] * 0.3048 * k.powf(1.2) / 0.3048 - 10.0).abs() < 1e-9);
        // Below 10 ft, the model is held at 10 ft.
        let low = WindSettings { altitude: 1.0, ..w }.dryden();
        assert!((low.1[2] - 3.048).abs() < 1e-9);
    }

    #[test]
    fn gusts_follow_one_minus_cosine_and_the_wind_is_seeded() {
        let s = WindSettings { gust_amplitude: 4.0, gust_duration: 1.0, gust_interval: 3.0, ..WindSettings::CALM };
        let mut w = Wind::new(s, 1e-3, 5);
        let mut peak: f64 = 0.0;
        let mut samples = Vec::new();
        for k in 0..60_000 {
            let v = w.sample(k as f64 * 1e-3);
            assert!(v.z == 0.0 && v.norm() <= 4.0 + 1e-12);
            peak = peak.max(v.norm());
            samples.push(v);
        }
        assert!(peak > 3.99, "{peak}");
        let mut again = Wind::new(s, 1e-3, 5);
        assert!(samples.iter().enumerate().all(|(k, v)| *v == again.sample(k as f64 * 1e-3)));
        let mut other = Wind::new(s, 1e-3, 6);
        assert!(samples.iter().enumerate().any(|(k, v)| *v != other.sample(k as f64 * 1e-3)));
    }
}
