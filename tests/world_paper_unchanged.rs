//! The paper's world (`world = "paper"`, the default of both paper cases) flies exactly as
//! the code before the simulated world grew truth/belief, wind, aerodynamics and new
//! sensors: every state below must agree to the last bit. The flights are the paper's
//! reproduction: each case with the paper's decision and without fault-tolerant control.
//! (The sequential detector's flights are not here: its decision was changed on purpose at
//! the same time — a minimum loss of interest, online scale and disturbance — so they
//! differ by design; its own tests pin it.)
//!
//! How the fixture `tests/data/paper_world_states.csv` was made: this file's
//! [`flight_rows`] was run on the landed main of commit b98c1ff (before any change of the
//! world or of the decision; the API it uses exists there unchanged) with
//! `WRITE_PAPER_WORLD_FIXTURE=1 cargo test --release --test world_paper_unchanged`,
//! which wrote the rows instead of comparing them. Floats are
//! printed with Rust's shortest round-trip format (`{:?}`), so equality of the text is
//! equality of the bits.

use rotor_ftc::ftc::FaultTolerantLoop;
use rotor_ftc::isolation::detector::DetectorKind;
use rotor_ftc::simulation::flight::trajectory::Trajectory;
use rotor_ftc::simulation::runner::{FaultTolerance, NoFaultTolerance, Simulation};
use rotor_ftc::simulation::scenario::Scenario;

const FIXTURE: &str = "tests/data/paper_world_states.csv";

/// One row per simulated second: case, loop on/off, time, true position, velocity,
/// angular velocity, the first row of the attitude, the rotor speeds' sum, the isolated
/// rotor (0-based, -1 for none).
fn fly<F: FaultTolerance>(label: &str, mut sim: Simulation<Trajectory, F>, duration: f64, out: &mut Vec<String>) {
    let per_second = (1.0 / sim.step_size()).round() as u64;
    let steps = (duration / sim.step_size()).round() as u64;
    for k in 1..=steps {
        sim.step().unwrap();
        if k % per_second == 0 {
            let x = sim.state();
            let speeds: f64 = sim.motors().speeds().iter().sum();
            let isolated = sim.fault_tolerance().isolated_rotor().map_or(-1, |r| r as i64);
            let mut row = vec![label.to_string(), format!("{:?}", sim.time())];
            for v in [x.position, x.velocity, x.angular_velocity] {
                row.extend(v.iter().map(|c| format!("{c:?}")));
            }
            row.extend((0..3).map(|j| format!("{:?}", x.attitude[(0, j)])));
            row.push(format!("{speeds:?}"));
            row.push(isolated.to_string());
            out.push(row.join(","));
        }
    }
}

fn flight_rows() -> Vec<String> {
    let mut out = Vec::new();
    for name in ["paper-case1", "paper-case2"] {
        let s = Scenario::load(name).unwrap();
        let paper = FaultTolerantLoop::scenario_settings(&s, DetectorKind::Paper);
        fly(
            &format!("{name} ftc-paper"),
            s.build(FaultTolerantLoop::for_scenario_with(&s, paper).unwrap()).unwrap(),
            s.duration,
            &mut out,
        );
        fly(&format!("{name} no-ftc"), s.build(NoFaultTolerance).unwrap(), s.duration, &mut out);
    }
    out
}

#[test]
fn the_paper_world_flies_bit_for_bit_as_before() {
    let rows = flight_rows();
    if std::env::var_os("WRITE_PAPER_WORLD_FIXTURE").is_some() {
        std::fs::write(FIXTURE, rows.join("\n") + "\n").unwrap();
        return;
    }
    let fixture = std::fs::read_to_string(FIXTURE).unwrap();
    let expected: Vec<&str> = fixture.lines().collect();
    assert_eq!(rows.len(), expected.len(), "row count");
    assert_eq!(rows.len(), 4 * 40, "40 s of each of the four flights");
    for (got, want) in rows.iter().zip(&expected) {
        assert_eq!(got, want);
    }
}
