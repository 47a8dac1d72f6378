//! Built-in airframes of the paper's §4, with the DJI S900-class body of the NOTES:
//! `d_r = 0.9` m between diagonal rotors, `m = 6.05` kg,
//! `M = diag(0.226249, 0.224466, 0.354769)` kg·m², `k_t = 6.5e-5` N/(rad/s)²,
//! `k_d = 1.7e-6` N·m/(rad/s)², rotor speeds in `[0, 625]` rad/s.
//!
//! The same airframes ship as files under `airframes/`; a test checks they agree.

use nalgebra::{Matrix3, Vector3};

use super::{Airframe, Rotor, Spin};

/// Distance between diagonally opposite rotors, m (`d_r` of eqs. 35–36).
pub const DIAGONAL_M: f64 = 0.9;
/// Vehicle mass, kg.
pub const MASS_KG: f64 = 6.05;
/// Principal moments of inertia, kg·m².
pub const INERTIA_KG_M2: [f64; 3] = [0.226249, 0.224466, 0.354769];
/// Thrust coefficient `k_t`, N/(rad/s)².
pub const THRUST_COEFFICIENT: f64 = 6.5e-5;
/// Drag-torque coefficient `k_d`, N·m/(rad/s)².
pub const TORQUE_COEFFICIENT: f64 = 1.7e-6;
/// Rotor speed limit, rad/s (5971 r/min).
pub const MAX_SPEED: f64 = 625.0;
/// Half the vertical distance between the two rotors of a coaxial pair, m (body z).
pub const COAXIAL_HALF_GAP_M: f64 = 0.05;

/// Names accepted by [`by_name`].
pub const NAMES: [&str; 3] = ["paper-hexarotor", "paper-octorotor", "x8-octorotor"];

/// The preset called `name`, if there is one.
pub fn by_name(name: &str) -> Option<Airframe> {
    match name {
        "paper-hexarotor" => Some(paper_hexarotor()),
        "paper-octorotor" => Some(paper_octorotor_as_printed()),
        "x8-octorotor" => Some(x8_octorotor()),
        _ => None,
    }
}

fn s900_rotor(x: f64, y: f64, z: f64, spin: Spin) -> Rotor {
    Rotor {
        position: Vector3::new(x, y, z),
        axis: Vector3::new(0.0, 0.0, -1.0),
        spin,
        thrust_coefficient: THRUST_COEFFICIENT,
        torque_coefficient: TORQUE_COEFFICIENT,
        min_speed: 0.0,
        max_speed: Some(MAX_SPEED),
    }
}

fn s900(name: &str, rotors: Vec<Rotor>) -> Airframe {
    let inertia = Matrix3::from_diagonal(&Vector3::from(INERTIA_KG_M2));
    // Invariant: the presets are fixed, finite and distinct; `tests` checks each builds.
    Airframe::validated(name, name, Some(MASS_KG), Some(inertia), rotors).expect("presets are valid airframes")
}

/// The hexarotor of case 1, eq. (35): rotors at radius `d_r/2`, at 30°, −30°, −90°,
/// −150°, 150°, 90° from the nose towards the right wing, spinning ccw, cw, ccw, cw,
/// ccw, cw.
pub fn paper_hexarotor() -> Airframe {
    let spins = [Spin::Ccw, Spin::Cw];
    let rotors = [30.0f64, -30.0, -90.0, -150.0, 150.0, 90.0]
        .iter()
        .enumerate()
        .map(|(i, deg)| {
            let (s, c) = deg.to_radians().sin_cos();
            s900_rotor(0.5 * DIAGONAL_M * c, 0.5 * DIAGONAL_M * s, 0.0, spins[i % 2])
        })
        .collect();
    s900("paper-hexarotor", rotors)
}

/// Quadrant signs `(x, y)` of the coaxial X8 rotors 1..8: pairs (1,2) front-right,
/// (3,4) back-right, (5,6) back-left, (7,8) front-left.
const X8_QUADRANTS: [(f64, f64); 8] =
    [(1.0, 1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0), (-1.0, -1.0), (1.0, -1.0), (1.0, -1.0)];

fn x8_rotors(quadrants: &[(f64, f64); 8], heights: &[f64; 8]) -> Vec<Rotor> {
    let c = DIAGONAL_M * std::f64::consts::SQRT_2 / 4.0;
    (0..8)
        .map(|i| {
            let spin = if i % 2 == 0 { Spin::Ccw } else { Spin::Cw };
            s900_rotor(quadrants[i].0 * c, quadrants[i].1 * c, heights[i], spin)
        })
        .collect()
}

/// Odd rotors on top (body z = −gap), even rotors below (+gap).
const X8_HEIGHTS: [f64; 8] = {
    let h = COAXIAL_HALF_GAP_M;
    [-h, h, -h, h, -h, h, -h, h]
};

/// The coaxial X8 octorotor of case 2: eq. (36) with the misprinted sign of column 6,
/// row 2 corrected (see NOTES), so that rotors (1,2), (3,4), (5,6), (7,8) are coaxial
/// pairs of opposite spin.
pub fn x8_octorotor() -> Airframe {
    s900("x8-octorotor", x8_rotors(&X8_QUADRANTS, &X8_HEIGHTS))
}

/// Eq. (36) exactly as printed: column 6 equals column 8. As geometry, rotor 6 sits
/// at the front-left, coaxially under rotor 8 and spinning the same way, so the
/// assumption checker must flag the pair (6, 8).
pub fn paper_octorotor_as_printed() -> Airframe {
    let mut quadrants = X8_QUADRANTS;
    quadrants[5] = (1.0, -1.0);
    let mut heights = X8_HEIGHTS;
    heights[5] = 3.0 * COAXIAL_HALF_GAP_M;
    s900("paper-octorotor", x8_rotors(&quadrants, &heights))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn every_preset_builds() {
        for name in NAMES {
            let a = by_name(name).unwrap();
            assert_eq!(a.name(), name);
        }
        assert!(by_name("no-such-airframe").is_none());
    }

    /// Eq. (35), entry by entry.
    #[test]
    fn hexarotor_matches_eq_35() {
        let (d, kt, kd) = (DIAGONAL_M, THRUST_COEFFICIENT, TORQUE_COEFFICIENT);
        let s3 = 3f64.sqrt();
        let printed = [
            [-d / 4.0, d / 4.0, d / 2.0, d / 4.0, -d / 4.0, -d / 2.0],
            [s3 * d / 4.0, s3 * d / 4.0, 0.0, -s3 * d / 4.0, -s3 * d / 4.0, 0.0],
            [kd / kt, -kd / kt, kd / kt, -kd / kt, kd / kt, -kd / kt],
            [1.0; 6],
        ];
        let a = paper_hexarotor().allocation_matrix();
        for (r, row) in printed.iter().enumerate() {
            for (c, v) in row.iter().enumerate() {
                assert_relative_eq!(a.get(r, c), v * kt, epsilon = 1e-18, max_relative = 1e-12);
            }
        }
    }

    /// Eq. (36) as printed, entry by entry, with the full last row `k_t` (the OCR copy
    /// lost one entry).
    #[test]
    fn printed_octorotor_matches_eq_36() {
        let (d, kt, kd) = (DIAGONAL_M, THRUST_COEFFICIENT, TORQUE_COEFFICIENT);
        let c = 2f64.sqrt() / 4.0 * d * kt;
        let printed =
            [[-c, -c, -c, -c, c, c, c, c], [c, c, -c, -c, -c, c, c, c], [kd, -kd, kd, -kd, kd, -kd, kd, -kd], [kt; 8]];
        let a = paper_octorotor_as_printed().allocation_matrix();
        for (r, row) in printed.iter().enumerate() {
            for (col, v) in row.iter().enumerate() {
                assert_relative_eq!(a.get(r, col), *v, epsilon = 1e-18, max_relative = 1e-12);
            }
        }
    }

    /// The corrected X8 differs from the printed matrix only in column 6, row 2.
    #[test]
    fn x8_differs_from_eq_36_only_in_column_6_row_2() {
        let printed = paper_octorotor_as_printed().allocation_matrix();
        let x8 = x8_octorotor().allocation_matrix();
        for r in 0..4 {
            for c in 0..8 {
                if (r, c) == (1, 5) {
                    assert_relative_eq!(x8.get(r, c), -printed.get(r, c), max_relative = 1e-12);
                } else {
                    assert_relative_eq!(x8.get(r, c), printed.get(r, c), epsilon = 1e-18, max_relative = 1e-12);
                }
            }
        }
        // Balanced: each torque row of the corrected matrix sums to zero.
        for r in 0..3 {
            let sum: f64 = (0..8).map(|c| x8.get(r, c)).sum();
            assert!(sum.abs() < 1e-15, "row {r} sums to {sum}");
        }
    }
}
