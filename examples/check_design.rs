//! Check an airframe designed in code against the paper's assumptions (Theorem 1):
//! a coaxial X8 whose every single-rotor fault is isolable, and the same frame with
//! one rotor turned the wrong way, which is not. Core only: no feature needed.
//!
//! `cargo run --release --example check_design`

use rotor_ftc::nalgebra::Vector3;
use rotor_ftc::prelude::*;

/// A coaxial X8: four arms at 45°, 135°, −135°, −45°, arm 0.45 m, an upper and a
/// lower rotor on each arm 0.1 m apart, spinning oppositely.
fn coaxial_x8(spins: [Spin; 8]) -> Result<Airframe, AirframeError> {
    let arms_deg = [45.0f64, 135.0, -135.0, -45.0];
    let mut rotors = Vec::new();
    for (k, deg) in arms_deg.iter().enumerate() {
        let (x, y) = (0.45 * deg.to_radians().cos(), 0.45 * deg.to_radians().sin());
        for (level, z) in [-0.05, 0.05].into_iter().enumerate() {
            rotors.push(
                Rotor::builder()
                    .position(Vector3::new(x, y, z))
                    .spin(spins[2 * k + level])
                    .thrust_coefficient(6.5e-5)
                    .torque_coefficient(1.7e-6)
                    .max_speed(625.0)
                    .build()?,
            );
        }
    }
    Airframe::builder("coaxial X8").origin("check_design example").rotors(rotors).build()
}

/// The verdict for people: rotor numbers 1-based.
fn print_report(name: &str, r: &AssumptionReport) {
    println!("{name}: {} rotors, rank {}", r.rotors, r.rank);
    println!("  surjective (eq. 13):            {}   margin {:.3e}", r.surjective, r.margins.rank);
    println!("  pairwise independent (eq. 14):  {}   margin {:.3e}", r.pairwise_independent, r.margins.pairwise);
    println!("  isolable (Theorem 1):           {}", r.isolable);
    for [i, j] in &r.parallel_pairs {
        // The library's pairs are 0-based; people read rotor numbers 1-based.
        println!(
            "  rotors {} and {} have parallel columns: a fault on one looks like a fault on the other",
            i + 1,
            j + 1
        );
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    use Spin::{Ccw, Cw};
    let good = coaxial_x8([Ccw, Cw, Cw, Ccw, Ccw, Cw, Cw, Ccw])?;
    let report = check(&good.allocation_matrix())?;
    print_report("coaxial X8", &report);
    assert!(report.isolable, "the designed X8 must be isolable");

    // Rotor 2 (0-based 1) spinning the wrong way: it then duplicates rotor 1.
    let bad = coaxial_x8([Ccw, Ccw, Cw, Ccw, Ccw, Cw, Cw, Ccw])?;
    let report = check(&bad.allocation_matrix())?;
    print_report("coaxial X8, rotor 2 reversed", &report);
    assert!(!report.isolable, "two coaxial rotors of the same spin have one column");
    Ok(())
}
