//! `rotor-ftc design BASE [--spins all|keep] [--tilt none|arm|tangent|both]
//! [--tilt-pattern alternating|per-rotor] [--tilt-max DEG] [--tilt-step DEG] [--no-refine]
//! [--reversible F] [--min-efficiency E] [--top N] [--write K] [--out DIR] [--force]
//! [--json] [--jobs J]`: search spin pattern, rotor tilt and reversible motors on the
//! arms of BASE for the best worst-case control after any single loss
//! (`rotor_ftc::design`). Prints the ranked table and the Pareto front (worst post-loss
//! ACAI with yaw against hover efficiency), writes the best designs as airframe files
//! `design-K.toml` that `check` reads, `front.svg` and `design.json` into `--out`.
//! Exit 0 when the best design holds hover with yaw after every single loss, 1 when none
//! does, 2 bad input.

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, ValueEnum};
use rotor_ftc::airframe::{file, Airframe};
use rotor_ftc::design::{self, figure, Design, DesignSpace, SearchReport, SpinSearch, TiltAxes, TiltPattern};
use rotor_ftc::files::{Inputs, OutputDir};
use serde::Serialize;

use super::{CliError, CliResult};

/// The command whose folders `design` writes.
pub const KIND: &str = "design";
/// The most worker threads `--jobs` may ask for.
pub const MAX_JOBS: usize = 1024;

/// `--spins`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SpinsArg {
    /// Every assignment, one per symmetry class.
    All,
    /// The base's spins.
    Keep,
}

/// `--tilt`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum TiltArg {
    /// No tilt.
    None,
    /// About the arm.
    Arm,
    /// About the tangent.
    Tangent,
    /// Both.
    Both,
}

/// `--tilt-pattern`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PatternArg {
    /// One shared magnitude, alternating sign.
    Alternating,
    /// Every sign pattern, per-rotor refinement.
    PerRotor,
}

/// Arguments of `rotor-ftc design`.
#[derive(Debug, Args)]
pub struct DesignArgs {
    /// A preset name or an airframe file: its arm positions, k_t, k_d, mass and speed
    /// limits are kept.
    pub base: String,
    /// Spin patterns searched.
    #[arg(long, value_enum, default_value = "all")]
    pub spins: SpinsArg,
    /// Tilt axes searched.
    #[arg(long, value_enum, default_value = "both")]
    pub tilt: TiltArg,
    /// Tilt sign patterns.
    #[arg(long, value_enum, default_value = "per-rotor")]
    pub tilt_pattern: PatternArg,
    /// The largest tilt, degrees.
    #[arg(long, value_name = "DEG", default_value_t = design::DEFAULT_TILT_MAX_DEG)]
    pub tilt_max: f64,
    /// The grid step of the tilt magnitude, degrees.
    #[arg(long, value_name = "DEG", default_value_t = design::DEFAULT_TILT_STEP_DEG)]
    pub tilt_step: f64,
    /// Skip the local refinement of the best grid points.
    #[arg(long)]
    pub no_refine: bool,
    /// How many of the best distinct grid points the refinement starts from.
    #[arg(long, value_name = "N", default_value_t = design::REFINED)]
    pub refine_starts: usize,
    /// Reversible motors: thrust down to -F times the maximum (0 < F <= 1).
    #[arg(long, value_name = "F")]
    pub reversible: Option<f64>,
    /// The least hover efficiency, weight / thrust needed (0 to 1).
    #[arg(long, value_name = "E", default_value_t = 0.0)]
    pub min_efficiency: f64,
    /// Ranked designs shown.
    #[arg(long, value_name = "N", default_value_t = design::DEFAULT_KEEP)]
    pub top: usize,
    /// The best K designs written as airframe files.
    #[arg(long, value_name = "K", default_value_t = 3)]
    pub write: usize,
    /// The output folder.
    #[arg(long, value_name = "DIR", default_value = "out/design")]
    pub out: PathBuf,
    /// Write into a folder that holds files rotor-ftc did not write.
    #[arg(long)]
    pub force: bool,
    /// Print one JSON object instead of the tables.
    #[arg(long)]
    pub json: bool,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
}

#[derive(Serialize)]
struct JsonOut<'a> {
    base_name: &'a str,
    seconds: f64,
    written: Vec<String>,
    #[serde(flatten)]
    report: &'a SearchReport,
}

/// Run `design`.
pub fn run(args: &DesignArgs) -> CliResult {
    let jobs = match args.jobs {
        Some(j) if j == 0 || j > MAX_JOBS => {
            return Err(CliError(format!("`--jobs`: expected 1 to {MAX_JOBS} threads, got {j}")))
        }
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    if args.write > args.top {
        return Err(CliError(format!("`--write`: expected at most --top = {} designs, got {}", args.top, args.write)));
    }
    let base = Airframe::load(&args.base)?;
    let mut space = DesignSpace::new(base.clone());
    space.spins = match args.spins {
        SpinsArg::All => SpinSearch::All,
        SpinsArg::Keep => SpinSearch::Keep,
    };
    space.tilt_axes = match args.tilt {
        TiltArg::None => TiltAxes::None,
        TiltArg::Arm => TiltAxes::Arm,
        TiltArg::Tangent => TiltAxes::Tangent,
        TiltArg::Both => TiltAxes::Both,
    };
    space.tilt_pattern = match args.tilt_pattern {
        PatternArg::Alternating => TiltPattern::Alternating,
        PatternArg::PerRotor => TiltPattern::PerRotor,
    };
    space.tilt_max_deg = args.tilt_max;
    space.tilt_step_deg = args.tilt_step;
    space.refine = !args.no_refine;
    space.refine_starts = args.refine_starts;
    space.reversible = args.reversible;
    space.min_efficiency = args.min_efficiency;
    space.keep = args.top;
    space.validate()?;
    // Refuse a bad folder before the search.
    let inputs: Vec<&str> = if std::path::Path::new(&args.base).exists() { vec![args.base.as_str()] } else { vec![] };
    let mut dir = OutputDir::prepare_for(&args.out, KIND, Inputs::new(&inputs), args.force)?;
    let start = Instant::now();
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError(format!("`--jobs`: cannot start {jobs} threads: {e}")))?;
    let report = pool.install(|| {
        design::search(&space, &|done, total| {
            if !args.json {
                super::progress(&format!("design: spin class {done}/{total} searched"));
            }
        })
    })?;
    if !args.json {
        super::end_progress();
    }
    let seconds = start.elapsed().as_secs_f64();
    let mut written = Vec::new();
    for (k, d) in report.designs.iter().take(args.write).enumerate() {
        let name = format!("design-{}.toml", k + 1);
        let text = toml_text(args, k + 1, d);
        dir.write(&name, text.as_bytes())?;
        written.push(name);
    }
    let svg = figure::front_svg(&report, &format!("design search on {}: Pareto front", base.name()))?;
    dir.write("front.svg", svg.as_bytes())?;
    let json = serde_json::to_string_pretty(&JsonOut {
        base_name: base.name(),
        seconds,
        written: written.clone(),
        report: &report,
    })?;
    dir.write("design.json", (json.clone() + "\n").as_bytes())?;
    if args.json {
        super::emit(&(json + "\n"))?;
    } else {
        super::emit(&text(args, &report, &written, seconds, jobs))?;
    }
    let holds = report.designs.first().is_some_and(|d| d.objectives.yaw_margin != design::YawMargin::None);
    Ok(if holds { ExitCode::SUCCESS } else { ExitCode::from(1) })
}

/// `PNPNPN`: P for ccw, N for cw (the literature's letters).
fn letters(spins: &str) -> String {
    spins.split(' ').map(|s| if s == "ccw" { 'P' } else { 'N' }).collect()
}

fn angles(v: &[f64]) -> String {
    if v.iter().all(|x| x.abs() < 5e-4) {
        "0".into()
    } else {
        v.iter().map(|x| format!("{x:.1}")).collect::<Vec<_>>().join(",")
    }
}

fn toml_text(args: &DesignArgs, k: usize, d: &Design) -> String {
    let o = &d.objectives;
    let mut head = format!(
        "# Design {k} of `rotor-ftc design {}` (rotor-ftc {}).\n# Spins {} (P = ccw), tilt about the arm [{}] deg, \
         about the tangent [{}] deg.\n# Worst post-loss ACAI with yaw {:.4} ({} margin, {:.2} % of the healthy {:.4}); \
         without yaw {:.4}; efficiency {:.4}.\n",
        args.base,
        env!("CARGO_PKG_VERSION"),
        letters(&d.spins),
        angles(&d.tilt_arm_deg),
        angles(&d.tilt_tangent_deg),
        o.worst_acai_after_loss,
        o.yaw_margin.as_str(),
        100.0 * o.relative_margin,
        o.acai_healthy,
        o.worst_acai_without_yaw,
        o.efficiency,
    );
    if let Some(f) = d.reversible {
        let _ = writeln!(
            head,
            "# These figures assume reversible motors (thrust down to -{f} x max); the file has no signed bounds, \
             so `check` reports this frame with speeds >= 0."
        );
    }
    head + &file::to_toml_string(&d.airframe)
}

fn text(args: &DesignArgs, r: &SearchReport, written: &[String], seconds: f64, jobs: usize) -> String {
    let mut out = String::new();
    let b = &r.base.objectives;
    let _ = writeln!(
        out,
        "design search on {} ({} rotors): {} symmetries, {} spin classes, {} candidates in {seconds:.2} s on {jobs} threads",
        r.base.airframe.name(),
        r.base.airframe.rotor_count(),
        r.symmetries,
        r.spin_classes,
        r.evaluated
    );
    let _ = writeln!(out, "searched: {}", r.resolution);
    if let Some(f) = args.reversible {
        let _ =
            writeln!(out, "reversible motors: thrust down to -{f} x max (signed bounds in the allocation and ACAI)");
    }
    let _ = writeln!(
        out,
        "base frame: spins {}, worst post-loss ACAI with yaw {:.4} ({}), without yaw {:.4}, healthy {:.4}, efficiency {:.4}",
        letters(&r.base.spins),
        b.worst_acai_after_loss,
        b.yaw_margin.as_str(),
        b.worst_acai_without_yaw,
        b.acai_healthy,
        b.efficiency
    );
    let _ = writeln!(out, "\nranked designs (best first):\n{}", table(&r.designs, true));
    let _ = writeln!(
        out,
        "Pareto front (worst post-loss ACAI with yaw vs hover efficiency, by efficiency):\n{}",
        table(&r.front, false)
    );
    if let Some(a) = &r.best_alternating {
        let _ = writeln!(
            out,
            "best with alternating tilt (one shared magnitude): spins {}, tilt about the arm [{}], about the tangent [{}] deg: \
             worst post-loss ACAI with yaw {:.4} ({}), without yaw {:.4}",
            letters(&a.spins),
            angles(&a.tilt_arm_deg),
            angles(&a.tilt_tangent_deg),
            a.objectives.worst_acai_after_loss,
            a.objectives.yaw_margin.as_str(),
            a.objectives.worst_acai_without_yaw
        );
    }
    if let Some(best) = r.designs.first() {
        let o = &best.objectives;
        let verdict = match o.yaw_margin {
            design::YawMargin::Clear => "holds hover with yaw after every single loss, clear of the edge",
            design::YawMargin::Edge => "holds hover with yaw after every single loss, but only at the edge",
            design::YawMargin::None => "does NOT hold hover with yaw after every single loss",
        };
        let _ = writeln!(
            out,
            "best design: {verdict}: worst post-loss ACAI {:.4} = {:.2} % of the healthy {:.4} (edge: below {} %); \
             with reversible motors (thrust down to -{} x max) the same frame would have {:.4}",
            o.worst_acai_after_loss,
            100.0 * o.relative_margin,
            o.acai_healthy,
            100.0 * design::EDGE_FRACTION,
            o.reversible_fraction,
            o.worst_acai_reversible
        );
    }
    let _ = writeln!(
        out,
        "written to {}: {}, front.svg, design.json (check reads each design file)",
        args.out.display(),
        written.join(", ")
    );
    out
}

fn table(designs: &[Design], ranked: bool) -> String {
    let header = [
        "#",
        "spins",
        "tilt arm (deg)",
        "tilt tangent (deg)",
        "ACAI healthy",
        "worst after loss",
        "margin",
        "without yaw",
        "least separation",
        "ambiguous pairs",
        "efficiency",
        "thrust/weight",
        "speed margin",
        "reversible ref",
    ];
    let mut rows: Vec<Vec<String>> = vec![header.iter().map(|s| s.to_string()).collect()];
    for (k, d) in designs.iter().enumerate() {
        let o = &d.objectives;
        rows.push(vec![
            if ranked { (k + 1).to_string() } else { format!("F{}", k + 1) },
            letters(&d.spins),
            angles(&d.tilt_arm_deg),
            angles(&d.tilt_tangent_deg),
            format!("{:.4}", o.acai_healthy),
            format!("{:.4}", o.worst_acai_after_loss),
            format!("{} {:.2}%", o.yaw_margin.as_str(), 100.0 * o.relative_margin),
            format!("{:.4}", o.worst_acai_without_yaw),
            o.least_separation.map_or("-".into(), |s| format!("{s:.4}")),
            o.ambiguous_double_faults.to_string(),
            format!("{:.4}", o.efficiency),
            format!("{:.4}", o.thrust_per_weight),
            format!("{:.4}", o.hover_speed_margin),
            format!("{:.4} (f {})", o.worst_acai_reversible, o.reversible_fraction),
        ]);
    }
    super::text_table(&rows)
}
