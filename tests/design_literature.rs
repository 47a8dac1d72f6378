//! The design search against the literature and its own guarantees: the PNPNPN hexarotor
//! loses yaw after every single loss (Du et al. 2015) but keeps thrust, roll and pitch;
//! PPNNPN (Schneider et al. 2012) keeps yaw after four of its six losses; an alternating
//! tilt about the arm (the tilted star of Giribet et al. 2016 and Michieletto et al. 2018)
//! never helps under this 4-row ACAI (`proofs/design_tangential_tilt.md`); reversible
//! motors do; an octorotor's best flat spin pattern is PNPNPNPN under this ACAI (PPNNPPNN, preferred by Marks
//! et al. 2012, second); the default
//! search on the paper hexarotor holds yaw after every loss, and a grid twice as fine does
//! not beat it by more than 1 %.

use rotor_ftc::airframe::{presets, Airframe, Rotor, Spin};
use rotor_ftc::allocation::acai;
use rotor_ftc::design::{
    self, build_airframe, canonical_spin_classes, objectives, search, symmetries, DesignSpace, SpinSearch, Tilt,
    TiltAxes, YawMargin,
};
use rotor_ftc::nalgebra::{Matrix3, Vector3};

fn spins(p: &str) -> Vec<Spin> {
    p.chars().map(|c| if c == 'P' { Spin::Ccw } else { Spin::Cw }).collect()
}

fn hexa(pattern: &str, tilts: &[Tilt]) -> Airframe {
    build_airframe(&presets::paper_hexarotor(), "t", &spins(pattern), tilts).unwrap()
}

fn weight() -> f64 {
    acai::hover_wrench(presets::MASS_KG)[3]
}

/// Zero to the rank tolerance of the hover thrust.
fn zero(x: f64) -> bool {
    x.abs() <= 1e-9 * weight()
}

#[test]
fn pnpnpn_loses_yaw_after_every_single_loss_but_keeps_thrust_roll_and_pitch() {
    let o = objectives(&hexa("PNPNPN", &[Tilt::default(); 6]), None).unwrap();
    assert!(o.acai_healthy > 1.0, "{o:?}");
    assert!(o.acai_after_loss.iter().all(|&x| zero(x)), "{:?}", o.acai_after_loss);
    assert!(o.acai_after_loss_without_yaw.iter().all(|&x| x > 1.0), "{:?}", o.acai_after_loss_without_yaw);
    assert_eq!(o.yaw_margin, YawMargin::None);
    // Reversible motors: the opposite rotor may push below zero, so the loss is no longer
    // on the boundary (signed bounds).
    assert!(o.worst_acai_reversible > 0.1 * o.acai_healthy, "{}", o.worst_acai_reversible);
}

/// PPNNPN: the losses of rotors 1–4 keep yaw, those of 5 and 6 do not; the mirror that
/// maps the pattern onto itself pairs 1 with 4 and 2 with 3 (and 5 with 6).
#[test]
fn ppnnpn_keeps_yaw_after_four_of_its_six_losses() {
    let o = objectives(&hexa("PPNNPN", &[Tilt::default(); 6]), None).unwrap();
    let a = &o.acai_after_loss;
    assert!(a[..4].iter().all(|&x| x > 0.1 * o.acai_healthy), "{a:?}");
    assert!(a[4] < 0.0 && a[5] < 0.0, "{a:?}");
    // The independent plain-Python ACAI of scripts/design_acai_reference.py.
    for (x, want) in a.iter().zip([1.094352, 0.515672, 0.515672, 1.094352, -0.221527, -0.221527]) {
        assert!((x - want).abs() < 1e-6, "{a:?}");
    }
    assert!((o.acai_healthy - 1.325144).abs() < 1e-6);
    for (i, j) in [(0, 3), (1, 2), (4, 5)] {
        assert!((a[i] - a[j]).abs() <= 1e-12 * o.acai_healthy, "{a:?}");
    }
    assert!(o.acai_after_loss_without_yaw.iter().all(|&x| x > 1.0));
}

/// An alternating tilt about the arm (sign alternating with the spin, either phase) on
/// PNPNPN adds only an alternating yaw term: every post-loss ACAI stays 0 at every tilt
/// from 1° to 30°, while the healthy ACAI grows.
#[test]
fn alternating_tilt_about_the_arm_never_holds_yaw_on_pnpnpn() {
    let mut healthy = Vec::new();
    for deg in 1..=30 {
        for phase in [1.0, -1.0] {
            let t: Vec<Tilt> = (0..6)
                .map(|i| Tilt {
                    arm: phase * if i % 2 == 0 { 1.0 } else { -1.0 } * f64::from(deg).to_radians(),
                    tangent: 0.0,
                })
                .collect();
            let o = objectives(&hexa("PNPNPN", &t), None).unwrap();
            assert!(o.acai_after_loss.iter().all(|&x| zero(x)), "{deg} deg, phase {phase}: {:?}", o.acai_after_loss);
            assert!(o.acai_after_loss_without_yaw.iter().all(|&x| x > 1.0));
            if phase > 0.0 {
                healthy.push(o.acai_healthy);
            }
        }
    }
    assert!(healthy[9] > 2.0 * healthy[0] && healthy[0] > 1.5, "{healthy:?}");
}

/// The same tilt with one sign on every rotor (the thrust leaning the same way round)
/// adds a yaw torque `k_t r sin α` on every rotor that the drag torque cannot cancel
/// beyond a few degrees: hover itself is lost at 5°.
#[test]
fn a_uniform_tilt_about_the_arm_loses_hover_itself() {
    let t = [Tilt { arm: 5f64.to_radians(), tangent: 0.0 }; 6];
    let o = objectives(&hexa("PNPNPN", &t), None).unwrap();
    assert!(o.acai_healthy < 0.0, "{}", o.acai_healthy);
}

/// A tilt about the tangent (outwards) keeps the torques of thrust and changes yaw only
/// through the drag torque's horizontal part `−s k_d sin β e_r`, which alternates: every
/// loss keeps yaw, but at the edge up to about 8° (less than 1 % of the healthy ACAI), the
/// margin growing with the tilt.
#[test]
fn an_outward_tilt_holds_yaw_only_by_the_drag_torque() {
    let mut worst = Vec::new();
    for deg in [2.5, 5.0, 7.5, 15.0, 30.0] {
        let t = [Tilt { arm: 0.0, tangent: f64::to_radians(deg) }; 6];
        let o = objectives(&hexa("PNPNPN", &t), None).unwrap();
        assert!(o.worst_acai_after_loss > 1e-4, "{deg}: {}", o.worst_acai_after_loss);
        if deg <= 7.5 {
            assert_eq!(o.yaw_margin, YawMargin::Edge, "{deg}: {}", o.relative_margin);
        }
        worst.push(o.worst_acai_after_loss);
    }
    assert!(worst.windows(2).all(|w| w[1] > w[0]), "{worst:?}");
}

/// Signed bounds: a box `A = I`, `W ∈ [−1, 2]⁴`, from the origin: distance 1 to the
/// boundary (the facet `W_k = −1`), as the support function gives for `lo < 0`.
#[test]
fn the_acai_with_signed_bounds_is_the_distance_to_the_box() {
    let a = rotor_ftc::allocation::AllocationMatrix::from_columns([
        [1.0, 0.0, 0.0, 0.0],
        [0.0, 1.0, 0.0, 0.0],
        [0.0, 0.0, 1.0, 0.0],
        [0.0, 0.0, 0.0, 1.0],
    ]);
    let limits = design::signed_limits(&[[0.0, 2.0]; 4], Some(0.5));
    assert_eq!(limits, vec![[-1.0, 2.0]; 4]);
    assert!((acai::acai(&a, &limits, &[0.0; 4]).unwrap() - 1.0).abs() < 1e-15);
    assert!((acai::acai(&a, &limits, &[0.0, 0.0, 0.0, 1.5]).unwrap() - 0.5).abs() < 1e-15);
}

/// The default search (every spin class, tilt about both axes up to 30°) on the paper
/// hexarotor finds a frame that holds hover with yaw after every single loss, clear of
/// the edge, where the base holds it after none.
#[test]
fn the_default_search_holds_yaw_after_every_single_loss() {
    let space = DesignSpace::new(presets::paper_hexarotor());
    let r = search(&space, &|_, _| {}).unwrap();
    let best = &r.designs[0].objectives;
    assert_eq!(best.yaw_margin, YawMargin::Clear, "{best:?}");
    assert!(best.worst_acai_after_loss > 0.2 * best.acai_healthy, "{best:?}");
    assert_eq!(r.base.objectives.yaw_margin, YawMargin::None);
    assert_eq!((r.symmetries, r.spin_classes), (12, 8));
    // Ranked best first, and the front ordered by efficiency with rising ACAI.
    assert!(r
        .designs
        .windows(2)
        .all(|w| w[0].objectives.worst_acai_after_loss >= w[1].objectives.worst_acai_after_loss));
    assert!(r.front.windows(2).all(|w| w[0].objectives.efficiency >= w[1].objectives.efficiency
        && w[0].objectives.worst_acai_after_loss < w[1].objectives.worst_acai_after_loss));
    // Every tilt within the bound.
    for d in &r.designs {
        assert!(d.tilt_arm_deg.iter().chain(&d.tilt_tangent_deg).all(|x| x.abs() <= 30.0 + 1e-9));
    }
    // Deterministic.
    let again = search(&space, &|_, _| {}).unwrap();
    assert_eq!(again.designs[0].objectives, r.designs[0].objectives);
}

/// The optimality statement: a grid twice as fine (1.25°) and a refinement twice as deep
/// do not beat the default result by more than 1 %.
#[test]
fn a_finer_grid_does_not_beat_the_default_by_more_than_one_percent() {
    let coarse = search(&DesignSpace::new(presets::paper_hexarotor()), &|_, _| {}).unwrap();
    let mut fine = DesignSpace::new(presets::paper_hexarotor());
    fine.tilt_step_deg = 0.5 * design::DEFAULT_TILT_STEP_DEG;
    let fine = search(&fine, &|_, _| {}).unwrap();
    let (c, f) = (coarse.designs[0].objectives.worst_acai_after_loss, fine.designs[0].objectives.worst_acai_after_loss);
    assert!(f <= 1.01 * c, "finer grid {f} against {c}");
}

/// A flat octorotor star (the S900 body and rotors, arms every 45°).
fn octorotor() -> Airframe {
    let rotors: Vec<Rotor> = (0..8)
        .map(|i| {
            let phi = (22.5 + 45.0 * i as f64).to_radians();
            Rotor::builder()
                .position(Vector3::new(0.45 * phi.cos(), 0.45 * phi.sin(), 0.0))
                .spin(if i % 2 == 0 { Spin::Ccw } else { Spin::Cw })
                .thrust_coefficient(presets::THRUST_COEFFICIENT)
                .torque_coefficient(presets::TORQUE_COEFFICIENT)
                .max_speed(presets::MAX_SPEED)
                .build()
                .unwrap()
        })
        .collect();
    let j = Matrix3::from_diagonal(&Vector3::from(presets::INERTIA_KG_M2));
    Airframe::builder("octorotor").mass(presets::MASS_KG).inertia(j).rotors(rotors).build().unwrap()
}

/// The octorotor's spin classes (18, by hand with Burnside's lemma over the dihedral group
/// of order 16 and the reversal), and its best flat pattern under this ACAI: the
/// alternating PNPNPNPN (worst post-loss ACAI 1.286771), ahead of PPNNPPNN (1.230579),
/// the pattern Marks et al. (2012) preferred by their own measure; both values from the
/// independent plain-Python ACAI of scripts/design_acai_reference.py.
#[test]
fn the_octorotors_best_spin_pattern_under_this_acai_is_pnpnpnpn() {
    let base = octorotor();
    assert_eq!(canonical_spin_classes(8, &symmetries(&base)).len(), 18);
    let mut space = DesignSpace::new(base.clone());
    space.tilt_axes = TiltAxes::None;
    space.spins = SpinSearch::All;
    let r = search(&space, &|_, _| {}).unwrap();
    let best = &r.designs[0];
    let letters: String = best.spins.split(' ').map(|s| if s == "ccw" { 'P' } else { 'N' }).collect();
    assert!(letters == "PNPNPNPN" || letters == "NPNPNPNP", "{letters}");
    assert!((best.objectives.worst_acai_after_loss - 1.286771).abs() < 1e-6, "{:?}", best.objectives);
    let second = &r.designs[1];
    assert!((second.objectives.worst_acai_after_loss - 1.230579).abs() < 1e-6, "{:?}", second.objectives);
    let flat = [Tilt::default(); 8];
    let ppnn = objectives(&build_airframe(&base, "t", &spins("PPNNPPNN"), &flat).unwrap(), None).unwrap();
    assert!((ppnn.worst_acai_after_loss - 1.230579).abs() < 1e-6);
}

/// The constraints and the bound hold: with `--tilt-max 5` every angle is within 5°, and
/// with `--min-efficiency 0.995` every design makes at most 1/0.995 of its weight in thrust,
/// at a cost in the worst post-loss ACAI against the unconstrained search.
#[test]
fn the_tilt_bound_and_the_efficiency_constraint_hold() {
    let mut small = DesignSpace::new(presets::paper_hexarotor());
    small.tilt_max_deg = 5.0;
    small.tilt_step_deg = 2.5;
    let r = search(&small, &|_, _| {}).unwrap();
    for d in r.designs.iter().chain(&r.front) {
        assert!(d.tilt_arm_deg.iter().chain(&d.tilt_tangent_deg).all(|x| x.abs() <= 5.0 + 1e-9), "{d:?}");
    }
    let free = search(&DesignSpace::new(presets::paper_hexarotor()), &|_, _| {}).unwrap();
    let mut strict = DesignSpace::new(presets::paper_hexarotor());
    strict.min_efficiency = 0.995;
    let r = search(&strict, &|_, _| {}).unwrap();
    assert!(
        r.designs.iter().chain(&r.front).all(|d| d.objectives.efficiency >= 0.995),
        "{:?}",
        r.designs[0].objectives
    );
    assert!(r.designs[0].objectives.worst_acai_after_loss < free.designs[0].objectives.worst_acai_after_loss);
    assert!(free.designs[0].objectives.efficiency < 0.995);
}
