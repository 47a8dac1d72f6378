//! The airframe files shipped under `airframes/` load and equal the built-in presets,
//! and the PX4 parameter files under `tests/data/px4/` import with the geometry PX4
//! gives and the verdicts the mathematics gives.

use approx::assert_relative_eq;
use rotor_ftc::airframe::{presets, Airframe, Spin};
use rotor_ftc::allocation::assumptions;

fn path(rel: &str) -> String {
    format!("{}/{rel}", env!("CARGO_MANIFEST_DIR"))
}

fn assert_same_airframe(file: &Airframe, preset: &Airframe) {
    assert_eq!(file.name(), preset.name());
    assert_eq!(file.mass(), preset.mass());
    assert_eq!(file.inertia(), preset.inertia());
    assert_eq!(file.rotor_count(), preset.rotor_count());
    for (k, (a, b)) in file.rotors().iter().zip(preset.rotors()).enumerate() {
        for c in 0..3 {
            assert!(
                (a.position[c] - b.position[c]).abs() <= 1e-12,
                "{} rotor {}: position {:?} vs {:?}",
                file.name(),
                k + 1,
                a.position,
                b.position
            );
        }
        assert_eq!(a.axis, b.axis, "rotor {}", k + 1);
        assert_eq!(a.spin, b.spin, "rotor {}", k + 1);
        assert_eq!(a.thrust_coefficient, b.thrust_coefficient);
        assert_eq!(a.torque_coefficient, b.torque_coefficient);
        assert_eq!(a.min_speed, b.min_speed);
        assert_eq!(a.max_speed, b.max_speed);
    }
}

#[test]
fn shipped_airframe_files_equal_the_presets() {
    for name in presets::NAMES {
        let file = Airframe::load(&path(&format!("airframes/{name}.toml"))).unwrap();
        let preset = presets::by_name(name).unwrap();
        assert_same_airframe(&file, &preset);
    }
}

#[test]
fn shipped_airframe_files_use_top_level_defaults_and_comments() {
    for name in presets::NAMES {
        let text = std::fs::read_to_string(path(&format!("airframes/{name}.toml"))).unwrap();
        let table: toml::Table = text.parse().unwrap();
        for key in ["thrust_coefficient", "torque_coefficient", "max_speed", "mass", "inertia"] {
            assert!(table.contains_key(key), "{name}: top-level {key}");
        }
        assert!(text.lines().filter(|l| l.trim_start().starts_with('#')).count() >= 5, "{name}: comments");
    }
}

/// Each PX4 file against the PX4 geometry written out here: rotor `k` (0-based in PX4)
/// is rotor `k + 1`, `KM` gives the spin and `k_d = |KM| k_t`, `k_t = CT · 1e-5`.
#[test]
fn px4_rotor_columns_follow_the_column_formula() {
    let omni = Airframe::load(&path("tests/data/px4/10019_omnicopter")).unwrap();
    assert_eq!(omni.rotor_count(), 8);
    // CA_ROTOR0: P = (0.14435, -0.14435, -0.14435), A = (-0.788675, -0.211325, -0.57735), KM 0.05.
    let (p, a) = ([0.14435, -0.14435, -0.14435], [-0.788675f64, -0.211325, -0.57735]);
    let len = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
    let a = a.map(|x| x / len);
    let (kt, kd) = (6.5e-5, 0.05 * 6.5e-5);
    let expected = [
        kt * (p[1] * a[2] - p[2] * a[1]) - kd * a[0],
        kt * (p[2] * a[0] - p[0] * a[2]) - kd * a[1],
        kt * (p[0] * a[1] - p[1] * a[0]) - kd * a[2],
        -kt * a[2],
    ];
    let col = omni.allocation_matrix().column(0);
    for r in 0..4 {
        assert_relative_eq!(col[r], expected[r], max_relative = 1e-12);
    }

    let quad = Airframe::load(&path("tests/data/px4/4001_quad_x")).unwrap();
    let spins: Vec<Spin> = quad.rotors().iter().map(|r| r.spin).collect();
    assert_eq!(spins, [Spin::Ccw, Spin::Ccw, Spin::Cw, Spin::Cw]);
    // Rotor 3 (PX4 rotor 2): P = (0.15, -0.15, 0), vertical, KM = -0.05 (cw).
    let col = quad.allocation_matrix().column(2);
    let expected = [kt * 0.15, kt * 0.15, -0.05 * kt, kt];
    for r in 0..4 {
        assert_relative_eq!(col[r], expected[r], max_relative = 1e-12);
    }
    assert_eq!(quad.mass(), None);
}

#[test]
fn px4_script_and_params_file_of_the_same_hexarotor_agree() {
    let script = Airframe::load(&path("tests/data/px4/6001_hexa_x")).unwrap();
    let params = Airframe::load(&path("tests/data/px4/6001_hexa_x.params")).unwrap();
    assert_eq!(script.rotors(), params.rotors());
}

#[test]
fn px4_verdicts() {
    let report = |f: &str| {
        let a = Airframe::load(&path(&format!("tests/data/px4/{f}"))).unwrap();
        assumptions::check(&a.allocation_matrix()).unwrap()
    };
    for f in ["6001_hexa_x", "6001_hexa_x.params", "12001_octo_cox"] {
        let r = report(f);
        assert!(r.surjective && r.pairwise_independent && r.row_deletion_full_rank && r.isolable, "{f}: {r:?}");
        assert!(r.redundant);
    }
    let quad = report("4001_quad_x");
    assert!(quad.isolable && quad.surjective && !quad.redundant && quad.row_deletion_full_rank);
    assert_eq!(quad.rotors, 4);
    // The omnicopter: all eight axes tilted, all KM > 0. Within model (1) (torques and
    // the body −z thrust component), its 4×8 matrix has rank 4 and no parallel pair.
    let omni = report("10019_omnicopter");
    assert!(omni.surjective && omni.pairwise_independent && omni.row_deletion_full_rank && omni.isolable);
    assert!(omni.margins.rank > 0.5 && omni.margins.pairwise > 0.5, "{:?}", omni.margins);
}
