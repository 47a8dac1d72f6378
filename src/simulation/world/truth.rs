//! The simulated world, in two halves kept apart by type:
//!
//! - [`Truth`]: what the plant *is* — the true airframe (each rotor's own `k_t`, `k_d`,
//!   the rotors' positions about the true centre of mass), the true motor model, the
//!   true sensor noise and delays. Only [`Scenario::build`](super::scenario::Scenario::build)
//!   reads it, to make the plant, motors and sensors.
//! - [`Belief`]: what the flight computer is *told* — the model airframe
//!   (`factor × nominal`), the told delays, motor model and sensor noise. The controller,
//!   the allocation, the identifier and the fault decision are built from it only
//!   ([`FaultTolerantLoop::new`](crate::ftc::FaultTolerantLoop::new) takes a `&Belief`).
//!
//! Neither converts into the other, and a `Truth` cannot be made outside this crate: a
//! scenario makes both from its nominal values and its `[mismatch]` table
//! ([`Scenario::truth`](super::scenario::Scenario::truth),
//! [`Scenario::belief`](super::scenario::Scenario::belief)). A `Truth` handed to the
//! loop does not compile:
//!
//! ```compile_fail
//! use rotor_ftc::ftc::{FaultTolerantLoop, LoopSettings};
//! use rotor_ftc::simulation::scenario::Scenario;
//! let s = Scenario::load("paper-case1").unwrap();
//! let truth = s.truth();
//! let _ = FaultTolerantLoop::new(&truth, LoopSettings::tuned(5.0));
//! ```
//!
//! ## The mismatch (`[mismatch]`)
//! With the nominal airframe `N` (the airframe file) and the nominal sensors and motor
//! (the `[noise]`, `[delays]`, `[motor]` tables):
//!
//! | key | the belief | the truth |
//! |---|---|---|
//! | `mass`, `inertia`, `thrust_coefficient`, `torque_coefficient` (or `factor`) | factor × N | N |
//! | `rotor_spread` = σ | N | rotor i: `k_t,i = k_t (1 + σ ε_i)`, `k_d,i = k_d (1 + σ η_i)` |
//! | `com_offset` = σ (m) | rotors at `r_i` about the CoM | CoM at `c ~ N(0, σ² I)`: rotors at `r_i − c` |
//! | `motor_bandwidth` = b | `ω_n,model = b ω_n` | `ω_n` |
//! | `gyro_delay` = δ (s) | `d_ω + δ` | `d_ω` |
//! | `gyro_noise` = g | `σ_ω,model = g σ_ω` | `σ_ω` |
//!
//! `ε_i, η_i ~ N(0, 1)` clipped to `[−3, 3]` (so a factor stays ≥ `1 − 3 σ_max` = 0.1
//! with the limit `rotor_spread ≤ 0.3`), and `c`, are drawn from their own seeded stream
//! ([`world_rng`] of the scenario's seed): the same seed gives the same vehicle, and the
//! sensor-noise stream of §4 is not touched, so a scenario without spread flies as before
//! to the bit. The inertia about the displaced centre of mass is kept (a 3 mm offset on
//! the 6 kg hexarotor changes it by `m |c|² ≈ 5·10⁻⁵` kg·m², 0.02 %).

use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use rand_distr::StandardNormal;

use super::aero::AeroCoefficients;
use super::battery::BatterySag;
use super::plant::Disturbance;
use super::scenario::Mismatch;
use super::sensors::{Delays, InertialErrors, NoiseLevels};
use super::wind::WindSettings;
use crate::airframe::Airframe;

/// Independent random streams of one run, all derived from its seed; §4's sensor noise
/// keeps `StdRng::seed_from_u64(seed)` itself.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stream {
    /// The vehicle's manufacturing draws (rotor spread, centre of mass).
    Vehicle = 1,
    /// Wind turbulence and gusts.
    Wind = 2,
    /// The inertial sensors' errors beyond §4 (biases, accelerometer noise, vibration phases).
    Inertial = 3,
}

/// The generator of `stream` for the run seeded with `seed`: `StdRng` (ChaCha12) seeded
/// with `seed ⊕ (stream × 0x9E37_79B9_7F4A_7C15)` (the golden-ratio constant spreads the
/// stream number over the 64 bits), so streams of the same seed and the same stream of
/// neighbouring seeds do not coincide.
pub fn world_rng(seed: u64, stream: Stream) -> StdRng {
    StdRng::seed_from_u64(seed ^ (stream as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15))
}

/// A standard normal draw clipped to `[−3, 3]`.
fn clipped_normal(rng: &mut StdRng) -> f64 {
    let e: f64 = rng.sample(StandardNormal);
    e.clamp(-3.0, 3.0)
}

/// The motor model `ω_n² / (s² + 2ζ ω_n s + ω_n²)`.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct MotorModel {
    /// `2ζ`.
    pub two_zeta: f64,
    /// `ω_n`, rad/s.
    pub natural_frequency: f64,
}

/// The vehicle's manufacturing draws of one seed (`[mismatch] rotor_spread`, `com_offset`).
#[derive(Debug, Clone, PartialEq)]
pub struct VehicleDraws {
    /// `1 + σ ε_i` per rotor: the true `k_t,i / k_t`.
    pub thrust_factors: Vec<f64>,
    /// `1 + σ η_i` per rotor: the true `k_d,i / k_d`.
    pub torque_factors: Vec<f64>,
    /// The true centre of mass `c` in the body frame (FRD), m.
    pub com_offset: Vector3<f64>,
}

impl VehicleDraws {
    /// Draw for `rotors` rotors: per rotor `ε_i` then `η_i`, then `c` (x, y, z), from
    /// [`Stream::Vehicle`] of `seed`. A σ of zero gives exact ones and zeros.
    pub fn draw(seed: u64, rotors: usize, rotor_spread: f64, com_offset: f64) -> Self {
        let mut rng = world_rng(seed, Stream::Vehicle);
        let mut thrust_factors = Vec::with_capacity(rotors);
        let mut torque_factors = Vec::with_capacity(rotors);
        for _ in 0..rotors {
            let (e, h) = (clipped_normal(&mut rng), clipped_normal(&mut rng));
            thrust_factors.push(if rotor_spread == 0.0 { 1.0 } else { 1.0 + rotor_spread * e });
            torque_factors.push(if rotor_spread == 0.0 { 1.0 } else { 1.0 + rotor_spread * h });
        }
        let c: [f64; 3] = std::array::from_fn(|_| rng.sample::<f64, _>(StandardNormal) * com_offset);
        VehicleDraws { thrust_factors, torque_factors, com_offset: Vector3::from(c) }
    }

    /// True when the draws change nothing (all factors 1, offset 0).
    pub fn is_identity(&self) -> bool {
        self.thrust_factors.iter().chain(&self.torque_factors).all(|&f| f == 1.0) && self.com_offset == Vector3::zeros()
    }

    /// The true airframe: `nominal` with each rotor's coefficients scaled by its factors
    /// and its hub moved to `r_i − c`; `nominal` itself (a clone) when the draws change
    /// nothing, so the paper's world is unchanged to the bit.
    pub fn apply(&self, nominal: &Airframe) -> Airframe {
        if self.is_identity() {
            return nominal.clone();
        }
        let rotors = nominal.rotors().iter().enumerate().map(|(i, r)| {
            let mut r = r.clone();
            r.thrust_coefficient *= self.thrust_factors[i];
            r.torque_coefficient *= self.torque_factors[i];
            r.position -= self.com_offset;
            r
        });
        nominal.with_rotors(rotors.collect())
    }
}

/// What the plant is (module docs). Made only by a scenario.
#[derive(Debug, Clone, PartialEq)]
pub struct Truth {
    pub(crate) airframe: Airframe,
    pub(crate) draws: VehicleDraws,
    pub(crate) motor: MotorModel,
    pub(crate) noise: NoiseLevels,
    pub(crate) delays: Delays,
    pub(crate) inertial: InertialErrors,
    pub(crate) disturbance: Disturbance,
    pub(crate) wind: WindSettings,
    pub(crate) aero: Option<AeroCoefficients>,
    pub(crate) battery: BatterySag,
}

impl Truth {
    /// The true airframe (per-rotor coefficients, hubs about the true centre of mass).
    pub fn airframe(&self) -> &Airframe {
        &self.airframe
    }
    /// The manufacturing draws that made it from the nominal airframe.
    pub fn draws(&self) -> &VehicleDraws {
        &self.draws
    }
    /// The true motor model.
    pub fn motor(&self) -> MotorModel {
        self.motor
    }
    /// The true sensor noise of §4's channels.
    pub fn noise(&self) -> NoiseLevels {
        self.noise
    }
    /// The true sensor delays.
    pub fn delays(&self) -> Delays {
        self.delays
    }
    /// The true inertial-sensor errors (`[sensors]`).
    pub fn inertial(&self) -> InertialErrors {
        self.inertial
    }
    /// The constant disturbance.
    pub fn disturbance(&self) -> Disturbance {
        self.disturbance
    }
    /// The wind.
    pub fn wind(&self) -> WindSettings {
        self.wind
    }
    /// The aerodynamic coefficients (`None`: off).
    pub fn aero(&self) -> Option<AeroCoefficients> {
        self.aero
    }
    /// The battery sag (the flight computer is not told).
    pub fn battery(&self) -> BatterySag {
        self.battery
    }
}

/// What the flight computer is told about its sensors beyond the timing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToldSensors {
    /// Gyro noise σ, rad/s.
    pub gyro_noise: f64,
    /// Accelerometer noise σ, m/s².
    pub accelerometer_noise: f64,
    /// Accelerometer delay, s.
    pub accelerometer_delay: f64,
}

/// What the flight computer is told (module docs): the only input of the controller and
/// the fault-tolerant loop.
#[derive(Debug, Clone, PartialEq)]
pub struct Belief {
    model: Airframe,
    timing: Timing,
    sensors: ToldSensors,
}

impl Belief {
    /// A belief from its parts: the model airframe, the told timing (step, delays, motor
    /// model) and the told sensors. A scenario makes its own with
    /// [`Scenario::belief`](super::scenario::Scenario::belief); this is for a flight
    /// computer without a simulated truth (a flight log, a test of the loop alone).
    pub fn new(model: Airframe, timing: Timing, sensors: ToldSensors) -> Self {
        Belief { model, timing, sensors }
    }
    /// The model airframe (mass, inertia, allocation the controller uses).
    pub fn model(&self) -> &Airframe {
        &self.model
    }
    /// The told step, delays and motor model.
    pub fn timing(&self) -> Timing {
        self.timing
    }
    /// The told sensor noise and accelerometer delay.
    pub fn sensors(&self) -> ToldSensors {
        self.sensors
    }
}

/// `world = "paper" | "realistic"` (a scenario's top-level key): the defaults its
/// `[mismatch]`, `[sensors]`, `[wind]`, `[aero]` and `[battery]` tables start from; every key set in
/// the file (or with `--set`) still wins.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WorldPreset {
    /// The paper's §4: uniform 0.8 mismatch and nothing else; still air, no aerodynamics,
    /// no gyro bias or vibration (the default).
    Paper,
    /// At least as hard as a real flight: rotor spread 0.02, centre of mass σ 3 mm,
    /// inertia believed 0.85 of the truth (other factors 1), motor bandwidth believed
    /// 1.15 × the true one, gyro delay believed 2 ms longer and its noise half the true
    /// one; aerodynamics on; mean wind 3 m/s with Dryden turbulence σ 1 m/s; gyro bias σ
    /// 0.01 rad/s with a walk of 0.001 rad/s/√s, vibration 0.002 rad/s; accelerometer σ
    /// 0.1 m/s² (vibration) and bias σ 0.05 m/s²; battery sag 8 % of the thrust over 20 min;
    /// and the controller's allocation sheds yaw first (`[gains] yaw_last = true`).
    Realistic,
}

impl WorldPreset {
    /// The names a file may give.
    pub const NAMES: &'static str = "paper, realistic";

    /// The preset called `name`.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "paper" => Some(WorldPreset::Paper),
            "realistic" => Some(WorldPreset::Realistic),
            _ => None,
        }
    }

    /// The `[mismatch]` defaults.
    pub fn mismatch(self) -> Mismatch {
        match self {
            WorldPreset::Paper => Mismatch::uniform(0.8),
            WorldPreset::Realistic => Mismatch {
                inertia: 0.85,
                rotor_spread: 0.02,
                com_offset: 0.003,
                motor_bandwidth: 1.15,
                gyro_delay: 0.002,
                gyro_noise: 0.5,
                ..Mismatch::NONE
            },
        }
    }

    /// The `[sensors]` defaults.
    pub fn sensors(self) -> InertialErrors {
        match self {
            WorldPreset::Paper => InertialErrors::PAPER,
            WorldPreset::Realistic => InertialErrors {
                gyro_bias: 0.01,
                gyro_bias_walk: 0.001,
                vibration: 0.002,
                accelerometer_noise: 0.1,
                accelerometer_bias: 0.05,
                accelerometer_delay: 0.02,
            },
        }
    }

    /// The `[wind]` defaults.
    pub fn wind(self) -> WindSettings {
        match self {
            WorldPreset::Paper => WindSettings::CALM,
            WorldPreset::Realistic => WindSettings { mean: 3.0, turbulence: 1.0, ..WindSettings::CALM },
        }
    }

    /// Whether `[aero] enabled` defaults to true.
    pub fn aero(self) -> bool {
        self == WorldPreset::Realistic
    }

    /// The `[gains] yaw_last` default: the paper's clipped pseudo-inverse in the paper's
    /// world, a mixer that sheds yaw first ([`crate::allocation::yaw_last`], as flight
    /// controllers do) in the realistic one.
    pub fn yaw_last(self) -> bool {
        self == WorldPreset::Realistic
    }

    /// The `[battery]` defaults: none in the paper's world, 8 % over 20 min in the realistic one.
    pub fn battery(self) -> BatterySag {
        match self {
            WorldPreset::Paper => BatterySag::NONE,
            WorldPreset::Realistic => BatterySag::REALISTIC,
        }
    }
}

/// What the flight computer believes about the vehicle's timing (what the loop needs to
/// know) about the vehicle's timing: the step, the sensor delays
/// and the nominal motor model.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct Timing {
    /// Fixed step, s.
    pub step: f64,
    /// Sensor delays, s.
    pub delays: Delays,
    /// Motor model `2ζ`.
    pub motor_two_zeta: f64,
    /// Motor model `ω_n`, rad/s.
    pub motor_natural_frequency: f64,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::airframe::presets;

    #[test]
    fn draws_are_deterministic_per_seed_and_differ_between_seeds() {
        let a = VehicleDraws::draw(7, 6, 0.02, 0.003);
        assert_eq!(a, VehicleDraws::draw(7, 6, 0.02, 0.003));
        assert_ne!(a, VehicleDraws::draw(8, 6, 0.02, 0.003));
        assert!(a.thrust_factors.iter().all(|f| (f - 1.0).abs() <= 0.06 && *f != 1.0));
        assert!(a.com_offset.iter().all(|c| c.abs() > 0.0 && c.abs() <= 0.02));
        // The streams differ from each other and from §4's noise stream.
        let (mut v, mut w, mut s) =
            (world_rng(7, Stream::Vehicle), world_rng(7, Stream::Wind), StdRng::seed_from_u64(7));
        let (x, y, z): (u64, u64, u64) = (v.random(), w.random(), s.random());
        assert!(x != y && y != z && x != z);
    }

    #[test]
    fn no_spread_leaves_the_airframe_bit_for_bit_and_spread_moves_each_rotor() {
        let n = presets::paper_hexarotor();
        let none = VehicleDraws::draw(3, 6, 0.0, 0.0);
        assert!(none.is_identity());
        assert_eq!(none.apply(&n), n);
        let d = VehicleDraws::draw(3, 6, 0.05, 0.01);
        let t = d.apply(&n);
        for (i, (tr, nr)) in t.rotors().iter().zip(n.rotors()).enumerate() {
            assert_eq!(tr.thrust_coefficient, nr.thrust_coefficient * d.thrust_factors[i]);
            assert_eq!(tr.torque_coefficient, nr.torque_coefficient * d.torque_factors[i]);
            assert_eq!(tr.position, nr.position - d.com_offset);
        }
        assert_eq!(t.mass(), n.mass());
        assert_eq!(t.inertia(), n.inertia());
    }
}
