//! The H∞ guarantee, eq. (9), measured on the discrete identifier.
//!
//! System (6) + (8) as the filter sees it: `ẋ = a(t) χ + b + d_p`, `χ̇ = K d_χ`,
//! `y_k = x(t_k) + d_{m,k}`, with `a(t) = a(R(t))` from a tumbling attitude and
//! `KKᵀ = 10 I` (so `K = √10 I`). Discrete versions of the norms of eq. (9), with
//! `h = 1 ms` and `N` steps:
//!
//! - numerator `Σ_{k=1..N} h e_kᵀ Q_k e_k`, `e_k = χ(t_k) − χ̂_k`, `Q_k` the weight at `t_k`
//!   (the paper's `Q = Σ₂ᵀΣ₁⁻²Σ₂`, or a constant `Q`);
//! - `‖d_p‖²`, `‖d_χ‖²`: exact integrals of the piecewise-constant signals (blocks of
//!   `h`); `‖d_m‖² = Σ_{k=1..N} h |d_{m,k}|²` (the sampled noise held over each step);
//! - `|x₀ − x̂₀|²_{P₀}` with `x̂₀ = y₀` (so `x₀ − x̂₀ = −d_{m,0}`), `|χ₀ − χ̂₀|²_{Q₀}`.
//!
//! The truth is integrated with RK4 on 10 sub-steps per sample, independently of the
//! identifier. The ratio must not exceed `γ²`.

mod identification_support;

use identification_support::hexarotor_model;
use nalgebra::{Matrix4, Vector3, Vector4, Vector6};
use proptest::prelude::*;
use rotor_ftc::geometry::exp_so3;
use rotor_ftc::identification::estimator::implicit_step;
use rotor_ftc::identification::{ChiWeight, RiccatiParams, StructuredRiccati, GRAVITY};

const H: f64 = 1e-3;

#[derive(Debug, Clone)]
struct Case {
    /// Attitude rates (rad/s) of the tumbling R(t).
    spin: [f64; 3],
    /// True initial state x₀ and its difference to nothing (x̂₀ = y₀).
    x0: [f64; 6],
    /// χ₀ − χ̂₀ (χ̂₀ = hover trim).
    chi_error: [f64; 4],
    /// Piecewise-constant disturbances, one value per block of `block` steps.
    dp: Vec<[f64; 6]>,
    dm: Vec<[f64; 6]>,
    dchi: Vec<[f64; 4]>,
    block: usize,
}

fn ratio(case: &Case, params: RiccatiParams) -> f64 {
    let model = hexarotor_model();
    let k_gain = params.kkt[(0, 0)].sqrt();
    let rot = |t: f64| exp_so3(&(Vector3::from(case.spin) * t + Vector3::new(0.1, -0.2, 0.3)));
    let b = Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, GRAVITY);
    let blocks = case.dp.len();
    let steps = blocks * case.block;
    let hover = model.hover_wrench();
    let chi_hat0 = hover;
    let mut chi = hover + Vector4::from(case.chi_error);
    let mut x = Vector6::from(case.x0);
    let dm = |k: usize| Vector6::from(case.dm[(k / case.block).min(blocks - 1)]);
    let y0 = x + dm(0);
    let (mut x_hat, mut chi_hat) = (y0, chi_hat0);
    let mut riccati = StructuredRiccati::new(params).unwrap();
    let q0 = params.q0;
    let dx0 = x - x_hat;
    let dchi0 = chi - chi_hat;
    let mut denominator = (dx0.transpose() * params.p0 * dx0)[0] + (dchi0.transpose() * q0 * dchi0)[0];
    let mut numerator = 0.0;
    for k in 0..steps {
        let (t0, t1) = (k as f64 * H, (k + 1) as f64 * H);
        let blk = k / case.block;
        let (dp, dc) = (Vector6::from(case.dp[blk]), Vector4::from(case.dchi[blk]));
        // Truth: RK4 on (x, χ) with 10 sub-steps.
        let f = |t: f64, x: &Vector6<f64>, c: &Vector4<f64>| {
            let _ = x;
            (model.regressor(&rot(t)).apply(c) + b + dp, dc * k_gain)
        };
        let hs = H / 10.0;
        for j in 0..10 {
            let t = t0 + j as f64 * hs;
            let (k1x, k1c) = f(t, &x, &chi);
            let (k2x, k2c) = f(t + hs / 2.0, &(x + k1x * hs / 2.0), &(chi + k1c * hs / 2.0));
            let (k3x, k3c) = f(t + hs / 2.0, &(x + k2x * hs / 2.0), &(chi + k2c * hs / 2.0));
            let (k4x, k4c) = f(t + hs, &(x + k3x * hs), &(chi + k3c * hs));
            x += (k1x + (k2x + k3x) * 2.0 + k4x) * (hs / 6.0);
            chi += (k1c + (k2c + k3c) * 2.0 + k4c) * (hs / 6.0);
        }
        let noise = dm(k + 1);
        let y = x + noise;
        denominator += H * (dp.norm_squared() + dc.norm_squared() + noise.norm_squared());
        // Identifier: Riccati step, then the implicit estimator step.
        let (a0, a1) = (model.regressor(&rot(t0)), model.regressor(&rot(t1)));
        riccati.step(H, &a0, &a1).unwrap();
        let (nx, nc) = implicit_step(&riccati, H, &a0.lerp(&a1, 0.5), &b, &y, &x_hat, &chi_hat).unwrap();
        x_hat = nx;
        chi_hat = nc;
        let e = chi - chi_hat;
        numerator += H * (e.transpose() * riccati.chi_weight() * e)[0];
    }
    numerator / denominator
}

fn vec_strategy<const N: usize>(amp: f64) -> impl Strategy<Value = [f64; N]> {
    prop::collection::vec(-amp..amp, N).prop_map(|v| {
        let mut a = [0.0; N];
        a.copy_from_slice(&v);
        a
    })
}

fn case_strategy() -> impl Strategy<Value = Case> {
    let blocks = 20usize;
    (
        vec_strategy::<3>(1.0),
        vec_strategy::<6>(2.0),
        vec_strategy::<4>(5.0),
        (0.0f64..1.0, 0.0f64..1.0, 0.0f64..1.0),
        prop::collection::vec(vec_strategy::<6>(1.0), blocks),
        prop::collection::vec(vec_strategy::<6>(1.0), blocks),
        prop::collection::vec(vec_strategy::<4>(1.0), blocks),
        1usize..50,
    )
        .prop_map(|(spin, x0, chi_error, (sp, sm, sc), dp, dm, dchi, block)| {
            // Random overall size per disturbance class, some nearly switched off.
            let scale6 = |v: Vec<[f64; 6]>, s: f64| v.into_iter().map(|a| a.map(|x| x * s * s)).collect();
            let scale4 = |v: Vec<[f64; 4]>, s: f64| v.into_iter().map(|a| a.map(|x| x * s * s)).collect();
            Case { spin, x0, chi_error, dp: scale6(dp, sp), dm: scale6(dm, sm), dchi: scale4(dchi, sc), block }
        })
}

#[test]
fn initial_wrench_error_alone() {
    // No disturbance at all: only |χ₀ − χ̂₀|²_{Q₀} in the denominator, the hardest
    // case for the paper's tiny Q₀ = 3e-7 I.
    let case = Case {
        spin: [0.3, -0.2, 0.5],
        x0: [0.0; 6],
        chi_error: [0.5, -0.3, 0.2, 5.0],
        dp: vec![[0.0; 6]; 20],
        dm: vec![[0.0; 6]; 20],
        dchi: vec![[0.0; 4]; 20],
        block: 50,
    };
    let r = ratio(&case, RiccatiParams::default());
    eprintln!("eq. (9) ratio with only an initial wrench error: {r:.4}");
    assert!(r <= 1.0, "ratio {r}");
}

proptest! {
    #![proptest_config(rotor_ftc::proptest::config(24))]

    #[test]
    fn paper_weight_bound_holds_for_bounded_disturbances(case in case_strategy()) {
        let r = ratio(&case, RiccatiParams::default());
        eprintln!("paper Q, gamma = 1: ratio {r:.4e}");
        prop_assert!(r <= 1.0, "ratio {} > gamma^2 = 1", r);
    }

    #[test]
    fn constant_weight_bound_holds_for_bounded_disturbances(case in case_strategy()) {
        let params = RiccatiParams {
            q0: Matrix4::identity(),
            weight: ChiWeight::Constant(Matrix4::from_diagonal(&[0.02, 0.02, 0.05, 1e-3].into())),
            ..RiccatiParams::default()
        };
        let r = ratio(&case, params);
        eprintln!("constant Q, gamma = 1: ratio {r:.4e}");
        prop_assert!(r <= 1.0, "ratio {} > gamma^2 = 1", r);
    }
}
