//! The closed loop, one fixed step at a time (Figure 1 of the paper):
//!
//! ```text
//! true state ─► sensors (noise, delay) ─► [fault tolerance hook] ─► controller ─► motors ─► plant (1)
//!                                               │ new allocation Â          ▲
//!                                               └───────────────────────────┘
//! ```
//!
//! Per step `k` (time `t = k h`): the reference is sampled at `t`; the sensors read the
//! true state at `t`; the [`FaultTolerance`] hook sees that measurement and the
//! commanded effect after saturation of the previous step (the one that drove the
//! motors up to `t`) and may install a new allocation; the controller computes the
//! commanded speeds; the motors advance to `t + h` (fault factors at `t + h`); the
//! plant advances to `t + h` with the true wrench `A_true W` interpolated between the
//! step's ends. [`Simulation::step`] does no heap allocation.

use nalgebra::Vector3;
use thiserror::Error;

use super::flight::controller::Controller;
use super::flight::trajectory::ReferencePoint;
use super::world::aero::{aero_wrench, AeroCoefficients};
use super::world::motors::Motors;
use super::world::plant::{rkmk4_step, Disturbance, State, Wrench};
use super::world::sensors::{Measurement, Sensors};
use super::world::wind::Wind;
use crate::allocation::reduced::{AttitudeMode, ReducedError};
use crate::allocation::{AllocationError, AllocationMatrix};
use crate::identification::RigidBodyModel;

/// Position error (m) beyond which a run counts as diverged and stops.
pub const DIVERGENCE_POSITION_ERROR_M: f64 = 50.0;

/// A reference trajectory the controller can track.
pub trait Reference {
    /// The target at time `t` (s).
    fn target(&self, t: f64) -> ReferencePoint;
}

/// A fixed hover point (position and yaw).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HoverAt(pub ReferencePoint);

impl Reference for HoverAt {
    fn target(&self, _t: f64) -> ReferencePoint {
        self.0
    }
}

/// What a [`FaultTolerance`] hook may hand the controller: a new allocation `Â`
/// (e.g. `A Λ̂` of eq. 34, built from [`Controller::nominal_allocation`]).
#[derive(Debug, Clone, PartialEq)]
pub struct AllocationUpdate {
    /// The allocation the controller must use from now on (4 × n).
    pub allocation: AllocationMatrix,
    /// The attitude law to use with it ([`crate::allocation::reduced::attitude_mode`]:
    /// full, or reduced when the allocation cannot hold yaw with margin).
    pub mode: AttitudeMode,
}

impl AllocationUpdate {
    /// An update that keeps the full attitude law.
    pub fn full(allocation: AllocationMatrix) -> Self {
        AllocationUpdate { allocation, mode: AttitudeMode::Full }
    }
}

/// The fault-tolerance loop of Figure 1 (identifier → decision → isolator →
/// reconstruction), as the runner sees it. Called once per step, after the sensors
/// and before the controller.
pub trait FaultTolerance {
    /// One update at time `t` with the delayed, noisy `measured` state and the
    /// commanded effect `W̄` after saturation that drove the motors over the last
    /// step. Return `Some` to install a new allocation (its pseudo-inverse is then
    /// computed once, not per step).
    fn update(&mut self, t: f64, measured: &Measurement, commanded_effect: &[f64]) -> Option<AllocationUpdate>;

    /// The identified wrench `[τx, τy, τz, T]` (for the logs), if any.
    fn identified_wrench(&self) -> Option<[f64; 4]> {
        None
    }

    /// The current estimates `α̂_i` (for the logs), if any.
    fn fault_factors(&self) -> Option<&[f64]> {
        None
    }

    /// The rotor declared faulty (0-based), if any.
    fn isolated_rotor(&self) -> Option<usize> {
        None
    }

    /// The rotor declared together with [`FaultTolerance::isolated_rotor`] when their
    /// columns are parallel (a pair declared as one), if any.
    fn isolated_partner(&self) -> Option<usize> {
        None
    }

    /// When a fault was first declared, s.
    fn detection_time(&self) -> Option<f64> {
        None
    }
}

/// The baseline alone (`--no-ftc`): never changes the allocation.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoFaultTolerance;

impl FaultTolerance for NoFaultTolerance {
    fn update(&mut self, _t: f64, _m: &Measurement, _w: &[f64]) -> Option<AllocationUpdate> {
        None
    }
}

/// Why the simulation could not go on.
#[derive(Debug, Error, Clone, PartialEq)]
#[non_exhaustive]
pub enum SimulationError {
    /// The fault-tolerance hook handed over an allocation that cannot be used.
    #[error("t = {time} s: the new allocation was refused: {source}")]
    BadAllocation {
        /// When.
        time: f64,
        /// Why.
        source: AllocationError,
    },
    /// The hook asked for the reduced attitude with an allocation that has no 3-row inverse.
    #[error("t = {time} s: the reduced-attitude allocation was refused: {source}")]
    BadReducedAllocation {
        /// When.
        time: f64,
        /// Why.
        source: ReducedError,
    },
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RunOutcome {
    /// Ran for the whole duration.
    Completed,
    /// Stopped at `time` (s): position error above [`DIVERGENCE_POSITION_ERROR_M`] or a
    /// non-finite state.
    Diverged {
        /// When the run stopped, s.
        time: f64,
    },
}

/// What a [`Simulation`] is made of (named, for [`Simulation::new`]).
#[derive(Debug, Clone)]
pub struct SimulationParts<R: Reference, F: FaultTolerance> {
    /// The true rigid body (mass, inertia).
    pub body: RigidBodyModel,
    /// The plant's `A_true` (true coefficients); the controller carries its own
    /// (mismatched) model.
    pub true_allocation: AllocationMatrix,
    /// The motor bank (with the injected faults).
    pub motors: Motors,
    /// The sensors.
    pub sensors: Sensors,
    /// The controller.
    pub controller: Controller,
    /// The reference.
    pub reference: R,
    /// The fault-tolerance hook.
    pub ftc: F,
    /// Constant disturbance.
    pub disturbance: Disturbance,
    /// Fixed step `h`, s.
    pub step: f64,
    /// Initial true state.
    pub initial: State,
    /// The wind at the vehicle (it acts through [`SimulationParts::aero`] only).
    pub wind: Wind,
    /// The aerodynamics, with the rotor positions about the true centre of mass (`None`: off).
    pub aero: Option<Aerodynamics>,
}

/// The aerodynamic model of a run ([`super::world::aero`]): its coefficients and the true rotor
/// positions (body, about the true centre of mass).
#[derive(Debug, Clone, PartialEq)]
pub struct Aerodynamics {
    /// The coefficients.
    pub coefficients: AeroCoefficients,
    /// Each rotor's position before the hub height, m (body FRD).
    pub positions: Vec<Vector3<f64>>,
}

/// The whole closed loop: true plant, motors, sensors, controller, reference and the
/// fault-tolerance hook.
#[derive(Debug, Clone)]
pub struct Simulation<R: Reference, F: FaultTolerance> {
    body: RigidBodyModel,
    true_columns: Vec<[f64; 4]>,
    motors: Motors,
    sensors: Sensors,
    controller: Controller,
    reference: R,
    ftc: F,
    disturbance: Disturbance,
    h: f64,
    steps: u64,
    state: State,
    wrench_start: Wrench,
    effect: Vec<f64>,
    measurement: Measurement,
    target: ReferencePoint,
    position_error: f64,
    rotor_angle: f64,
    wind: Wind,
    aero: Option<Aerodynamics>,
    aero_wrench: (Vector3<f64>, Vector3<f64>),
}

impl<R: Reference, F: FaultTolerance> Simulation<R, F> {
    /// Assemble a loop from its [`SimulationParts`]. The motors start at rest at the
    /// speeds the controller commands for a noise-free reading of `initial`, so a
    /// vehicle that starts on its reference starts in equilibrium.
    pub fn new(parts: SimulationParts<R, F>) -> Self {
        let SimulationParts {
            body,
            true_allocation,
            mut motors,
            sensors,
            mut controller,
            reference,
            ftc,
            disturbance,
            step: h,
            initial,
            wind,
            aero,
        } = parts;
        let n = true_allocation.rotor_count();
        let true_columns: Vec<[f64; 4]> = (0..n).map(|i| true_allocation.column(i)).collect();
        let target = reference.target(0.0);
        let clean = Measurement {
            time: 0.0,
            angular_velocity: initial.angular_velocity,
            attitude: initial.attitude,
            velocity: initial.velocity,
            position: initial.position,
            specific_force: Vector3::new(0.0, 0.0, -crate::geometry::GRAVITY),
        };
        controller.compute(&clean, &target);
        motors.set_steady(controller.commanded_speed());
        motors.update_factors(0.0);
        let mut effect = vec![0.0; n];
        motors.effect(&mut effect);
        let wrench_start = Wrench::from_array(wrench_of(&true_columns, &effect));
        Simulation {
            body,
            true_columns,
            motors,
            sensors,
            controller,
            reference,
            ftc,
            disturbance,
            h,
            steps: 0,
            state: initial,
            wrench_start,
            effect,
            measurement: clean,
            target,
            position_error: 0.0,
            rotor_angle: 0.0,
            wind,
            aero,
            aero_wrench: (Vector3::zeros(), Vector3::zeros()),
        }
    }

    /// One closed-loop step from `t = k h` to `(k + 1) h` (module docs). Allocation-free.
    pub fn step(&mut self) -> Result<(), SimulationError> {
        let t = self.time();
        self.wind.sample(t);
        self.update_aero();
        self.target = self.reference.target(t);
        self.position_error = (self.state.position - self.target.position).norm();
        let specific_force = self.specific_force();
        self.measurement = self.sensors.measure(t, &self.state, &specific_force, self.rotor_angle);
        if let Some(update) = self.ftc.update(t, &self.measurement, self.controller.commanded_effect()) {
            self.controller
                .set_allocation(update.allocation)
                .map_err(|source| SimulationError::BadAllocation { time: t, source })?;
            if update.mode != AttitudeMode::Full {
                self.controller
                    .set_mode(update.mode)
                    .map_err(|source| SimulationError::BadReducedAllocation { time: t, source })?;
            }
        }
        self.controller.compute(&self.measurement, &self.target);
        let t_end = (self.steps + 1) as f64 * self.h;
        self.motors.step(self.controller.commanded_speed(), t_end);
        self.motors.effect(&mut self.effect);
        let wrench_end = Wrench::from_array(wrench_of(&self.true_columns, &self.effect));
        self.state = match self.aero {
            None => rkmk4_step(&self.body, &self.state, &self.wrench_start, &wrench_end, &self.disturbance, self.h),
            Some(_) => {
                // The aerodynamic wrench of the step's start, held over the step like the
                // disturbance (it enters eq. 1 as −F_Δ in the world, −τ_Δ in the body).
                let (f, m) = &self.aero_wrench;
                let d = Disturbance {
                    force: self.disturbance.force - self.state.attitude * f,
                    torque: self.disturbance.torque - m,
                };
                rkmk4_step(&self.body, &self.state, &self.wrench_start, &wrench_end, &d, self.h)
            }
        };
        self.wrench_start = wrench_end;
        self.steps += 1;
        self.advance_rotor_angle();
        Ok(())
    }

    /// The true specific force at the centre of mass now, body frame (m/s²): what an ideal
    /// accelerometer reads, `f = Rᵀ(v̇ − g e₃) = −(T/m) e₃ − Rᵀ F_Δ / m + F_aero / m` (eq. 1
    /// with the aerodynamic force).
    pub fn specific_force(&self) -> Vector3<f64> {
        let m = self.body.mass();
        let r = &self.state.attitude;
        let f = Vector3::new(0.0, 0.0, -self.wrench_start.thrust / m) - r.transpose() * self.disturbance.force / m;
        match self.aero {
            None => f,
            Some(_) => f + self.aero_wrench.0 / m,
        }
    }

    /// The aerodynamic force and moment of the current step (body; zero without `[aero]`).
    pub fn aerodynamic_wrench(&self) -> (Vector3<f64>, Vector3<f64>) {
        self.aero_wrench
    }

    /// The true wind at the vehicle now (world, m/s).
    pub fn wind(&self) -> Vector3<f64> {
        self.wind.now()
    }

    fn update_aero(&mut self) {
        if let Some(a) = &self.aero {
            let x = &self.state;
            let airspeed = x.attitude.transpose() * (x.velocity - self.wind.now());
            self.aero_wrench =
                aero_wrench(&a.coefficients, &airspeed, &x.angular_velocity, &a.positions, self.motors.speeds());
        }
    }

    /// The mean rotor's angle `θ` (rad, in `[0, 2π)`), advanced by the mean speed over each step.
    pub fn rotor_angle(&self) -> f64 {
        self.rotor_angle
    }

    fn advance_rotor_angle(&mut self) {
        let speeds = self.motors.speeds();
        let mean = speeds.iter().sum::<f64>() / speeds.len().max(1) as f64;
        self.rotor_angle = (self.rotor_angle + mean * self.h).rem_euclid(std::f64::consts::TAU);
    }

    /// Simulated time now, s.
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.h
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// The step `h`, s.
    pub fn step_size(&self) -> f64 {
        self.h
    }

    /// The true state now.
    pub fn state(&self) -> &State {
        &self.state
    }

    /// The reference at the start of the last step (`t − h`).
    pub fn target(&self) -> &ReferencePoint {
        &self.target
    }

    /// The measurement used in the last step.
    pub fn measurement(&self) -> &Measurement {
        &self.measurement
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The motors (actual speeds, true fault factors).
    pub fn motors(&self) -> &Motors {
        &self.motors
    }

    /// The fault-tolerance hook.
    pub fn fault_tolerance(&self) -> &F {
        &self.ftc
    }

    /// The fault-tolerance hook, mutably (e.g. to configure it between steps).
    pub fn fault_tolerance_mut(&mut self) -> &mut F {
        &mut self.ftc
    }

    /// Consume the simulation and return its hook (with whatever it learnt).
    pub fn into_fault_tolerance(self) -> F {
        self.ftc
    }

    /// The reference.
    pub fn reference(&self) -> &R {
        &self.reference
    }

    /// The true actuator effect `W = Λ ω²` now.
    pub fn effect(&self) -> &[f64] {
        &self.effect
    }

    /// The true wrench `[τx, τy, τz, T] = A_true W` now (eq. 3 with the plant's true
    /// coefficients and the true effect `W = Λ ω²`, faults included): the wrench the plant
    /// was driven with at the end of the last step.
    pub fn true_wrench(&self) -> [f64; 4] {
        let w = &self.wrench_start;
        [w.torque.x, w.torque.y, w.torque.z, w.thrust]
    }

    /// `|p − p_d|` at the start of the last step (true position against the reference), m.
    pub fn position_error(&self) -> f64 {
        self.position_error
    }

    /// `Some(RunOutcome::Diverged)` if the state is not finite or the position error at the
    /// start of the last step is above [`DIVERGENCE_POSITION_ERROR_M`].
    pub fn divergence(&self) -> Option<RunOutcome> {
        let e = self.position_error;
        if !self.state.is_finite() || e.is_nan() || e > DIVERGENCE_POSITION_ERROR_M {
            Some(RunOutcome::Diverged { time: self.time() })
        } else {
            None
        }
    }
}

/// `A W` from the columns of `A`.
fn wrench_of(columns: &[[f64; 4]], w: &[f64]) -> [f64; 4] {
    let mut out = [0.0; 4];
    for (c, wi) in columns.iter().zip(w) {
        for r in 0..4 {
            out[r] += c[r] * wi;
        }
    }
    out
}
