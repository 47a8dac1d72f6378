//! Campaign throughput on one core: one case-1 run of the grid as `rotor-ftc campaign`
//! flies it (`Campaign::run`: scenario clone, loop construction, 40 s at 1 kHz with FTC,
//! the row), for a loss that is survived (α = 0.3) and one that diverges (α = 0, the
//! run stops at 50 m). The throughput goal, 1 000 case-1 runs in 40 s on 2 cores, needs
//! ≤ 80 ms of one core per run on average (`docs/src/campaigns.md`, "Throughput": the whole
//! campaign measured with `--jobs 1` and `--jobs 2`).

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use rotor_ftc::campaign::grid::{GridFault, RunSpec};
use rotor_ftc::campaign::{Campaign, CampaignSpec};

fn campaign(c: &mut Criterion) {
    let spec = CampaignSpec {
        scenario: "paper-case1".into(),
        sweeps: Vec::new(),
        rotors: "1".into(),
        alphas: "0.3".into(),
        onsets: None,
        seeds: "1:1".into(),
        ftc: true,
    };
    let plan = Campaign::plan(&spec).expect("the built-in scenario plans");
    let mut group = c.benchmark_group("campaign");
    group.sample_size(10);
    for (name, alpha) in [("case1_run_alpha_0.3", 0.3), ("case1_run_alpha_0", 0.0)] {
        let run = RunSpec { settings: 0, seed: 1, fault: Some(GridFault { rotor: 0, alpha, onset: 10.0 }) };
        group.bench_function(name, |b| b.iter(|| black_box(plan.run(&run).expect("runs").max_err_m)));
    }
    group.finish();
}

criterion_group!(benches, campaign);
criterion_main!(benches);
