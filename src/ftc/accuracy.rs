//! How well the identifier (§3.1, eqs. 10–11) running inside the FTC loop recovers the
//! wrench the plant is really driven with (the identifier's accuracy goal), on a scenario's own flight
//! (its noise, delays and mismatch).
//!
//! ## What is compared with what
//! - **Scale.** The identifier works on the controller's model; with the model = factor ×
//!   truth, eq. (6) read on the model gives `τ̂ → c_τ τ_true` with `c_τ` the inertia factor
//!   (`M̂ ω̇ = c_τ M ω̇`) and `T̂ → c_T T_true` with `c_T` the mass factor
//!   (`proofs/ftc_mismatch_consistency.md`; `c = 0.8` for the paper's uniform mismatch).
//!   So `χ̂` is compared with `c · χ_true`, and every ratio below is scale-free.
//! - **Instant.** At time `t` the identifier has seen `ω` and `R` from `t − d_ω` and `v` from
//!   `t − d_v` (0.02 s and 0.1 s in §4). The **aligned** figures compare `τ̂(t)` with
//!   `c_τ τ_true(t − d_ω)` and `T̂(t)` with `c_T T_true(t − d_v)` — the instants the loop
//!   itself lines up (`fault_loop`, "Timing alignment"); the **unaligned** ones compare with
//!   the true wrench at `t`.
//! - **Figures**, over the samples with `from ≤ t < to` (one per step):
//!   thrust error `100 · RMS(T̂ − c_T T) / mean(c_T T)` (% of the mean thrust) and torque
//!   ratio `RMS‖τ̂ − c_τ τ‖ / RMS‖c_τ τ‖` (error against the size of the torque itself).
//!
//! The true wrench is [`Simulation::true_wrench`](crate::simulation::runner::Simulation::true_wrench)
//! (`A_true W`, faults included), the same numbers `timeseries.csv` carries as
//! `tau_x_true … thrust_true`.

use thiserror::Error;

use super::fault_loop::{FaultTolerantLoop, FtcError, LoopSettings};
use crate::simulation::scenario::{Scenario, ScenarioError};
use crate::simulation::world::sensors::delay_steps;

/// Why the accuracy could not be measured.
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum AccuracyError {
    /// The loop could not be built for the scenario.
    #[error(transparent)]
    Loop(#[from] FtcError),
    /// The scenario could not be built.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// The simulation stopped.
    #[error(transparent)]
    Simulation(#[from] crate::simulation::runner::SimulationError),
    /// The window is empty, reversed or not finite.
    #[error("identification accuracy: window [{from}, {to}) s: expected 0 ≤ from < to, finite, within the flight")]
    Window {
        /// Start, s.
        from: f64,
        /// End, s.
        to: f64,
    },
    /// The loop stopped identifying (e.g. the vehicle diverged) inside the window.
    #[error("identification accuracy: the identifier stopped at {0}")]
    Stopped(String),
}

/// Thrust and torque figures of one comparison (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WrenchErrors {
    /// `RMS(T̂ − c_T T)`, N (model units).
    pub thrust_rms_error: f64,
    /// `100 · RMS(T̂ − c_T T) / mean(c_T T)`, %.
    pub thrust_error_percent: f64,
    /// `RMS‖τ̂ − c_τ τ‖`, N·m (model units).
    pub torque_rms_error: f64,
    /// `RMS‖τ̂ − c_τ τ‖ / RMS‖c_τ τ‖`.
    pub torque_error_ratio: f64,
}

/// The identifier's accuracy on a flight window (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IdentificationAccuracy {
    /// Samples compared (one per step).
    pub samples: usize,
    /// Scale of the torque, `c_τ` (the inertia mismatch factor).
    pub torque_scale: f64,
    /// Scale of the thrust, `c_T` (the mass mismatch factor).
    pub thrust_scale: f64,
    /// `mean(c_T T_true)` over the window, N.
    pub mean_thrust: f64,
    /// `RMS‖c_τ τ_true‖` over the window, N·m.
    pub rms_torque: f64,
    /// Against the true wrench at the instants the identifier sees (`t − d_ω`, `t − d_v`).
    pub aligned: WrenchErrors,
    /// Against the true wrench at `t`.
    pub unaligned: WrenchErrors,
    /// Against the aligned true wrench passed through the identifier's own first-order
    /// response (`LoopSettings::identifier_lag`, 0.24 s torque, 0.87 s thrust): what is left
    /// when the part of the truth faster than the identifier's bandwidth is taken out (a
    /// diagnostic, not the goal's figure).
    pub lagged: WrenchErrors,
}

/// Fly `scenario` with its FTC loop ([`FaultTolerantLoop::for_scenario`]) up to `to` and
/// measure the identifier's `χ̂` against the scaled true wrench over `[from, to)` (module
/// docs). The scenario's faults stay in (a window before the first fault measures the
/// healthy vehicle). Allocates one history of the flight (8 numbers a step) up front.
pub fn identification_accuracy(
    scenario: &Scenario,
    from: f64,
    to: f64,
) -> Result<IdentificationAccuracy, AccuracyError> {
    identification_accuracy_with(
        scenario,
        FaultTolerantLoop::scenario_settings(scenario, scenario.ftc.detector),
        from,
        to,
    )
}

/// [`identification_accuracy`] with explicit loop `settings` (e.g. another identifier
/// tuning in `settings.riccati`).
pub fn identification_accuracy_with(
    scenario: &Scenario,
    settings: LoopSettings,
    from: f64,
    to: f64,
) -> Result<IdentificationAccuracy, AccuracyError> {
    let h = scenario.step;
    if !(from.is_finite() && to.is_finite() && from >= 0.0 && from < to && to <= scenario.duration + h) {
        return Err(AccuracyError::Window { from, to });
    }
    let fl = FaultTolerantLoop::for_scenario_with(scenario, settings)?;
    let mut sim = scenario.build(fl)?;
    let steps = (to / h).round() as usize;
    // Per step k (time k h): the true wrench at k h and the estimate after the loop's
    // update at k h.
    let mut truth: Vec<[f64; 4]> = Vec::with_capacity(steps);
    let mut estimate: Vec<[f64; 4]> = Vec::with_capacity(steps);
    for _ in 0..steps {
        truth.push(sim.true_wrench());
        sim.step()?;
        if let Some(f) = sim.fault_tolerance().failure() {
            return Err(AccuracyError::Stopped(f.to_string()));
        }
        estimate.push(*sim.fault_tolerance().identifier().wrench());
    }
    let first = (from / h).round() as usize;
    let (c_tau, c_thrust) = (scenario.mismatch.inertia, scenario.mismatch.mass);
    let d_omega = delay_steps(scenario.delays.angular_velocity, h);
    let d_v = delay_steps(scenario.delays.velocity, h);
    let (mut sum_thrust, mut sum_torque_sq) = (0.0, 0.0);
    let mut aligned = ErrorSums::default();
    let mut unaligned = ErrorSums::default();
    let mut lagged = ErrorSums::default();
    let (lag_tau, lag_thrust) = sim.fault_tolerance().settings().identifier_lag;
    let gain = |lag: f64| if lag > 0.0 { (h / lag).min(1.0) } else { 1.0 };
    let (g_tau, g_thrust) = (gain(lag_tau), gain(lag_thrust));
    // The low-passed aligned truth, run from the first sample (settled by `from`).
    let mut slow = [truth[0][0], truth[0][1], truth[0][2], truth[0][3]];
    for k in 0..first.min(steps) {
        low_pass(&mut slow, &truth[k.saturating_sub(d_omega)], &truth[k.saturating_sub(d_v)], g_tau, g_thrust);
    }
    for k in first..steps {
        let now = &truth[k];
        let at = |d: usize| &truth[k.saturating_sub(d)];
        let e = &estimate[k];
        sum_thrust += c_thrust * now[3];
        sum_torque_sq += (0..3).map(|i| (c_tau * now[i]).powi(2)).sum::<f64>();
        aligned.add(e, at(d_omega), at(d_v), c_tau, c_thrust);
        unaligned.add(e, now, now, c_tau, c_thrust);
        low_pass(&mut slow, at(d_omega), at(d_v), g_tau, g_thrust);
        lagged.add(e, &slow, &slow, c_tau, c_thrust);
    }
    let samples = steps.saturating_sub(first);
    if samples == 0 {
        return Err(AccuracyError::Window { from, to });
    }
    let n = samples as f64;
    let mean_thrust = sum_thrust / n;
    let rms_torque = (sum_torque_sq / n).sqrt();
    Ok(IdentificationAccuracy {
        samples,
        torque_scale: c_tau,
        thrust_scale: c_thrust,
        mean_thrust,
        rms_torque,
        aligned: aligned.finish(n, mean_thrust, rms_torque),
        unaligned: unaligned.finish(n, mean_thrust, rms_torque),
        lagged: lagged.finish(n, mean_thrust, rms_torque),
    })
}

/// One step of the first-order responses: torque towards `torque_at`, thrust towards `thrust_at`.
fn low_pass(state: &mut [f64; 4], torque_at: &[f64; 4], thrust_at: &[f64; 4], g_tau: f64, g_thrust: f64) {
    for i in 0..3 {
        state[i] += g_tau * (torque_at[i] - state[i]);
    }
    state[3] += g_thrust * (thrust_at[3] - state[3]);
}

#[derive(Default)]
struct ErrorSums {
    thrust_sq: f64,
    torque_sq: f64,
}

impl ErrorSums {
    fn add(&mut self, estimate: &[f64; 4], torque_at: &[f64; 4], thrust_at: &[f64; 4], c_tau: f64, c_thrust: f64) {
        self.thrust_sq += (estimate[3] - c_thrust * thrust_at[3]).powi(2);
        self.torque_sq += (0..3).map(|i| (estimate[i] - c_tau * torque_at[i]).powi(2)).sum::<f64>();
    }

    fn finish(&self, n: f64, mean_thrust: f64, rms_torque: f64) -> WrenchErrors {
        let thrust_rms_error = (self.thrust_sq / n).sqrt();
        let torque_rms_error = (self.torque_sq / n).sqrt();
        WrenchErrors {
            thrust_rms_error,
            thrust_error_percent: 100.0 * thrust_rms_error / mean_thrust,
            torque_rms_error,
            torque_error_ratio: torque_rms_error / rms_torque,
        }
    }
}
