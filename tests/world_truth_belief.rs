//! Truth and belief apart: what the plant is and what the flight computer is told are
//! made separately from a scenario (`rotor_ftc::simulation::world`); a truth-only change
//! moves the plant and never the told values, a told-only change the reverse; the
//! manufacturing draws are the same for the same seed.

use nalgebra::Vector3;
use rotor_ftc::ftc::FaultTolerantLoop;
use rotor_ftc::simulation::runner::NoFaultTolerance;
use rotor_ftc::simulation::scenario::Scenario;
use rotor_ftc::simulation::world::sensors::InertialErrors;

fn case1() -> Scenario {
    Scenario::load("paper-case1").unwrap()
}

/// The true position after `seconds` of flight without the loop.
fn flown(s: &Scenario, seconds: f64) -> Vector3<f64> {
    let mut sim = s.build(NoFaultTolerance).unwrap();
    for _ in 0..(seconds / s.step).round() as usize {
        sim.step().unwrap();
    }
    sim.state().position
}

#[test]
fn truth_only_changes_move_the_plant_and_never_the_belief() {
    let base = case1();
    let told = base.belief();
    let mut changes: Vec<(&str, Scenario)> = Vec::new();
    let mut s = base.clone();
    s.mismatch.rotor_spread = 0.02;
    changes.push(("rotor_spread", s));
    let mut s = base.clone();
    s.mismatch.com_offset = 0.003;
    changes.push(("com_offset", s));
    let mut s = base.clone();
    s.sensors = InertialErrors::PAPER;
    (s.sensors.gyro_bias, s.sensors.vibration) = (0.01, 0.002);
    changes.push(("sensors", s));
    let mut s = base.clone();
    s.disturbance.torque = Vector3::new(0.005, 0.0, 0.0);
    changes.push(("disturbance", s));
    let mut s = base.clone();
    s.battery = rotor_ftc::simulation::world::battery::BatterySag { sag: 0.08, over: 20.0 };
    changes.push(("battery", s));
    let p0 = flown(&base, 2.0);
    for (what, s) in &changes {
        assert_eq!(s.belief(), told, "{what} changed the belief");
        let p = flown(s, 2.0);
        assert!((p - p0).norm() > 1e-9, "{what} did not change the flight: {p} vs {p0}");
    }
    // The truth itself moved for the vehicle draws.
    assert_ne!(changes[0].1.truth().airframe(), base.truth().airframe());
    assert_ne!(changes[1].1.truth().airframe(), base.truth().airframe());
    // And the loop for the changed scenarios is built: from the same belief.
    for (_, s) in &changes {
        assert!(FaultTolerantLoop::for_scenario(s).is_ok());
    }
}

#[test]
fn told_only_changes_move_the_belief_and_never_the_truth() {
    let base = case1();
    let truth = base.truth();
    let mut s = base.clone();
    s.mismatch.gyro_delay = 0.002;
    s.mismatch.gyro_noise = 0.5;
    s.mismatch.motor_bandwidth = 1.15;
    assert_eq!(s.truth(), truth);
    let b = s.belief();
    let t = b.timing();
    // Told = truth combined with the mismatch, as the world's table says.
    assert_eq!(t.delays.angular_velocity, 0.02 + 0.002);
    assert_eq!(t.delays.attitude, 0.02);
    assert_eq!(t.delays.velocity, 0.1);
    assert_eq!(t.motor_natural_frequency, 30.0 * 1.15);
    assert_eq!(t.motor_two_zeta, 1.414);
    assert_eq!(b.sensors().gyro_noise, 0.001 * 0.5);
    assert_eq!(truth.noise().angular_velocity, 0.001);
    assert_eq!(truth.delays().angular_velocity, 0.02);
    assert_eq!(truth.motor().natural_frequency, 30.0);
    // The model is factor × nominal; the truth is the nominal (no spread here).
    let kt_nominal = base.airframe.rotors()[0].thrust_coefficient;
    assert_eq!(b.model().rotors()[0].thrust_coefficient, kt_nominal * 0.8);
    assert_eq!(truth.airframe().rotors()[0].thrust_coefficient, kt_nominal);
    assert_eq!(b.model().mass(), base.airframe.mass().map(|m| m * 0.8));
    // A told gyro noise reaches the sequential detector.
    let settings = FaultTolerantLoop::scenario_settings(&s, rotor_ftc::ftc::fault_loop::DetectorKind::Glr);
    assert_eq!(settings.sequential.gyro_noise, 0.0005);
}

#[test]
fn the_vehicle_is_the_same_for_the_same_seed_and_differs_between_seeds() {
    let mut s = case1();
    s.mismatch.rotor_spread = 0.02;
    s.mismatch.com_offset = 0.003;
    let a = s.truth();
    assert_eq!(a, s.truth());
    let d = a.draws();
    assert_eq!(d.thrust_factors.len(), 6);
    assert!(d.thrust_factors.iter().chain(&d.torque_factors).all(|f| *f != 1.0 && (f - 1.0).abs() <= 0.06));
    assert!(d.com_offset.iter().all(|c| *c != 0.0 && c.abs() <= 0.009));
    // Rotor i's true column: k_t,i (r_i − c) × a_i … from the draws, nowhere else.
    let n = &s.airframe.rotors()[2];
    let t = &a.airframe().rotors()[2];
    assert_eq!(t.thrust_coefficient, n.thrust_coefficient * d.thrust_factors[2]);
    assert_eq!(t.position, n.position - d.com_offset);
    let p1 = flown(&s, 1.0);
    assert_eq!(p1, flown(&s, 1.0), "same seed, same flight");
    s.seed += 1;
    assert_ne!(s.truth().draws(), d);
    assert_ne!(flown(&s, 1.0), p1);
}

#[test]
fn the_new_mismatch_keys_are_read_and_checked() {
    let sets = |kv: &[(&str, &str)]| {
        let o: Vec<(String, String)> = kv.iter().map(|(k, v)| (k.to_string(), v.to_string())).collect();
        Scenario::load_with_overrides("paper-case1", &o)
    };
    let s = sets(&[
        ("mismatch.rotor_spread", "0.02"),
        ("mismatch.com_offset", "0.003"),
        ("mismatch.motor_bandwidth", "1.15"),
        ("mismatch.gyro_delay", "0.002"),
        ("mismatch.gyro_noise", "0.5"),
        ("sensors.accelerometer_noise", "0.1"),
    ])
    .unwrap();
    assert_eq!(s.mismatch.rotor_spread, 0.02);
    assert_eq!(s.mismatch.com_offset, 0.003);
    assert_eq!(s.mismatch.motor_bandwidth, 1.15);
    assert_eq!(s.mismatch.gyro_delay, 0.002);
    assert_eq!(s.mismatch.gyro_noise, 0.5);
    assert_eq!(s.mismatch.thrust_coefficient, 0.8, "the factor stays");
    assert_eq!(s.sensors.accelerometer_noise, 0.1);
    for (key, value, says) in [
        ("mismatch.rotor_spread", "0.31", "`mismatch.rotor_spread`: expected a finite number >= 0 and at most 0.3"),
        ("mismatch.com_offset", "-0.001", "`mismatch.com_offset`"),
        ("mismatch.motor_bandwidth", "0", "`mismatch.motor_bandwidth`: expected a finite number > 0"),
        ("mismatch.gyro_noise", "nan", "`mismatch.gyro_noise`"),
        ("mismatch.gyro_delay", "-0.021", "told gyro delay"),
        ("sensors.accelerometer_delay", "2", "`sensors.accelerometer_delay`"),
    ] {
        let e = sets(&[(key, value)]).unwrap_err().to_string();
        assert!(e.contains(says), "{key}={value}: {e}");
    }
    // A told delay of exactly zero is allowed.
    assert!(sets(&[("mismatch.gyro_delay", "-0.02")]).is_ok());
}
