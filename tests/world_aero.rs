//! The aerodynamic wrench equals RotorPy 3.0's `Multirotor.compute_body_wrench` (its
//! aerodynamic part: aero on minus aero off) on 20 random states, with the same
//! coefficients, after converting between RotorPy's FLU frame and this project's FRD
//! (`diag(1, −1, −1)` on every vector). The numbers are RotorPy's own, kept in
//! `tests/data/rotorpy_aero_wrench.csv` by `tests/data/make_aero_fixture.py` (which says
//! how to rerun it); this test does not need Python.

use nalgebra::{Matrix3, Vector3};
use rotor_ftc::airframe::presets;
use rotor_ftc::simulation::world::aero::{aero_wrench, AeroCoefficients};

#[test]
fn the_aerodynamic_wrench_is_rotorpys() {
    let text = std::fs::read_to_string("tests/data/rotorpy_aero_wrench.csv").unwrap();
    let flu = Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0));
    // The fixture's rotors: the paper hexarotor's, at 0.45 m, hubs 0.05 m up.
    let positions: Vec<Vector3<f64>> = presets::paper_hexarotor().rotors().iter().map(|r| r.position).collect();
    for (p, deg) in positions.iter().zip([30.0f64, -30.0, -90.0, -150.0, 150.0, 90.0]) {
        let t = deg.to_radians();
        assert!((p - Vector3::new(0.45 * t.cos(), 0.45 * t.sin(), 0.0)).norm() < 1e-12, "{p}");
    }
    let c = AeroCoefficients::PAPER_HEXAROTOR;
    let mut rows = 0;
    let mut largest_moment: f64 = 0.0;
    for line in text.lines().filter(|l| !l.starts_with('#') && !l.starts_with("wx")) {
        let x: Vec<f64> = line.split(',').map(|v| v.parse().unwrap()).collect();
        assert_eq!(x.len(), 18);
        let rates = flu * Vector3::new(x[0], x[1], x[2]);
        let airspeed = flu * Vector3::new(x[3], x[4], x[5]);
        let (f, m) = aero_wrench(&c, &airspeed, &rates, &positions, &x[6..12]);
        let (f, m) = (flu * f, flu * m);
        let (f_ref, m_ref) = (Vector3::new(x[12], x[13], x[14]), Vector3::new(x[15], x[16], x[17]));
        assert!((f - f_ref).norm() <= 1e-9 * (1.0 + f_ref.norm()), "force {f} vs RotorPy {f_ref}");
        assert!((m - m_ref).norm() <= 1e-9 * (1.0 + m_ref.norm()), "moment {m} vs RotorPy {m_ref}");
        largest_moment = largest_moment.max(m_ref.norm());
        rows += 1;
    }
    assert_eq!(rows, 20);
    assert!(largest_moment > 0.1, "the states exercise the moments: {largest_moment}");
}

#[test]
fn each_term_has_its_direction() {
    let c = AeroCoefficients::PAPER_HEXAROTOR;
    let one = [Vector3::new(0.45, 0.0, 0.0)];
    // Still air, no rates: nothing.
    let (f, m) = aero_wrench(&c, &Vector3::zeros(), &Vector3::zeros(), &one, &[400.0]);
    assert_eq!((f, m), (Vector3::zeros(), Vector3::zeros()));
    // Flying forward (air from the front): drag and H-force backwards, lift up (−z).
    let (f, _) = aero_wrench(&c, &Vector3::new(5.0, 0.0, 0.0), &Vector3::zeros(), &one, &[400.0]);
    assert!((f.x - (-25.0 * 0.035 - 400.0 * 1.2e-3 * 5.0)).abs() < 1e-12, "{f}");
    assert!((f.z - (-0.03 * 25.0)).abs() < 1e-12, "{f}");
    // Yaw rate: the rotor on the nose moves right, its H-force pushes left: a yaw damping.
    let (_, m) = aero_wrench(&c, &Vector3::zeros(), &Vector3::new(0.0, 0.0, 1.0), &one, &[400.0]);
    assert!(m.z < 0.0, "{m}");
}
