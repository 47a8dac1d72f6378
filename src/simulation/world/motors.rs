//! The actuators: each motor–propeller is a second-order system on its rotor speed,
//!
//! ```math
//! \frac{\omega_i(s)}{\omega_{c,i}(s)} = \frac{\omega_n^2}{s^2 + 2\zeta\omega_n s + \omega_n^2},
//! \qquad 2\zeta = 1.414,\ \omega_n = 30\ \mathrm{rad/s}
//! ```
//!
//! (NOTES, §4: "frequency and bandwidth 1.414 and 30"), its speed saturated to the
//! airframe's `[min_speed, max_speed]`. The actuator effect is `W_i = α_i ω_i²`, with
//! the fault factor `α_i` of eq. (4) (`1` when healthy) switched in at each fault's
//! time; the true wrench is `A_true W`.
//!
//! Battery sag ([`super::battery`]) multiplies the command and the speed limits by the
//! voltage factor `v(t)` before the motor responds: the true speed follows `v ω_c`, so
//! thrust and drag torque at a given command fall by `v²` (exactly nothing without sag).
//!
//! The linear motor dynamics are advanced with their exact zero-order-hold
//! discretisation (the command is held over a step): `x_{k+1} = Φ x_k + Γ u_k` with
//! `x = (ω, ω̇)`, `Φ = e^{F h}`, `Γ = ∫₀ʰ e^{F s} ds G`, both computed once from the
//! matrix exponential of the augmented matrix `[[F, G], [0, 0]] h`. After each step a
//! speed outside its range is put back on the bound with zero rate (the motor cannot
//! turn faster than its limit nor backwards).

use nalgebra::Matrix3;
use thiserror::Error;

use super::battery::BatterySag;

/// `2ζ` of the motor model (NOTES §4).
pub const MOTOR_TWO_ZETA: f64 = 1.414;
/// `ω_n` of the motor model, rad/s (NOTES §4).
pub const MOTOR_NATURAL_FREQUENCY: f64 = 30.0;

/// A loss of effectiveness of one rotor from a given time on (eq. 4).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Fault {
    /// The rotor, 0-based (files and reports use 1-based numbers).
    pub rotor: usize,
    /// Fault factor `α ∈ [0, 1]`: `W_i = α ω_i²` (0 = rotor lost, 1 = healthy).
    pub alpha: f64,
    /// Time from which the fault acts, s.
    pub time: f64,
}

/// Why a motor bank could not be built.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum MotorError {
    /// A fault names a rotor the airframe does not have, or has `α ∉ [0, 1]` or a
    /// non-finite time.
    #[error("fault {index}: {message}")]
    BadFault {
        /// 1-based position of the fault in the list.
        index: usize,
        /// What was wrong.
        message: String,
    },
    /// Step, natural frequency or damping not finite and positive.
    #[error("motor model: {0}")]
    BadModel(String),
}

/// The rotors' speeds and rates, their limits, and the fault schedule.
#[derive(Debug, Clone)]
pub struct Motors {
    speed: Vec<f64>,
    rate: Vec<f64>,
    min_speed: Vec<f64>,
    max_speed: Vec<f64>,
    factors: Vec<f64>,
    faults: Vec<Fault>,
    phi: [[f64; 2]; 2],
    gamma: [f64; 2],
    battery: BatterySag,
}

/// The exact zero-order-hold transition `(Φ, Γ)` of one step `h` of the motor model:
/// the exponential of the augmented `[[F, G], [0, 0]] h`, `F = [[0, 1], [−ω_n², −2ζω_n]]`,
/// `G = [0, ω_n²]ᵀ`.
fn zoh(h: f64, two_zeta: f64, wn: f64) -> ([[f64; 2]; 2], [f64; 2]) {
    let aug = Matrix3::new(0.0, 1.0, 0.0, -wn * wn, -two_zeta * wn, wn * wn, 0.0, 0.0, 0.0) * h;
    let e = aug.exp();
    ([[e[(0, 0)], e[(0, 1)]], [e[(1, 0)], e[(1, 1)]]], [e[(0, 2)], e[(1, 2)]])
}

impl Motors {
    /// A bank of `min_speed.len()` motors with time step `h`, `2ζ` and `ω_n`, and the
    /// given faults (applied in time order; a later fault on the same rotor replaces the
    /// earlier factor). All speeds start at `min_speed`; see [`Motors::set_steady`].
    pub fn new(
        min_speed: Vec<f64>,
        max_speed: Vec<f64>,
        h: f64,
        two_zeta: f64,
        natural_frequency: f64,
        mut faults: Vec<Fault>,
    ) -> Result<Self, MotorError> {
        let n = min_speed.len();
        for (k, v) in [("step", h), ("2 zeta", two_zeta), ("natural frequency", natural_frequency)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(MotorError::BadModel(format!("{k} must be finite and > 0, got {v}")));
            }
        }
        for (index, f) in faults.iter().enumerate() {
            let bad = |message: String| MotorError::BadFault { index: index + 1, message };
            if f.rotor >= n {
                return Err(bad(format!("rotor {} does not exist (the airframe has {n})", f.rotor + 1)));
            }
            if !(0.0..=1.0).contains(&f.alpha) {
                return Err(bad(format!("alpha must be in [0, 1], got {}", f.alpha)));
            }
            if !f.time.is_finite() {
                return Err(bad(format!("time must be finite, got {}", f.time)));
            }
        }
        faults.sort_by(|a, b| a.time.total_cmp(&b.time));
        let (phi, gamma) = zoh(h, two_zeta, natural_frequency);
        Ok(Motors {
            speed: min_speed.clone(),
            rate: vec![0.0; n],
            max_speed,
            min_speed,
            factors: vec![1.0; n],
            faults,
            phi,
            gamma,
            battery: BatterySag::NONE,
        })
    }

    /// This bank with battery sag `battery` ([`super::battery`]; default none), or
    /// [`MotorError::BadModel`] when `sag` is not in `[0, 1)` or `over` not finite and `> 0`.
    pub fn with_battery(mut self, battery: BatterySag) -> Result<Self, MotorError> {
        if !(battery.sag.is_finite() && (0.0..1.0).contains(&battery.sag)) {
            return Err(MotorError::BadModel(format!("battery sag must be in [0, 1), got {}", battery.sag)));
        }
        if !(battery.over.is_finite() && battery.over > 0.0) {
            return Err(MotorError::BadModel(format!("battery sag time must be finite and > 0, got {}", battery.over)));
        }
        self.battery = battery;
        Ok(self)
    }

    /// Use the time step `h` (s, finite and `> 0`, else [`MotorError::BadModel`]) from the
    /// next [`Motors::step`] on, with `2ζ` and `ω_n` as given to [`Motors::new`]: for a
    /// replica stepped at a log's uneven steps.
    pub fn set_step(&mut self, h: f64, two_zeta: f64, natural_frequency: f64) -> Result<(), MotorError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(MotorError::BadModel(format!("step must be finite and > 0, got {h}")));
        }
        (self.phi, self.gamma) = zoh(h, two_zeta, natural_frequency);
        Ok(())
    }

    /// The battery sag.
    pub fn battery(&self) -> BatterySag {
        self.battery
    }

    /// Number of motors.
    pub fn len(&self) -> usize {
        self.speed.len()
    }

    /// True for a bank of no motors.
    pub fn is_empty(&self) -> bool {
        self.speed.is_empty()
    }

    /// Put every motor at rest at the (clamped) speed `speeds[i]`: the steady state of
    /// a constant command.
    pub fn set_steady(&mut self, speeds: &[f64]) {
        for (((s, r), target), (lo, hi)) in
            self.speed.iter_mut().zip(&mut self.rate).zip(speeds).zip(self.min_speed.iter().zip(&self.max_speed))
        {
            *s = target.clamp(*lo, *hi);
            *r = 0.0;
        }
    }

    /// Advance every motor by one step with the commanded speeds held (exact ZOH, then
    /// saturation), and update the fault factors to their values at time `t_end`. With
    /// battery sag the command and the limits are `v(t_end)` times theirs.
    pub fn step(&mut self, commanded_speed: &[f64], t_end: f64) {
        if self.battery.sag == 0.0 {
            self.advance(commanded_speed, 1.0);
        } else {
            let v = self.battery.speed_factor(t_end);
            self.advance(commanded_speed, v);
        }
        self.update_factors(t_end);
    }

    /// One exact-ZOH step of every motor towards `v ω_c`, saturated to `v [min, max]`
    /// (`v = 1`: the commands and limits as they are, bit for bit).
    #[inline(always)]
    fn advance(&mut self, commanded_speed: &[f64], v: f64) {
        let (p, g) = (&self.phi, &self.gamma);
        let limits = self.min_speed.iter().zip(&self.max_speed);
        for (((speed, rate), &u), (&lo, &hi)) in
            self.speed.iter_mut().zip(&mut self.rate).zip(commanded_speed).zip(limits)
        {
            let (u, lo, hi) = (v * u, v * lo, v * hi);
            let (s, r) = (*speed, *rate);
            let mut s1 = p[0][0] * s + p[0][1] * r + g[0] * u;
            let mut r1 = p[1][0] * s + p[1][1] * r + g[1] * u;
            if s1 > hi {
                s1 = hi;
                r1 = 0.0;
            } else if s1 < lo {
                s1 = lo;
                r1 = 0.0;
            }
            *speed = s1;
            *rate = r1;
        }
    }

    /// Set the fault factors to their values at time `t` (every fault with `time ≤ t`).
    pub fn update_factors(&mut self, t: f64) {
        self.factors.iter_mut().for_each(|a| *a = 1.0);
        for f in &self.faults {
            if f.time > t {
                break;
            }
            self.factors[f.rotor] = f.alpha;
        }
    }

    /// Rotor speeds `ω_i`, rad/s.
    pub fn speeds(&self) -> &[f64] {
        &self.speed
    }

    /// True fault factors `α_i` in force now.
    pub fn fault_factors(&self) -> &[f64] {
        &self.factors
    }

    /// The faults, in time order.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// The actuator effect `W_i = α_i ω_i²` (eq. 4 with the motor's actual speed) into `out`.
    pub fn effect(&self, out: &mut [f64]) {
        for ((o, s), a) in out.iter_mut().zip(&self.speed).zip(&self.factors) {
            *o = a * s * s;
        }
    }

    /// The discrete transition `(Φ, Γ)` of one step (for tests).
    pub fn discretisation(&self) -> ([[f64; 2]; 2], [f64; 2]) {
        (self.phi, self.gamma)
    }
}

/// The motor's step response at time `t` from rest at 0 to a unit command, in closed
/// form for an underdamped motor (`ζ < 1`): `1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t)`.
pub fn underdamped_step_response(two_zeta: f64, natural_frequency: f64, t: f64) -> f64 {
    let z = 0.5 * two_zeta;
    let wd = natural_frequency * (1.0 - z * z).sqrt();
    let decay = (-z * natural_frequency * t).exp();
    1.0 - decay * ((wd * t).cos() + z / (1.0 - z * z).sqrt() * (wd * t).sin())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bank(faults: Vec<Fault>) -> Motors {
        Motors::new(vec![0.0; 2], vec![625.0; 2], 1e-3, MOTOR_TWO_ZETA, MOTOR_NATURAL_FREQUENCY, faults).unwrap()
    }

    /// The discrete motor matches the closed-form step response of the continuous one.
    #[test]
    fn step_response_matches_the_transfer_function() {
        let mut m = bank(vec![]);
        for k in 1..=500 {
            m.step(&[100.0, 0.0], k as f64 * 1e-3);
            let t = k as f64 * 1e-3;
            let expected = 100.0 * underdamped_step_response(MOTOR_TWO_ZETA, MOTOR_NATURAL_FREQUENCY, t);
            assert!((m.speeds()[0] - expected).abs() < 1e-9, "t = {t}: {} vs {expected}", m.speeds()[0]);
        }
        // Settled: the DC gain is 1.
        for k in 501..=3000 {
            m.step(&[100.0, 0.0], k as f64 * 1e-3);
        }
        assert!((m.speeds()[0] - 100.0).abs() < 1e-6);
    }

    #[test]
    fn speeds_are_saturated() {
        let mut m = bank(vec![]);
        for k in 1..=3000 {
            m.step(&[2000.0, -50.0], k as f64 * 1e-3);
            assert!(m.speeds()[0] <= 625.0 && m.speeds()[1] >= 0.0);
        }
        assert_eq!(m.speeds(), &[625.0, 0.0]);
    }

    #[test]
    fn faults_switch_in_at_their_time_and_scale_the_effect() {
        let mut m = bank(vec![Fault { rotor: 1, alpha: 0.3, time: 1.0 }, Fault { rotor: 0, alpha: 0.5, time: 0.5 }]);
        m.set_steady(&[100.0, 200.0]);
        let mut w = [0.0; 2];
        m.update_factors(0.4);
        m.effect(&mut w);
        assert_eq!(w, [1e4, 4e4]);
        m.update_factors(0.5);
        m.effect(&mut w);
        assert_eq!(w, [0.5e4, 4e4]);
        m.update_factors(2.0);
        m.effect(&mut w);
        assert_eq!(w, [0.5e4, 0.3 * 4e4]);
    }

    #[test]
    fn bad_faults_are_refused() {
        let new = |f: Fault| Motors::new(vec![0.0; 2], vec![625.0; 2], 1e-3, 1.414, 30.0, vec![f]);
        assert!(matches!(new(Fault { rotor: 2, alpha: 0.3, time: 1.0 }), Err(MotorError::BadFault { index: 1, .. })));
        assert!(new(Fault { rotor: 0, alpha: 1.3, time: 1.0 }).is_err());
        assert!(new(Fault { rotor: 0, alpha: 0.3, time: f64::NAN }).is_err());
        assert!(Motors::new(vec![0.0], vec![1.0], 0.0, 1.414, 30.0, vec![]).is_err());
    }

    /// With sag the motor settles at `v(t)` times its command (and saturates at `v ω_max`):
    /// 8 % over 10 s, held 10 s at 250 rad/s, gives `√0.92 · 250`; without sag exactly 250.
    #[test]
    fn battery_sag_scales_the_reached_speed_and_the_limit_by_the_voltage_factor() {
        let sag = BatterySag { sag: 0.08, over: 10.0 };
        let mut m = bank(vec![]).with_battery(sag).unwrap();
        let mut plain = bank(vec![]);
        for k in 1..=20_000 {
            m.step(&[250.0, 2000.0], k as f64 * 1e-3);
            plain.step(&[250.0, 2000.0], k as f64 * 1e-3);
        }
        let v = 0.92f64.sqrt();
        assert!((m.speeds()[0] - v * 250.0).abs() < 1e-6, "{}", m.speeds()[0]);
        assert!((m.speeds()[1] - v * 625.0).abs() < 1e-9, "{}", m.speeds()[1]);
        assert!((plain.speeds()[0] - 250.0).abs() < 1e-9 && plain.speeds()[1] == 625.0);
        assert!(bank(vec![]).with_battery(BatterySag { sag: 1.0, over: 10.0 }).is_err());
        assert!(bank(vec![]).with_battery(BatterySag { sag: 0.1, over: 0.0 }).is_err());
    }
}
