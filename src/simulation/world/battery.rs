//! Battery sag (`[battery]`): the slow loss of rotor thrust and torque at a given command
//! as the battery discharges. Truth only: the flight computer is not told.
//!
//! ## The law
//! The battery voltage falls linearly over the flight, `V(t) = V₀ (1 − δ τ)`,
//! `τ = min(t / T, 1)`, and stays at its last value after `T` (`over`). The speed a
//! brushless motor reaches at a given command (duty cycle) is proportional to the supply
//! voltage (`ω ≈ K_v d V`, the motor-constant relation with the resistive drop neglected),
//! so a flight computer that commands `ω_c` as if at `V₀` gets
//!
//! ```math
//! \omega_{\text{true}} = v(t)\,\omega_c, \qquad v(t) = 1 - \delta \min(t/T, 1),
//! ```
//!
//! and the rotor's thrust `k_t ω²` and drag torque `k_d ω²` both fall by the same
//! factor `b(t) = v(t)²`; so does its top thrust (`v ω_max`). `sag` is the fraction of
//! thrust lost at `T`: `b(T) = 1 − sag`, `δ = 1 − √(1 − sag)`. Sources: the linear voltage
//! drop is the nominal zone of a lithium cell's constant-current discharge curve
//! (Tremblay & Dessaint, *Experimental validation of a battery dynamic model for EV
//! applications*, World Electric Vehicle Journal 3, 2009: between the exponential zone of a
//! full cell and the knee of an empty one the voltage is close to linear in the charge
//! drawn, which a hover draws at a nearly constant rate); `ω ∝ V` is the motor constant
//! `K_v` (rad/s per volt). The realistic preset loses 8 % of its thrust over 20 min
//! (`v` from 1 to 0.959).
//!
//! At hover the true thrust must stay `m g`, so the true speeds stay and the commands
//! rise: `ω_c(t) = ω_c(0) / v(t) = ω_c(0) / √b(t)` (`proofs/world_battery_sag.md`).

/// Battery sag: the fraction of thrust lost and over how long (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BatterySag {
    /// Fraction of the thrust (and drag torque) lost at `over`, in `[0, 1)`.
    pub sag: f64,
    /// The time over which it is lost, s (after it, the loss stays at `sag`).
    pub over: f64,
}

impl BatterySag {
    /// No sag (the paper's world): `v(t) = 1` exactly.
    pub const NONE: BatterySag = BatterySag { sag: 0.0, over: 1200.0 };
    /// The realistic preset's: 8 % of the thrust over 20 min.
    pub const REALISTIC: BatterySag = BatterySag { sag: 0.08, over: 1200.0 };

    /// The voltage (speed) factor `v(t) = 1 − δ min(t/T, 1)`, `δ = 1 − √(1 − sag)`
    /// (`t < 0` counts as 0). Exactly 1 without sag.
    pub fn speed_factor(&self, t: f64) -> f64 {
        if self.sag == 0.0 {
            return 1.0;
        }
        let delta = 1.0 - (1.0 - self.sag).sqrt();
        1.0 - delta * (t / self.over).clamp(0.0, 1.0)
    }

    /// The thrust and drag-torque factor `b(t) = v(t)²`: `1 − sag` at `over` and after.
    pub fn thrust_factor(&self, t: f64) -> f64 {
        let v = self.speed_factor(t);
        v * v
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The law at a few times, by hand: 8 % over 1200 s is `δ = 1 − √0.92 = 0.040834…`;
    /// half way `v = 1 − δ/2`, `b = v²`; at and after 1200 s, `b = 0.92`.
    #[test]
    fn the_thrust_factor_falls_to_one_minus_sag_over_the_time_and_stays() {
        let s = BatterySag::REALISTIC;
        let delta = 0.040_833_695_337_456_07; // 1 − √0.92 (Python, math.sqrt)
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-12;
        assert!(close(s.thrust_factor(0.0), 1.0));
        assert!(close(s.speed_factor(600.0), 1.0 - delta / 2.0), "{}", s.speed_factor(600.0));
        assert!(close(s.thrust_factor(600.0), (1.0 - delta / 2.0) * (1.0 - delta / 2.0)));
        assert!(close(s.thrust_factor(300.0), (1.0 - delta / 4.0).powi(2)));
        assert!(close(s.thrust_factor(1200.0), 0.92), "{}", s.thrust_factor(1200.0));
        assert!(close(s.thrust_factor(5000.0), 0.92));
        assert!(close(s.thrust_factor(-1.0), 1.0));
        // Monotone in between.
        let b: Vec<f64> = (0..=12).map(|k| s.thrust_factor(100.0 * k as f64)).collect();
        assert!(b.windows(2).all(|w| w[1] < w[0]), "{b:?}");
        assert_eq!(BatterySag::NONE.speed_factor(700.0), 1.0);
    }
}
