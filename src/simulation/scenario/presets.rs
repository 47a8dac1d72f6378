//! The world presets (`world = "paper" | "realistic"`): the defaults a scenario's
//! `[mismatch]`, `[sensors]`, `[wind]`, `[aero]` and `[battery]` tables start from.

use super::Mismatch;
use crate::simulation::world::battery::BatterySag;
use crate::simulation::world::sensors::InertialErrors;
use crate::simulation::world::wind::WindSettings;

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
