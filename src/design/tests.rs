use super::*;
use crate::airframe::presets;

fn flat(n: usize) -> Vec<Tilt> {
    vec![Tilt::default(); n]
}

/// The paper hexarotor has the 12 symmetries of the regular hexagon; its 64 spin
/// assignments fall into 8 classes under them (a mirror reversing every spin) and the
/// global reversal, as counted by hand below.
#[test]
fn hexarotor_symmetries_and_spin_classes() {
    let base = presets::paper_hexarotor();
    let syms = symmetries(&base);
    assert_eq!(syms.len(), 12);
    assert_eq!(syms.iter().filter(|s| s.reflection).count(), 6);
    let classes = canonical_spin_classes(6, &syms);
    // Classes by ccw count k (up to reversal k ↔ 6−k): k=0: 1; k=1: 1; k=2: 3 (adjacent,
    // one apart, opposite); k=3: 3 (PPPNNN, PPNPNN, PNPNPN).
    assert_eq!(classes.len(), 8, "{classes:?}");
}

/// Every objective is invariant under the symmetries: each of the 64 assignments scores
/// what its class representative scores (flat frame).
#[test]
fn spin_classes_cover_every_assignment_with_the_same_score() {
    let base = presets::paper_hexarotor();
    let syms = symmetries(&base);
    let classes = canonical_spin_classes(6, &syms);
    let ev = Evaluator::new(&base, None, 0.0).unwrap();
    let class_scores: Vec<Score> = classes.iter().map(|s| ev.score(s, &flat(6))).collect();
    for bits in 0..64u32 {
        let spins: Vec<Spin> = (0..6).map(|i| if bits >> i & 1 == 1 { Spin::Ccw } else { Spin::Cw }).collect();
        let s = ev.score(&spins, &flat(6));
        assert!(
            class_scores
                .iter()
                .any(|c| (c.worst - s.worst).abs() <= 1e-9 && (c.without_yaw - s.without_yaw).abs() <= 1e-9),
            "{bits:06b}: {s:?}"
        );
    }
}

/// The tilted axis is a unit vector with the stated components, a fixed point of the
/// airframe's normalisation.
#[test]
fn tilted_axis_components() {
    let p = Vector3::new(0.0, 0.45, 0.0); // rotor at 90°: e_r = y, e_t = −x
    let t = Tilt { arm: 0.3, tangent: 0.2 };
    let a = tilted_axis(&p, t);
    assert!((a.norm() - 1.0).abs() < 1e-15);
    assert!((a.x - (-(0.3f64).sin())).abs() < 1e-15, "{a:?}");
    assert!((a.y - 0.2f64.sin() * 0.3f64.cos()).abs() < 1e-15, "{a:?}");
    assert!((a.z + 0.3f64.cos() * 0.2f64.cos()).abs() < 1e-15, "{a:?}");
    assert_eq!((a / a.amax()).normalize(), a);
}

/// Signed bounds: the lower bound is −f times the upper.
#[test]
fn signed_limits_reach_down_to_minus_f_max() {
    let l = signed_limits(&[[0.0, 4.0], [1.0, 9.0]], Some(0.25));
    assert_eq!(l, vec![[-1.0, 4.0], [-2.25, 9.0]]);
    assert_eq!(signed_limits(&[[0.0, 4.0]], None), vec![[0.0, 4.0]]);
}

/// The hover allocation of the flat hexarotor is uniform `m g / (6 k_t)` and its efficiency 1.
#[test]
fn flat_hover_allocation_is_uniform() {
    let base = presets::paper_hexarotor();
    let g = acai::hover_wrench(presets::MASS_KG);
    let w = hover_allocation(&base.allocation_matrix(), &g).unwrap();
    let each = g[3] / (6.0 * presets::THRUST_COEFFICIENT);
    for x in &w {
        assert!((x - each).abs() <= 1e-9 * each, "{w:?}");
    }
    let o = objectives(&base, None).unwrap();
    assert!((o.efficiency - 1.0).abs() < 1e-12);
    assert!((o.hover_speed_margin - (1.0 - each.sqrt() / presets::MAX_SPEED)).abs() < 1e-12);
}

/// A shared tilt θ about the arm costs 1/cos θ in thrust.
#[test]
fn uniform_tilt_costs_one_over_cos() {
    let base = presets::paper_hexarotor();
    let spins: Vec<Spin> = base.rotors().iter().map(|r| r.spin).collect();
    let th = 20f64.to_radians();
    let tilts: Vec<Tilt> = spins.iter().map(|s| Tilt { arm: s.sign() * th, tangent: 0.0 }).collect();
    let a = build_airframe(&base, "t", &spins, &tilts).unwrap();
    let o = objectives(&a, None).unwrap();
    assert!((o.thrust_per_weight - 1.0 / th.cos()).abs() < 1e-9, "{}", o.thrust_per_weight);
}

#[test]
fn pareto_keeps_the_non_dominated() {
    let pts = [(0.1, 1.0), (0.0, 1.0), (0.3, 0.9), (0.2, 0.8), (0.5, 0.7), (0.5, 0.6)];
    assert_eq!(pareto(&pts), vec![0, 2, 4]);
}

#[test]
fn bad_settings_are_refused_naming_them() {
    let mut s = DesignSpace::new(presets::paper_hexarotor());
    s.tilt_max_deg = 0.0;
    assert!(search(&s, &|_, _| {}).unwrap_err().to_string().contains("`tilt-max`"));
    let mut s = DesignSpace::new(presets::paper_hexarotor());
    s.reversible = Some(1.5);
    assert!(search(&s, &|_, _| {}).unwrap_err().to_string().contains("`reversible`"));
    let mut s = DesignSpace::new(presets::paper_hexarotor());
    s.min_efficiency = -0.1;
    assert!(search(&s, &|_, _| {}).unwrap_err().to_string().contains("`min-efficiency`"));
}
