//! The accelerometer reaches the fault-tolerance hook: the `specific_force` of the
//! measurement the hook receives is the plant's true specific force `Rᵀ(v̇ − g e₃)`,
//! delayed by the accelerometer's delay, and a rotor loss shows in it at once (the loss
//! removes thrust; a torque disturbance would not).

use nalgebra::Vector3;
use rotor_ftc::simulation::runner::{AllocationUpdate, FaultTolerance};
use rotor_ftc::simulation::scenario::Scenario;
use rotor_ftc::simulation::world::motors::Fault;
use rotor_ftc::simulation::world::sensors::{InertialErrors, Measurement};

/// Records what the hook is handed.
#[derive(Default)]
struct Tap {
    readings: Vec<Vector3<f64>>,
}

impl FaultTolerance for Tap {
    fn update(&mut self, _t: f64, m: &Measurement, _w: &[f64]) -> Option<AllocationUpdate> {
        self.readings.push(m.specific_force);
        None
    }
}

#[test]
fn the_hook_sees_the_true_specific_force_late_by_the_accelerometer_delay() {
    let mut s = Scenario::load("paper-case1").unwrap();
    s.sensors = InertialErrors::PAPER;
    (s.sensors.accelerometer_noise, s.sensors.accelerometer_delay) = (0.0, 0.02);
    s.faults = vec![Fault { rotor: 0, alpha: 0.5, time: 1.0 }];
    s.ftc.enabled = false;
    let mut sim = s.build(Tap::default()).unwrap();
    let mut truth = Vec::new();
    let mut thrust_of_rotor_1 = 0.0;
    for k in 0..1500 {
        truth.push(sim.specific_force());
        if k == 999 {
            let kt = s.airframe.rotors()[0].thrust_coefficient;
            thrust_of_rotor_1 = kt * sim.effect()[0];
        }
        sim.step().unwrap();
    }
    let seen = &sim.fault_tolerance().readings;
    assert_eq!(seen.len(), 1500);
    for k in 20..1500 {
        assert_eq!(seen[k], truth[k - 20], "step {k}");
    }
    // At hover on the path the reading is about −g along body z.
    assert!((seen[900].z + 9.81).abs() < 0.5, "{}", seen[900]);
    // The loss of half of rotor 1 at 1 s (step 1000): the true specific force loses
    // (1 − α) k_t W_1 / m at once (the motors switch the factor in at the end of the step
    // that reaches 1 s, so the force at step 1000 is the faulty one); the accelerometer
    // shows it 20 steps later.
    let m = s.airframe.mass().unwrap();
    let drop = 0.5 * thrust_of_rotor_1 / m;
    let jump = seen[1020].z - seen[1019].z;
    assert!((jump - drop).abs() < 0.05 * drop, "jump {jump} vs expected {drop}");
    assert!((seen[1019].z - seen[1018].z).abs() < 0.05 * drop, "nothing before the delay has passed");
}
