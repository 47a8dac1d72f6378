//! `rotor-ftc paper [--out DIR]`: the paper's two cases, each with and without the
//! fault-tolerant loop, on two threads; each run's outputs in a subfolder, then
//! `report.md` (figures and the claims tables) and `report.json`.

use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::atomic::Ordering;
use std::time::Duration;

use clap::Args;

use super::CliResult;
use rotor_ftc::files::{Inputs, OutputDir};
use rotor_ftc::ftc::paper::{self, Progress, CASES};
use rotor_ftc::isolation::detector::DetectorKind;

/// Arguments of `rotor-ftc paper`.
#[derive(Debug, Args)]
pub struct PaperArgs {
    /// Output directory.
    #[arg(long, default_value = "out/paper")]
    pub out: PathBuf,
    /// Write into output folders even if they hold files rotor-ftc did not write.
    #[arg(long)]
    pub force: bool,
}

/// Run `paper`.
pub fn run(args: &PaperArgs) -> CliResult {
    // Checked before the four runs: lock, foreign files, writable.
    let dir = OutputDir::prepare_for(&args.out, "paper", Inputs::default(), args.force)?;
    let progress = Progress::default();
    let done = std::sync::atomic::AtomicBool::new(false);
    let result = std::thread::scope(|scope| {
        scope.spawn(|| {
            let labels = ["case1 paper", "case1 no-ftc", "case2 paper", "case2 no-ftc"];
            while !done.load(Ordering::Relaxed) {
                std::thread::sleep(Duration::from_millis(200));
                let parts: Vec<String> = labels
                    .iter()
                    .zip(&progress.millis)
                    .map(|(l, m)| format!("{l} {:5.1} s", m.load(Ordering::Relaxed) as f64 / 1000.0))
                    .collect();
                super::progress(&format!("paper: {}", parts.join(" | ")));
            }
        });
        let r = paper::run_all_into(dir, 2, &progress, args.force);
        done.store(true, Ordering::Relaxed);
        r
    });
    super::end_progress();
    let (report, written) = result?;
    for c in &report.cases {
        let w = &c.with_ftc;
        let o = &c.without_ftc;
        say!(
            "{}: isolated {} (latency {} s), alpha_hat {}, RMSE after fault {} m with FTC / {} m without, stable {} / {}",
            c.case,
            w.isolated_rotor.map_or("none".into(), |r| format!("rotor {r}")),
            w.detection_latency_s.map_or("—".into(), |l| format!("{l:.3}")),
            w.alpha_hat_running.map_or("—".into(), |(m, s)| format!("{m:.3} ± {s:.3}")),
            w.rmse_after_fault_m.map_or("—".into(), |e| format!("{e:.3}")),
            o.rmse_after_fault_m.map_or("—".into(), |e| format!("{e:.3}")),
            w.stable,
            o.stable,
        );
    }
    for (c, r) in CASES.iter().zip(&report.cases) {
        let default = r.default_decision.as_deref().and_then(DetectorKind::from_name).unwrap_or(DetectorKind::Paper);
        for decision in paper::run_decisions(default) {
            say!("wrote {}", args.out.join(paper::run_folder(c, decision)).display());
        }
    }
    for p in written {
        say!("wrote {}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}
