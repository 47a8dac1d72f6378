//! Fly the paper's case 2 (circle, rotor 1 at α = 0.4) for a shortened run with the
//! fault-tolerant loop of Figure 1, and print what it declared and how well it
//! tracked. Needs the `formats` feature (on by default) for the built-in scenario.
//!
//! `cargo run --release --example simulate_with_ftc`

use rotor_ftc::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut scenario = Scenario::load("paper-case2")?;
    // Shortened: the fault 3 s after the loop starts, 5 s of flight after it.
    scenario.ftc.start_time = 2.0;
    for fault in &mut scenario.faults {
        fault.time = 5.0;
    }
    scenario.duration = 10.0;

    let ftc = FaultTolerantLoop::for_scenario(&scenario)?;
    let mut sim = scenario.build(ftc)?;
    let mut worst_error: f64 = 0.0;
    while sim.time() < scenario.duration - 0.5 * scenario.step {
        sim.step()?;
        worst_error = worst_error.max(sim.position_error());
        if sim.divergence().is_some() {
            return Err(format!("diverged at t = {:.3} s", sim.time()).into());
        }
    }
    let fault = scenario.faults.first().ok_or("case 2 has a fault")?;
    println!(
        "{}: {:.1} s flown, fault of rotor {} (alpha {}) at {:.1} s",
        scenario.name,
        sim.time(),
        fault.rotor + 1,
        fault.alpha,
        fault.time
    );
    for d in sim.fault_tolerance().declarations() {
        println!("  declared rotor {} at t = {:.3} s, alpha = {:.3}", d.rotor + 1, d.time, d.alpha);
    }
    println!("  largest position error: {worst_error:.3} m");
    let first = sim.fault_tolerance().declarations().first().ok_or("no fault was declared")?;
    if first.rotor != fault.rotor {
        return Err(format!("declared rotor {} instead of {}", first.rotor + 1, fault.rotor + 1).into());
    }
    Ok(())
}
