//! `rotor-ftc campaign SCENARIO [--rotors all|1,3] [--alpha LIST|A:B:STEP] [--onset
//! LIST|A:B:STEP] [--seeds N|A:B] [--set KEY=VALUE]... [--no-ftc] [--jobs J] [--shard K/N]
//! [--out DIR] [--resume] [--keep-runs]` and `rotor-ftc campaign-report DIR... --out DIR`.
//!
//! `campaign` flies every run of the grid ([`rotor_ftc::campaign`]) on `J` threads,
//! appends each row to `DIR/runs.csv` as it finishes, and at the end writes the report
//! (`summary.json`, `report.md`, SVG figures). It refuses (exit 2) to start a fresh
//! campaign where `runs.csv` exists; `--resume` continues one (same arguments: checked
//! against `campaign.json`). `campaign-report` merges the rows of several campaign
//! folders (shards, or campaigns with and without FTC) and writes the report.

use std::collections::{HashMap, HashSet};
use std::io::IsTerminal;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use clap::Args;
use serde_json::json;

use super::{simulate, CliError, CliResult};
use rotor_ftc::campaign::files::{self, RunsFile, COLUMNS};
use rotor_ftc::campaign::grid::{self, RunSpec};
use rotor_ftc::campaign::run::RunRow;
use rotor_ftc::campaign::{parallel, report, Campaign, CampaignSpec};
use rotor_ftc::files::{Inputs, OutputDir};
use rotor_ftc::simulation::output;

/// Arguments of `rotor-ftc campaign`.
#[derive(Debug, Args)]
pub struct CampaignArgs {
    /// A built-in scenario (paper-case1, paper-case2) or a scenario file (.toml).
    pub scenario: String,
    /// Faulty rotors: `all` or 1-based numbers `1,3`.
    #[arg(long, default_value = "all")]
    pub rotors: String,
    /// Fault factors α (1 = healthy, 0 = total loss): a list `0,0.3,0.6` or `A:B:STEP`.
    #[arg(long, default_value = "0,0.3,0.6")]
    pub alpha: String,
    /// Fault onsets, s: a list or `A:B:STEP` (default: the scenario's first fault time).
    #[arg(long)]
    pub onset: Option<String>,
    /// Seeds: `N` (1..N) or `A:B` (inclusive).
    #[arg(long, default_value = "1")]
    pub seeds: String,
    /// Override a scenario key, validated as in the file (`--set mismatch.factor=0.9`);
    /// `KEY=V1,V2` sweeps the values (commas inside `[…]`, `{…}` or quotes do not split).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub set: Vec<String>,
    /// Fly the baseline controller alone (without the fault-tolerant loop).
    #[arg(long)]
    pub no_ftc: bool,
    /// Worker threads (default: the machine's cores).
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only the K-th of N deterministic slices of the grid.
    #[arg(long)]
    pub shard: Option<String>,
    /// Output folder (default `out/campaign-<scenario name>`).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Continue the interrupted campaign in `--out` (same arguments).
    #[arg(long)]
    pub resume: bool,
    /// Also write every run's files (time series, flight log, summary, plots) under
    /// `DIR/runs/`.
    #[arg(long)]
    pub keep_runs: bool,
    /// Write into an output folder even if it holds files rotor-ftc did not write.
    #[arg(long)]
    pub force: bool,
    /// Testing knob: stop after this many runs (no report; `--resume` continues).
    #[arg(long, hide = true)]
    pub max_runs: Option<usize>,
}

/// Arguments of `rotor-ftc campaign-report`.
#[derive(Debug, Args)]
pub struct CampaignReportArgs {
    /// Campaign folders (each with a runs.csv): shards of one campaign, or several campaigns.
    #[arg(required = true)]
    pub dirs: Vec<PathBuf>,
    /// Where to write the merged runs.csv and the report.
    #[arg(long)]
    pub out: PathBuf,
    /// Write into an output folder even if it holds files rotor-ftc did not write.
    #[arg(long)]
    pub force: bool,
}

/// `KEY=VALUE` → `(key, value)`; the error names the argument.
pub fn parse_set(text: &str) -> Result<(String, String), CliError> {
    match text.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(CliError(format!("`--set {text}`: expected KEY=VALUE, e.g. --set noise.velocity=0.04"))),
    }
}

/// Progress on stderr: an indicatif bar on a terminal, otherwise a plain line every few
/// seconds (and at the end).
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    done: u64,
    started_with: u64,
    start: Instant,
    last_line: Instant,
}

impl Progress {
    fn new(total: u64, done: u64) -> Progress {
        let bar = std::io::stderr().is_terminal().then(|| {
            let bar = indicatif::ProgressBar::with_draw_target(Some(total), indicatif::ProgressDrawTarget::stderr());
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "campaign [{bar:30}] {pos}/{len} runs, {per_sec}, ETA {eta} {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            bar.set_position(done);
            bar.reset_eta();
            bar
        });
        let now = Instant::now();
        Progress { bar, total, done, started_with: done, start: now, last_line: now }
    }

    fn line(&self) -> String {
        let elapsed = self.start.elapsed().as_secs_f64();
        let rate = (self.done - self.started_with) as f64 / elapsed.max(1e-9);
        let eta = if rate > 0.0 { format!("{:.0} s", (self.total - self.done) as f64 / rate) } else { "?".into() };
        format!("campaign: {}/{} runs, {rate:.1} runs/s, ETA {eta}", self.done, self.total)
    }

    fn inc(&mut self) {
        self.done += 1;
        match &self.bar {
            Some(bar) => bar.inc(1),
            None => {
                if self.last_line.elapsed() >= Duration::from_secs(5) {
                    self.last_line = Instant::now();
                    eprintln!("{}", self.line());
                }
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        eprintln!("{}", self.line());
    }
}

/// Run `campaign`.
pub fn run(args: &CampaignArgs) -> CliResult {
    let mut sweeps = Vec::new();
    for s in &args.set {
        let (k, v) = parse_set(s)?;
        sweeps.push((k, grid::split_sweep(&v)));
    }
    let spec = CampaignSpec {
        scenario: args.scenario.clone(),
        sweeps,
        rotors: args.rotors.clone(),
        alphas: args.alpha.clone(),
        onsets: args.onset.clone(),
        seeds: args.seeds.clone(),
        ftc: !args.no_ftc,
    };
    let campaign = Campaign::plan(&spec)?;
    let shard = match &args.shard {
        Some(s) => grid::parse_shard(s)?,
        None => grid::Shard::ALL,
    };
    let selected = shard.select(&campaign.grid.runs());
    let jobs = match args.jobs {
        Some(0) => return Err(CliError("`--jobs`: expected at least 1 thread, got 0".into())),
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("campaign-{}", campaign.scenarios[0].name)));
    // Locked for the whole campaign (a second campaign into it exits 2 naming this one).
    let mut dir = OutputDir::prepare(&out, Inputs::new(&simulate::scenario_inputs(&args.scenario)), args.force)?;
    let g = &campaign.grid;
    let manifest = json!({
        "scenario": args.scenario,
        "set": args.set,
        "rotors": g.rotors.iter().map(|r| r + 1).collect::<Vec<_>>(),
        "alpha": g.alphas,
        "onset_s": g.onsets,
        "seeds": g.seeds,
        "ftc": campaign.ftc,
        "shard": format!("{}/{}", shard.index + 1, shard.count),
        "runs": selected.len(),
        "columns": COLUMNS,
    });
    let runs_path = dir.claim("runs.csv")?;
    let manifest_path = dir.claim("campaign.json")?;
    let (file, existing) = if runs_path.exists() {
        if !args.resume {
            return Err(CliError(format!(
                "{}: exists; add --resume to continue that campaign, or choose another --out",
                runs_path.display()
            )));
        }
        let previous = files::read_manifest(&manifest_path)?;
        if previous != manifest {
            return Err(CliError(format!(
                "{}: was written with other arguments ({}); --resume needs the same ones",
                manifest_path.display(),
                serde_json::to_string(&previous).unwrap_or_default()
            )));
        }
        let (file, rows, torn) = RunsFile::resume(&runs_path)?;
        if torn {
            eprintln!("{}: the last line was cut off mid-write; that run is done again", runs_path.display());
        }
        (file, rows)
    } else {
        files::write_manifest(&manifest_path, &manifest)?;
        (RunsFile::create(&runs_path)?, Vec::new())
    };
    let wanted: HashMap<String, &RunSpec> = selected.iter().map(|s| (campaign.key(s), s)).collect();
    let mut done: HashSet<String> = HashSet::new();
    for (k, row) in existing.iter().enumerate() {
        let key = row.key();
        if !wanted.contains_key(&key) || !done.insert(key.clone()) {
            return Err(CliError(format!(
                "{}: line {}: run {key} is not part of this campaign or appears twice",
                runs_path.display(),
                k + 2
            )));
        }
    }
    let mut pending: Vec<RunSpec> = selected.iter().filter(|s| !done.contains(&campaign.key(s))).copied().collect();
    let cut = args.max_runs.is_some_and(|m| m < pending.len());
    if let Some(m) = args.max_runs {
        pending.truncate(m);
    }
    let keep = if args.keep_runs { Some(dir.claim("runs")?) } else { None };
    let state = Mutex::new((file, Progress::new(selected.len() as u64, existing.len() as u64), Vec::new()));
    let started = Instant::now();
    let sink = |row: RunRow| -> Result<(), String> {
        // A poisoned lock means another worker panicked: stop rather than write on.
        let mut guard = state.lock().map_err(|_| "a worker thread panicked".to_string())?;
        let (file, progress, rows) = &mut *guard;
        file.append(&row).map_err(|e| e.to_string())?;
        progress.inc();
        rows.push(row);
        Ok(())
    };
    let result = match &keep {
        None => parallel::run_all(&campaign, &pending, jobs, &sink),
        Some(dir) => parallel::run_all_recorded(&campaign, &pending, jobs, &|row, spec, record| {
            let folder = dir.join(run_folder(spec, &campaign));
            let mut folder = OutputDir::prepare(&folder, Inputs::default(), true).map_err(|e| e.to_string())?;
            output::write_record(&mut folder, &record).map_err(|e| e.to_string())?;
            output::write_plots(
                &mut folder,
                &record,
                &rotor_ftc::campaign::run::run_scenario(&campaign.scenarios[spec.settings], spec),
            )
            .map_err(|e| e.to_string())?;
            sink(row)
        }),
    };
    let (_, progress, new_rows) = state.into_inner().map_err(|_| CliError("a worker thread panicked".into()))?;
    progress.finish();
    result.map_err(|e| CliError(e.to_string()))?;
    let wall = started.elapsed().as_secs_f64();
    println!(
        "{}: {} runs flown in {wall:.1} s ({:.1} runs/s on {jobs} threads), {} already there; rows in {}",
        args.scenario,
        new_rows.len(),
        new_rows.len() as f64 / wall.max(1e-9),
        existing.len(),
        runs_path.display()
    );
    if cut {
        println!("stopped after {} runs (--max-runs); --resume continues", new_rows.len());
        return Ok(ExitCode::SUCCESS);
    }
    let mut rows = existing;
    rows.extend(new_rows);
    let source = out.display().to_string();
    write_and_print(&mut dir, &rows, &[source])
}

/// The folder of one run's files under `--keep-runs`.
fn run_folder(spec: &RunSpec, campaign: &Campaign) -> String {
    let settings = if campaign.grid.settings.len() > 1 { format!("set{}-", spec.settings + 1) } else { String::new() };
    match spec.fault {
        None => format!("{settings}seed{}-fault-free", spec.seed),
        Some(f) => format!("{settings}seed{}-rotor{}-alpha{}-onset{}", spec.seed, f.rotor + 1, f.alpha, f.onset),
    }
}

fn write_and_print(dir: &mut OutputDir, rows: &[RunRow], sources: &[String]) -> CliResult {
    let (stats, written) = report::write_report(dir, rows, sources)?;
    for g in &stats.groups {
        let fa = &g.false_alarms;
        println!(
            "{} [{}] FTC {}: correct isolation {}/{}, latency median {}, false alarms {} in {:.3} h, survival {}/{}",
            g.scenario,
            g.settings,
            if g.ftc { "on" } else { "off" },
            g.detection.count,
            g.detection.runs,
            g.latency_s.as_ref().map_or("—".into(), |d| format!("{:.3} s", d.median)),
            fa.declarations,
            fa.monitored_h,
            g.survival.count,
            g.survival.runs
        );
    }
    for p in written {
        println!("wrote {}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// Run `campaign-report`.
pub fn run_report(args: &CampaignReportArgs) -> CliResult {
    let mut merged: Vec<RunRow> = Vec::new();
    let mut seen: HashMap<String, (usize, PathBuf)> = HashMap::new();
    let mut sources = Vec::new();
    for dir in &args.dirs {
        let path = dir.join("runs.csv");
        if !path.exists() {
            return Err(CliError(format!("{}: no runs.csv (not a campaign folder)", dir.display())));
        }
        let (rows, torn) = files::read_runs(&path)?;
        if torn {
            eprintln!("{}: the last line is cut off (an unfinished run); left out", path.display());
        }
        if let Ok(m) = files::read_manifest(&dir.join("campaign.json")) {
            if let Some(n) = m.get("runs").and_then(|n| n.as_u64()) {
                if (rows.len() as u64) < n {
                    eprintln!(
                        "{}: {} of {} runs (incomplete: `campaign … --resume` finishes it)",
                        path.display(),
                        rows.len(),
                        n
                    );
                }
            }
        }
        for row in rows {
            let key = row.key();
            match seen.get(&key) {
                Some((i, other)) => {
                    // Compare as written (NaN equals NaN there), all but `wall_s`.
                    let mut a = merged[*i].clone();
                    a.wall_s = row.wall_s;
                    if files::row_line(&a) != files::row_line(&row) {
                        return Err(CliError(format!(
                            "run {key} is in {} and in {} with different results",
                            other.display(),
                            path.display()
                        )));
                    }
                }
                None => {
                    seen.insert(key, (merged.len(), path.clone()));
                    merged.push(row);
                }
            }
        }
        sources.push(dir.display().to_string());
    }
    let out = &args.out;
    let inputs: Vec<PathBuf> = args.dirs.iter().map(|d| d.join("runs.csv")).collect();
    let same = |d: &PathBuf| d.canonicalize().ok() == out.canonicalize().ok();
    let into_a_source = args.dirs.iter().any(same);
    // Writing the report into one of the campaign folders leaves its runs.csv alone;
    // anywhere else the merged runs.csv must not be one of the inputs.
    let mut dir = OutputDir::prepare(out, Inputs::new(if into_a_source { &[] } else { &inputs[..] }), args.force)?;
    if !into_a_source {
        merged.sort_by_key(|r| r.key());
        let mut text = COLUMNS.join(",") + "\n";
        for r in &merged {
            text.push_str(&files::row_line(r));
        }
        dir.write("runs.csv", text.as_bytes())?;
        println!("wrote {} ({} runs)", out.join("runs.csv").display(), merged.len());
    }
    write_and_print(&mut dir, &merged, &sources)
}
