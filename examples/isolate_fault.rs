//! Isolate a fault from the wrench it produces (Algorithm 1, eqs. 16–33), with and
//! without wrench noise, then reconstruct the allocation (eq. 34) and check that a
//! second fault is still isolable (Remark 5). Core only: no feature needed.
//!
//! `cargo run --release --example isolate_fault`

use rotor_ftc::airframe::presets;
use rotor_ftc::prelude::*;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let airframe = presets::paper_hexarotor();
    let a = airframe.allocation_matrix();
    let isolator = Isolator::new(&a)?;
    let mut out = isolator.new_result();

    // Hover-like command: every rotor near 390 rad/s (W ≈ 1.5e5 rad²/s²).
    let commanded = [1.52e5, 1.49e5, 1.51e5, 1.50e5, 1.48e5, 1.53e5];
    let (faulty, alpha) = (3usize, 0.4); // 0-based index 3: "rotor 4"
    let mut actual = commanded;
    actual[faulty] *= alpha;
    let exact = a.wrench(&actual);

    for (label, noise) in [("exact wrench", 0.0), ("wrench with 2 % error", 0.02)] {
        // A deterministic error of the given size on every component.
        let chi = [0, 1, 2, 3].map(|k| exact[k] * (1.0 + if k % 2 == 0 { noise } else { -noise }));
        isolator.isolate(&commanded, &chi, &mut out)?;
        match out.outcome {
            Outcome::Isolated { rotor, alpha } => {
                println!("{label}: rotor {} isolated, alpha = {alpha:.4}, confidence {:.3}", rotor + 1, out.confidence)
            }
            other => println!("{label}: {other:?}"),
        }
    }
    isolator.isolate(&commanded, &exact, &mut out)?;
    let (rotor, alpha_hat) = out.isolated().ok_or("expected an isolated rotor")?;
    assert_eq!(rotor, faulty);

    let mut model = FaultModel::new(&a)?;
    model.apply(rotor, alpha_hat)?;
    println!(
        "reconstructed: factors {:?}; a further fault isolable: {}",
        model.factors().iter().map(|f| format!("{f:.3}")).collect::<Vec<_>>(),
        model.further_fault_isolable()
    );
    Ok(())
}
