//! The complete loss of a rotor on the PNPNPN hexarotor, which cannot hold yaw after it:
//! the loop gives up yaw (reduced attitude, `docs/src/complete-loss.md`) and survives.
//! A shortened campaign on seeds the mode was not tuned on, and the spin at hover against
//! the prediction of `proofs/reduced_attitude.md`.

use std::path::Path;

use rotor_ftc::allocation::acai::hover_wrench;
use rotor_ftc::allocation::reduced::spin_rate_at_hover;
use rotor_ftc::campaign::grid::{GridFault, RunSpec};
use rotor_ftc::campaign::run::{run_one, run_one_recorded};
use rotor_ftc::simulation::scenario::Scenario;
use rotor_ftc::simulation::world::aero::AeroCoefficients;

fn hover_scenario() -> Scenario {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/complete-loss-hover.toml");
    Scenario::load(p.to_str().unwrap()).unwrap()
}

fn spec(rotor: usize, alpha: f64, onset: f64, seed: u64) -> RunSpec {
    RunSpec { settings: 0, seed, fault: Some(GridFault { rotor, alpha, onset }) }
}

/// At hover after the complete loss of rotor 1, the body spins at the rate where the rotor
/// drag balances the yaw torque left over: the mean z rate of the last 5 s is within 3 % of
/// `r* = A_z W_h / (k_d Σ √W_h d²)` on the true airframe (−1.011 rad/s), with the sign.
#[test]
fn the_hover_spins_at_the_predicted_rate() {
    let s = hover_scenario();
    let (row, record) = run_one_recorded(&s, "", &spec(0, 0.0, 10.0, 7), true, true).unwrap();
    assert!(!row.diverged);
    let record = record.unwrap();
    let (t, r) = (record.timeseries_column("t").unwrap(), record.timeseries_column("r").unwrap());
    let tail: Vec<f64> = t.iter().zip(&r).filter(|(t, _)| **t >= s.duration - 5.0).map(|(_, r)| *r).collect();
    let measured = tail.iter().sum::<f64>() / tail.len() as f64;
    let h = rotor_ftc::airframe::presets::paper_hexarotor();
    let a = h.allocation_matrix().with_fault_factors(&[0.0, 1.0, 1.0, 1.0, 1.0, 1.0]);
    let radii: Vec<f64> = h.rotors().iter().map(|r| r.position.xy().norm()).collect();
    let predicted = spin_rate_at_hover(
        &a,
        &h.effect_limits().unwrap(),
        &hover_wrench(h.mass().unwrap()),
        AeroCoefficients::PAPER_HEXAROTOR.rotor_drag,
        &radii,
    )
    .unwrap();
    assert!((predicted + 1.011).abs() < 1e-3, "{predicted}");
    assert!((measured - predicted).abs() < 0.03 * predicted.abs(), "measured {measured}, predicted {predicted}");
}

/// A shortened campaign: case 1 in the paper's world with rotor drag on, the complete loss
/// of rotors 1, 3 and 4 at 10 and 14 s, seeds 201 and 202 (not tuned on): every run survives
/// and stays within 2 m of the path; without the fault-tolerant loop every run diverges.
#[test]
fn case_1_survives_a_complete_loss_by_giving_up_yaw() {
    let mut s = Scenario::load_with_overrides("paper-case1", &[("aero.enabled".into(), "true".into())]).unwrap();
    s.ftc.enabled = true;
    for rotor in [0, 2, 3] {
        for onset in [10.0, 14.0] {
            for seed in [201, 202] {
                let row = run_one(&s, "", &spec(rotor, 0.0, onset, seed), true).unwrap();
                assert!(!row.diverged, "rotor {} onset {onset} seed {seed} diverged", rotor + 1);
                assert!(row.max_err_m <= 2.0, "rotor {} onset {onset} seed {seed}: {} m", rotor + 1, row.max_err_m);
            }
        }
    }
    let row = run_one(&s, "", &spec(0, 0.0, 10.0, 201), false).unwrap();
    assert!(row.diverged, "without the loop the complete loss is not survived");
}

/// Near-complete losses (α = 0.1) choose the mode by the same rule and survive. Without
/// rotor drag (the paper's world) nothing damps the spin, and the loop never gives up yaw,
/// not even after a complete loss; nor with `[ftc] reduced_attitude = false`: the `reduced`
/// column stays 0.
#[test]
fn a_near_complete_loss_gives_up_yaw_and_an_undamped_vehicle_does_not() {
    let s = hover_scenario();
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/complete-loss-hover.toml");
    let paper = Scenario::load_with_overrides(p.to_str().unwrap(), &[("aero.enabled".into(), "false".into())]).unwrap();
    let reduced = |s: &Scenario, rotor: usize, alpha: f64| {
        let (row, rec) = run_one_recorded(s, "", &spec(rotor, alpha, 12.0, 203), true, true).unwrap();
        let on = rec.unwrap().timeseries_column("reduced").unwrap();
        (row, on.iter().cloned().fold(0.0, f64::max))
    };
    for rotor in [1, 4] {
        let (row, on) = reduced(&s, rotor, 0.1);
        assert!(!row.diverged && row.max_err_m <= 1.0, "rotor {}: {} m", rotor + 1, row.max_err_m);
        assert_eq!(on, 1.0, "rotor {}: α = 0.1 gives up yaw", rotor + 1);
        let (_, on) = reduced(&paper, rotor, 0.0);
        assert_eq!(on, 0.0, "rotor {}: no rotor drag, no reduced attitude", rotor + 1);
    }
    let mut off = s.clone();
    off.ftc.reduced_attitude = false;
    let (_, on) = reduced(&off, 0, 0.0);
    assert_eq!(on, 0.0);
}

/// The design review: every complete loss of the PNPNPN hexarotor needs yaw given up (ACAI
/// 0, ACAI without yaw 9.2705), with a predicted spin of 1.011 rad/s whose sign follows
/// the lost rotor's spin; the X8 keeps yaw after every loss (its coaxial partner takes over);
/// without the rotor drag the spin is not predicted.
#[test]
fn the_design_review_says_which_losses_need_yaw_given_up() {
    use rotor_ftc::airframe::presets;
    use rotor_ftc::isolation::review::DesignReview;
    let hex = presets::paper_hexarotor();
    let kd = hex.aero().rotor_drag;
    let f = DesignReview::with_rotor_drag(&hex, "preset", None, Some(kd)).unwrap().figures;
    assert_eq!(f.needs_yaw_given_up, Some(vec![true; 6]));
    for (k, (w, r)) in
        f.acai_after_loss_without_yaw.unwrap().iter().zip(f.spin_rate_at_hover_rad_s.unwrap()).enumerate()
    {
        assert!((w - 9.2705).abs() < 1e-4, "rotor {}: {w}", k + 1);
        let sign = if k % 2 == 0 { -1.0 } else { 1.0 };
        assert!((r.unwrap() - sign * 1.011).abs() < 1e-3, "rotor {}: {r:?}", k + 1);
    }
    let plain = DesignReview::new(&hex, "preset", None).unwrap().figures;
    assert_eq!(plain.spin_rate_at_hover_rad_s, Some(vec![None; 6]));
    let x8 = presets::by_name("x8-octorotor").unwrap();
    let f = DesignReview::with_rotor_drag(&x8, "preset", None, Some(kd)).unwrap().figures;
    assert_eq!(f.needs_yaw_given_up, Some(vec![false; 8]));
    assert_eq!(f.spin_rate_at_hover_rad_s, Some(vec![None; 8]));
}

/// The snap to 0 belongs only to the switch to the reduced law: without rotor drag the
/// reduced law is never chosen (nothing damps the spin), so a near-complete loss is
/// installed as refined. Rotor 1 of the paper octorotor at α = 0.03, hover: the installed
/// factor is within 0.01 of 0.03, not 0.
#[test]
fn a_near_complete_loss_under_the_full_law_is_installed_as_refined() {
    let p = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/complete-loss-hover.toml");
    let overrides = [
        ("airframe".to_string(), "paper-octorotor".to_string()),
        ("aero.enabled".into(), "false".into()),
        ("duration".into(), "14.0".into()),
    ];
    let s = Scenario::load_with_overrides(p.to_str().unwrap(), &overrides).unwrap();
    let row = run_one(&s, "", &spec(0, 0.03, 10.0, 7), true).unwrap();
    assert!(!row.diverged, "{row:?}");
    assert_eq!((row.verdict.isolated_rotor, row.verdict.declarations), (Some(0), 1), "{row:?}");
    let installed = row.verdict.alpha_hat.unwrap();
    assert!((installed - 0.03).abs() < 0.01, "installed {installed}");
}
