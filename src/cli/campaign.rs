//! `rotor-ftc campaign SCENARIO [--rotors all|1,3] [--alpha LIST|A:B:STEP] [--onset
//! LIST|A:B:STEP] [--seeds A:B] [--set KEY=VALUE]... [--no-ftc] [--jobs J] [--shard K/N]
//! [--out DIR] [--resume] [--keep-runs] [--yes]` and `rotor-ftc campaign-report DIR...
//! --out DIR`.
//!
//! `campaign` flies every run of the grid ([`rotor_ftc::campaign`]) on `J` threads,
//! appends each row to `DIR/runs.csv` as it finishes, and at the end writes the report
//! (`summary.json`, `report.md`, SVG figures). It refuses (exit 2) to start a fresh
//! campaign where `runs.csv` exists; `--resume` continues one (same arguments: checked
//! against `campaign.json`, which holds the arguments, the text of the scenario and
//! airframe files and the rotor-ftc version, so an edited scenario is refused). It says
//! how many runs it will fly before the first, and past [`ASK_ABOVE`] runs asks first
//! (refuses without a terminal) unless `--yes`. `campaign-report` merges the rows of several campaign
//! folders (shards, or campaigns with and without FTC) and writes the report.

use std::collections::{HashMap, HashSet};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use clap::Args;
use serde_json::json;

use super::{scenario_args, CliError, CliResult};
use rotor_ftc::campaign::files::{self, RunsFile, COLUMNS};
use rotor_ftc::campaign::grid::{self, RunSpec};
use rotor_ftc::campaign::run::RunRow;
use rotor_ftc::campaign::{parallel, report, Campaign, CampaignSpec};
use rotor_ftc::files::{read_text, Inputs, OutputDir, MAX_TEXT_BYTES};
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
    /// Seeds `A:B`: A to B inclusive (`1:5` five seeds, `7:7` seed 7 alone).
    #[arg(long, default_value = "1:1")]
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
    /// Fly a grid of more than 10 000 runs without asking.
    #[arg(long)]
    pub yes: bool,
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

/// Past this many runs (in this shard) a campaign asks before flying, unless `--yes`.
pub const ASK_ABOVE: usize = 10_000;

/// The most worker threads `--jobs` may ask for.
pub const MAX_JOBS: usize = 1024;

/// The command whose folders `campaign` writes (`rotor_ftc::files::OutputDir::prepare_for`).
const KIND: &str = "campaign";
/// The command whose folders `campaign-report` writes when not into a campaign's folder.
const REPORT_KIND: &str = "campaign-report";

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
                    tell!("{}", self.line());
                }
            }
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
        tell!("{}", self.line());
    }
}

/// Run `campaign`.
pub fn run(args: &CampaignArgs) -> CliResult {
    let spec = CampaignSpec {
        scenario: args.scenario.clone(),
        sweeps: scenario_args::sweeps(&args.set)?,
        rotors: args.rotors.clone(),
        alphas: args.alpha.clone(),
        onsets: args.onset.clone(),
        seeds: args.seeds.clone(),
        ftc: !args.no_ftc,
    };
    let jobs = match args.jobs {
        Some(j) if j == 0 || j > MAX_JOBS => {
            return Err(CliError(format!("`--jobs`: expected 1 to {MAX_JOBS} threads, got {j}")))
        }
        Some(j) => j,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let campaign = Campaign::plan(&spec)?;
    let shard = match &args.shard {
        Some(s) => grid::parse_shard(s)?,
        None => grid::Shard::ALL,
    };
    let selected = shard.select(&campaign.grid.runs());
    confirm(selected.len(), campaign.grid.len(), shard, args.yes)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(format!("campaign-{}", campaign.scenarios[0].name)));
    let inputs = scenario_args::scenario_inputs(&args.scenario);
    let manifest = manifest(args, &campaign, shard, selected.len(), &inputs)?;
    let runs_path = out.join("runs.csv");
    let manifest_path = out.join("campaign.json");
    // Refused before the folder is touched, and again under its lock.
    continues(&runs_path, &manifest_path, &manifest, args.resume)?;
    // Locked for the whole campaign (a second campaign into it exits 2 naming this one).
    let mut dir = OutputDir::prepare_for(&out, KIND, Inputs::new(&inputs), args.force)?;
    // Nothing is claimed or written until the decision to start or continue is made.
    let (file, existing) = if continues(&runs_path, &manifest_path, &manifest, args.resume)? {
        if !dir.holds("runs.csv") {
            return Err(CliError(format!(
                "{}: was not written by rotor-ftc (not in the folder's manifest); --resume continues only a campaign's own runs.csv",
                runs_path.display()
            )));
        }
        rotor_ftc::files::check_replaceable(&runs_path, false)?;
        let (file, rows, torn) = RunsFile::resume(&runs_path)?;
        if torn {
            tell!("{}: the last line was cut off mid-write; that run is done again", runs_path.display());
        }
        (file, rows)
    } else {
        // A runs.csv without a complete line (the disk filled while its header was
        // written) holds no run: start afresh.
        let runs_path = dir.claim("runs.csv")?;
        let manifest_path = dir.claim("campaign.json")?;
        files::write_manifest(&manifest_path, &manifest)?;
        (RunsFile::create_or_replace_empty(&runs_path)?, Vec::new())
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
    let jobs = jobs.min(pending.len().max(1));
    tell!(
        "campaign: {} runs in the grid, {} in this shard, {} already in runs.csv: flying {} on {jobs} threads",
        campaign.grid.len(),
        selected.len(),
        existing.len(),
        pending.len()
    );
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
    let flown = format!(
        "{}: {} runs flown in {wall:.1} s ({:.1} runs/s on {jobs} threads), {} already there; rows in {}",
        args.scenario,
        new_rows.len(),
        new_rows.len() as f64 / wall.max(1e-9),
        existing.len(),
        runs_path.display()
    );
    if cut {
        say!("{flown}");
        say!("stopped after {} runs (--max-runs); --resume continues", new_rows.len());
        return Ok(ExitCode::SUCCESS);
    }
    let mut rows = existing;
    rows.extend(new_rows);
    let source = out.display().to_string();
    // The report files first: what is printed after them may go to a closed pipe.
    let (stats, written) = report::write_report(&mut dir, &rows, &[source])?;
    say!("{flown}");
    print_report(&stats, &written)
}

/// Whether the campaign continues the rows of `runs` (`false`: it starts afresh), or a
/// refusal: rows there without `resume`, or a manifest other than `manifest`. A `runs`
/// without a complete line holds no run and starts afresh.
fn continues(runs: &Path, manifest_path: &Path, manifest: &serde_json::Value, resume: bool) -> Result<bool, CliError> {
    if !runs.exists() || files::holds_no_line(runs)? {
        return Ok(false);
    }
    if !resume {
        return Err(CliError(format!(
            "{}: exists; add --resume to continue that campaign, or choose another --out",
            runs.display()
        )));
    }
    let previous = files::read_manifest(manifest_path)?;
    if &previous != manifest {
        return Err(CliError(format!(
            "{}: was written with other arguments or inputs (differs in: {}); --resume needs the same ones",
            manifest_path.display(),
            differing_keys(&previous, manifest)
        )));
    }
    Ok(true)
}

/// Past [`ASK_ABOVE`] runs in the whole grid (whatever the shard: a grid too large for
/// one campaign is too large for its shards together), ask (on a terminal) or refuse
/// (without one) unless `yes`.
fn confirm(runs: usize, grid: usize, shard: grid::Shard, yes: bool) -> Result<(), CliError> {
    if grid <= ASK_ABOVE || yes {
        return Ok(());
    }
    let what = if shard.count > 1 {
        format!("{grid} runs in the grid ({runs} in shard {}/{})", shard.index + 1, shard.count)
    } else {
        format!("{grid} runs")
    };
    if !std::io::stdin().is_terminal() {
        return Err(CliError(format!(
            "this campaign flies {what}, more than {ASK_ABOVE} (counted over the whole grid, every shard): add --yes to fly them, or make the grid smaller"
        )));
    }
    super::tell(&format!("campaign: fly {what}? [y/N] "));
    let mut answer = String::new();
    std::io::stdin().read_line(&mut answer).map_err(|e| CliError(format!("stdin: cannot read the answer: {e}")))?;
    if matches!(answer.trim(), "y" | "Y" | "yes") {
        Ok(())
    } else {
        Err(CliError(format!("not flown ({what}); --yes flies them without asking")))
    }
}

/// The manifest `campaign.json`: the arguments as read (α and onsets as exact text), the
/// text of every input file (scenario and airframe), the rotor-ftc version (built-in
/// scenarios are part of it) and the shard, so that `--resume` continues only the same
/// campaign.
fn manifest(
    args: &CampaignArgs,
    campaign: &Campaign,
    shard: grid::Shard,
    runs: usize,
    inputs: &[PathBuf],
) -> Result<serde_json::Value, CliError> {
    let g = &campaign.grid;
    let exact = |v: &[f64]| v.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let mut files = Vec::new();
    for p in inputs.iter().filter(|p| p.is_file()) {
        let text = read_text(p, MAX_TEXT_BYTES).map_err(|e| CliError(format!("{}: cannot read: {e}", p.display())))?;
        files.push(json!({ "path": p.display().to_string(), "text": text }));
    }
    Ok(json!({
        "scenario": args.scenario,
        "set": args.set,
        "rotors": g.rotors.iter().map(|r| r + 1).collect::<Vec<_>>(),
        "alpha": exact(&g.alphas),
        "onset_s": exact(&g.onsets),
        "seeds": [g.seeds.first(), g.seeds.last()],
        "ftc": campaign.ftc,
        "shard": format!("{}/{}", shard.index + 1, shard.count),
        "runs": runs,
        "columns": COLUMNS,
        "input_files": files,
        "rotor_ftc_version": env!("CARGO_PKG_VERSION"),
    }))
}

/// The top-level keys in which two manifests differ, comma-separated.
fn differing_keys(a: &serde_json::Value, b: &serde_json::Value) -> String {
    let empty = serde_json::Map::new();
    let (ma, mb) = (a.as_object().unwrap_or(&empty), b.as_object().unwrap_or(&empty));
    let mut keys: Vec<&String> = ma.keys().chain(mb.keys()).collect();
    keys.sort();
    keys.dedup();
    let differing: Vec<&str> = keys.into_iter().filter(|k| ma.get(*k) != mb.get(*k)).map(String::as_str).collect();
    if differing.is_empty() {
        "its layout".into()
    } else {
        differing.join(", ")
    }
}

/// The folder of one run's files under `--keep-runs`.
fn run_folder(spec: &RunSpec, campaign: &Campaign) -> String {
    let settings = if campaign.grid.settings.len() > 1 { format!("set{}-", spec.settings + 1) } else { String::new() };
    match spec.fault {
        None => format!("{settings}seed{}-fault-free", spec.seed),
        Some(f) => format!("{settings}seed{}-rotor{}-alpha{}-onset{}", spec.seed, f.rotor + 1, f.alpha, f.onset),
    }
}

fn print_report(stats: &rotor_ftc::campaign::stats::CampaignStats, written: &[PathBuf]) -> CliResult {
    for g in &stats.groups {
        let fa = &g.false_alarms;
        say!(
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
        say!("wrote {}", p.display());
    }
    Ok(ExitCode::SUCCESS)
}

/// What a campaign was flown from, as its manifest records it: the text of each input
/// file (paths aside: a copy elsewhere is the same scenario), or, for a built-in scenario,
/// its name and the rotor-ftc version (built-ins are part of it).
fn manifest_inputs(m: &serde_json::Value) -> String {
    let mut texts: Vec<String> = m
        .get("input_files")
        .and_then(|f| f.as_array())
        .map(|files| files.iter().map(|f| f.get("text").map_or(String::new(), |t| t.to_string())).collect())
        .unwrap_or_default();
    texts.sort();
    if texts.is_empty() {
        let get = |k: &str| m.get(k).map_or(String::new(), |v| v.to_string());
        texts = vec![get("scenario"), get("rotor_ftc_version")];
    }
    texts.join("\n")
}

/// Every row of `path` must be a run of the grid its folder's `campaign.json` records:
/// a rotor among its `rotors`, an `alpha` and an onset among its values, a seed within its
/// range. A row outside it (edited by hand, or from another campaign) is refused, naming
/// its line.
fn check_rows_against_manifest(path: &Path, rows: &[RunRow], m: &serde_json::Value) -> Result<(), CliError> {
    let list = |k: &str| m.get(k).and_then(|v| v.as_array()).cloned();
    let (Some(rotors), Some(alphas), Some(onsets)) = (list("rotors"), list("alpha"), list("onset_s")) else {
        return Ok(());
    };
    let seeds: Vec<u64> = list("seeds").unwrap_or_default().iter().filter_map(|s| s.as_u64()).collect();
    let rotors: Vec<u64> = rotors.iter().filter_map(|r| r.as_u64()).collect();
    let texts = |v: &[serde_json::Value]| v.iter().filter_map(|x| x.as_str().map(str::to_string)).collect::<Vec<_>>();
    let (alphas, onsets) = (texts(&alphas), texts(&onsets));
    for (k, row) in rows.iter().enumerate() {
        let line = k + 2;
        let outside = |what: String| {
            CliError(format!(
                "{}: line {line}: {what}, which is not in the campaign's grid ({}: rotors {:?}, alpha {:?}, onsets {:?} s, \
                 seeds {:?}); the row was not written by this campaign",
                path.display(),
                path.with_file_name("campaign.json").display(),
                rotors,
                alphas,
                onsets,
                seeds
            ))
        };
        if let [first, last] = seeds[..] {
            if !(first..=last).contains(&row.seed) {
                return Err(outside(format!("seed {}", row.seed)));
            }
        }
        if let Some(f) = row.fault {
            if !rotors.contains(&(f.rotor as u64 + 1)) {
                return Err(outside(format!("rotor {}", f.rotor + 1)));
            }
            if !alphas.contains(&f.alpha.to_string()) {
                return Err(outside(format!("alpha {}", f.alpha)));
            }
            if !onsets.contains(&f.onset.to_string()) {
                return Err(outside(format!("onset {} s", f.onset)));
            }
        }
    }
    Ok(())
}

/// Run `campaign-report`.
pub fn run_report(args: &CampaignReportArgs) -> CliResult {
    let mut merged: Vec<RunRow> = Vec::new();
    let mut seen: HashMap<String, (usize, PathBuf)> = HashMap::new();
    let mut sources = Vec::new();
    // The shards seen of each sharded campaign (its manifest without `shard` and `runs`).
    let mut shards: HashMap<String, (usize, Vec<usize>)> = HashMap::new();
    // Each scenario name's inputs (the text of its files, or the built-in's name and the
    // version) and the folder they were first seen in: one name, one scenario.
    let mut scenario_inputs: HashMap<String, (String, PathBuf)> = HashMap::new();
    for dir in &args.dirs {
        let path = dir.join("runs.csv");
        if !path.exists() {
            return Err(CliError(format!("{}: no runs.csv (not a campaign folder)", dir.display())));
        }
        let (rows, torn) = files::read_runs(&path)?;
        if torn {
            tell!("{}: the last line is cut off (an unfinished run); left out", path.display());
        }
        if let Ok(m) = files::read_manifest(&dir.join("campaign.json")) {
            check_rows_against_manifest(&path, &rows, &m)?;
            let inputs = manifest_inputs(&m);
            for name in rows.iter().map(|r| r.scenario.as_str()).collect::<HashSet<_>>() {
                match scenario_inputs.get(name) {
                    Some((other, first)) if *other != inputs => {
                        return Err(CliError(format!(
                            "{} and {} both hold runs of scenario `{name}`, flown from different scenario or airframe \
                             files (their campaign.json differ in `input_files`): the report would pool them into one \
                             group; report them apart, or fly one again under another name (`--set name=...`)",
                            first.display(),
                            dir.display()
                        )));
                    }
                    Some(_) => {}
                    None => {
                        scenario_inputs.insert(name.to_string(), (inputs.clone(), dir.clone()));
                    }
                }
            }
            if let Some(n) = m.get("runs").and_then(|n| n.as_u64()) {
                if (rows.len() as u64) < n {
                    tell!(
                        "{}: {} of {} runs (incomplete: `campaign … --resume` finishes it)",
                        path.display(),
                        rows.len(),
                        n
                    );
                }
            }
            if let Some((k, n)) =
                m.get("shard").and_then(|s| grid::parse_shard(s.as_str()?).ok()).map(|s| (s.index, s.count))
            {
                let mut identity = m.clone();
                if let Some(o) = identity.as_object_mut() {
                    o.remove("shard");
                    o.remove("runs");
                }
                shards.entry(identity.to_string()).or_insert((n, Vec::new())).1.push(k);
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
    for (n, present) in shards.values() {
        let missing: Vec<String> = (0..*n).filter(|k| !present.contains(k)).map(|k| format!("{}/{n}", k + 1)).collect();
        if !missing.is_empty() {
            tell!(
                "warning: shard{} {} of a campaign in {n} shards {} not among the folders: the report covers part of its grid",
                if missing.len() > 1 { "s" } else { "" },
                missing.join(", "),
                if missing.len() > 1 { "are" } else { "is" }
            );
        }
    }
    let out = &args.out;
    let inputs: Vec<PathBuf> = args.dirs.iter().map(|d| d.join("runs.csv")).collect();
    let same = |d: &PathBuf| d.canonicalize().ok() == out.canonicalize().ok();
    let into_a_source = args.dirs.iter().any(same);
    // Writing the report into one of the campaign folders leaves its runs.csv alone;
    // anywhere else the folder must be a campaign report's (not a campaign's, whose
    // runs.csv it would replace) and the merged runs.csv must not be one of the inputs.
    let mut dir = if into_a_source {
        OutputDir::prepare(out, Inputs::default(), args.force)?
    } else {
        OutputDir::prepare_for(out, REPORT_KIND, Inputs::new(&inputs), args.force)?
    };
    let mut merged_line = None;
    if !into_a_source {
        merged.sort_by_key(|r| r.key());
        let mut text = COLUMNS.join(",") + "\n";
        for r in &merged {
            text.push_str(&files::row_line(r));
        }
        dir.write("runs.csv", text.as_bytes())?;
        merged_line = Some(format!("wrote {} ({} runs)", out.join("runs.csv").display(), merged.len()));
    }
    let (stats, written) = report::write_report(&mut dir, &merged, &sources)?;
    if let Some(line) = merged_line {
        say!("{line}");
    }
    print_report(&stats, &written)
}
