//! `rotor-ftc identify AIRFRAME LOG.csv|FLIGHT.ulg --out EST.csv [options]`: the H∞ identifier
//! (§3.1) over a flight log, and the fault decision rule of
//! `rotor_ftc::isolation::monitor` on its output when the log has commanded speeds.
//!
//! EST.csv has one row per log row, `t,tau_x,tau_y,tau_z,thrust,fault_rotor,alpha`:
//! the wrench estimate after that row (empty for a skipped row; `t` empty too when the
//! row's time did not read), the last declared rotor (1-based, `0` while none; a
//! parallel pair, whose lost effect is known but not which of the two lost it, as
//! `6|8`, as the summary and `runs.csv` write it) and its running fault factor (empty
//! while none).
//! Rows are written as they are computed into a temporary file beside EST.csv, renamed
//! into place at the end ([`rotor_ftc::files::AtomicFile`]): a killed run leaves the
//! previous EST.csv (or none); when a later row turns out to be bad (exit 2) the rows
//! before it are kept (the file is renamed into place with them). EST.csv may not be
//! the log or the airframe file (also through a link): exit 2.
//!
//! Ranges (exit 2 outside them): `--gamma` in (0, 1e6], `--q0` in [1e-15, 10] (larger
//! values make eq. (11) too stiff to integrate at a log's step), `--kkt` in [0, 1e6],
//! `--constant-q` in [0, 1e6]; the log's time step at most [`MAX_LOG_STEP_S`] (a longer
//! one is a gap the identifier cannot integrate over). Settings that defeat the
//! decision rule (`--hold-time 0`, `--min-confidence 0`) are accepted with a warning.
//! An option of the other decision than `--detector` chooses (`--gyro-delay`,
//! `--gyro-noise`, `--min-loss`, `--learn-motor-lag`, `--learn-gain` are glr's) is
//! refused (exit 2) under `--detector paper`, never silently ignored.
//!
//! Rates: each row's own step is used (logs from 100 Hz to 1 kHz, uneven steps). The glr
//! decision is not made across a step longer than
//! [`rotor_ftc::ftc::log_detector::MAX_DECISION_STEP`] (15 ms): such steps are counted and
//! reported with a warning, and a log whose every step is longer is reported as too slow
//! for the decision. A gyro flat at its range ([`rotor_ftc::ftc::clipping`]) is reported
//! as intervals; no decision is made from its rows (glr: neither tested nor learnt;
//! paper: the fault monitor is not fed from the clipped rows until `--isolate-after`
//! seconds after each interval, the identifier's transient).

use std::fs::File;
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::{CliError, CliResult};
use rotor_ftc::airframe::Airframe;
use rotor_ftc::files::{AtomicFile, Inputs};
use rotor_ftc::ftc::clipping::FlatTop;
use rotor_ftc::ftc::log_detector::{LogDetector, MAX_DECISION_STEP, MAX_GYRO_DELAY_S};
use rotor_ftc::identification::log::{LogReader, Row};
use rotor_ftc::identification::px4_log::{read_px4_log, Px4Flight};
use rotor_ftc::identification::riccati::{PAPER_KKT, PAPER_Q0};
use rotor_ftc::identification::{ChiWeight, IdentificationError, Identifier, RiccatiError, RiccatiParams};
use rotor_ftc::isolation::detector::{DetectorConfig, DetectorError};
use rotor_ftc::isolation::monitor::{FaultMonitor, MonitorConfig, MonitorError};

/// Arguments of `rotor-ftc identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// A preset name or an airframe file (.toml or PX4 parameters); it must give the
    /// mass and the inertia.
    pub airframe: String,
    /// The flight log (CSV: t, wx..wz, vx..vz, r11..r33, optionally cmd1..cmdn; or a PX4
    /// ULog, .ulg: docs/src/px4.md).
    pub log: String,
    /// Where to write the estimates (CSV).
    #[arg(long, value_name = "EST.csv")]
    pub out: PathBuf,
    /// Attenuation level γ of eq. (9); the paper's weight reaches γ* = 1.
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub gamma: f64,
    /// Q₀ = q0 · I₄: weight of the initial wrench error (eq. 9).
    #[arg(long, default_value_t = PAPER_Q0, allow_hyphen_values = true)]
    pub q0: f64,
    /// KKᵀ = kkt · I₄: how fast the wrench may change (eq. 8).
    #[arg(long, default_value_t = PAPER_KKT, allow_hyphen_values = true)]
    pub kkt: f64,
    /// Use a constant weight Q = q · I₄ instead of the paper's Q = Σ₂ᵀΣ₁⁻²Σ₂.
    #[arg(long, value_name = "q", allow_hyphen_values = true)]
    pub constant_q: Option<f64>,
    /// Seconds after the first row before the fault monitor starts (the identifier's
    /// first transient is ≈ 0.1 s to 1 %).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub isolate_after: f64,
    /// Time constant (s) of a first-order low-pass applied to both the wrench estimate and
    /// the commanded effect before they reach the fault monitor (0: off). The EST
    /// wrench columns are never smoothed. The default 0.1 s lets the monitor's runs
    /// survive sensor noise at 1 kHz (see `docs/src/identification.md`).
    #[arg(long, default_value_t = DEFAULT_SMOOTH_S, allow_hyphen_values = true)]
    pub smooth: f64,
    /// Decision rule: a sample is evidence of a fault when α̂ is below this.
    #[arg(long, default_value_t = MonitorConfig::default().alpha_threshold, allow_hyphen_values = true)]
    pub alpha_threshold: f64,
    /// Decision rule: ... and the isolator's confidence is at least this.
    #[arg(long, default_value_t = MonitorConfig::default().min_confidence, allow_hyphen_values = true)]
    pub min_confidence: f64,
    /// Decision rule: seconds of consistent evidence before a fault is declared.
    #[arg(long, default_value_t = MonitorConfig::default().hold_time, allow_hyphen_values = true)]
    pub hold_time: f64,
    /// The fault decision: `glr` (the default, as in `simulate` and `campaign`: the
    /// sequential detector on the gyro, `rotor_ftc::isolation::detector`, with the commands
    /// through the nominal motor model and the gyro delay below; tens of milliseconds, a
    /// minimum loss of interest, and as quiet as `paper` on RotorPy flights) or `paper` (the
    /// identifier's wrench, Algorithm 1 and the decision-rule options above; about 0.4 s).
    /// Both measured in docs/src/decision.md.
    #[arg(long, value_parser = ["paper", "glr"], default_value = "glr")]
    pub detector: String,
    /// glr: the log's gyro delay, s (the paper's: 0.02).
    #[arg(long, default_value_t = DEFAULT_GYRO_DELAY_S, allow_hyphen_values = true)]
    pub gyro_delay: f64,
    /// glr: the gyro noise told, rad/s per axis and sample: the scale until the online
    /// estimate is warm (half a second of data), and twice its floor after.
    #[arg(long, default_value_t = 0.001, allow_hyphen_values = true)]
    pub gyro_noise: f64,
    /// glr: the minimum loss of interest β_min (a fraction of a rotor's effect): smaller
    /// losses are never declared.
    #[arg(long, default_value_t = rotor_ftc::isolation::detector::MINIMUM_LOSS, allow_hyphen_values = true)]
    pub min_loss: f64,
    /// glr: learn a motor-lag error on the healthy vehicle (off by default: a steady
    /// torque reads as a lag; docs/src/decision.md, "The motor-lag error").
    #[arg(long)]
    pub learn_motor_lag: bool,
    /// glr: learn a per-axis gain of the commanded angular acceleration on the healthy
    /// vehicle (off by default: in wind it reads the disturbance the controller answers as
    /// a gain error; docs/src/decision.md, "The per-axis gain").
    #[arg(long)]
    pub learn_gain: bool,
}

/// `--gyro-delay`'s default, s (the paper's).
const DEFAULT_GYRO_DELAY_S: f64 = 0.02;

/// `--smooth`'s default, s.
const DEFAULT_SMOOTH_S: f64 = 0.1;

/// The longest time step between two used log rows, s: a longer one is a gap.
pub const MAX_LOG_STEP_S: f64 = 0.1;

/// `value` of `--option` in `[low, high]` (`low` excluded when `open_low`).
fn in_range(option: &str, value: f64, low: f64, open_low: bool, high: f64, why: &str) -> Result<(), CliError> {
    let low_ok = if open_low { value > low } else { value >= low };
    if value.is_finite() && low_ok && value <= high {
        return Ok(());
    }
    let bracket = if open_low { "(" } else { "[" };
    Err(CliError(format!(
        "--{option}: is {}, expected a number in {bracket}{}, {}]{why}",
        super::number(value),
        super::number(low),
        super::number(high)
    )))
}

fn riccati_params(args: &IdentifyArgs) -> Result<RiccatiParams, CliError> {
    let eye = nalgebra::Matrix4::identity();
    let weight = match args.constant_q {
        None => ChiWeight::Paper,
        Some(q) => ChiWeight::Constant(eye * q),
    };
    let params =
        RiccatiParams { q0: eye * args.q0, kkt: eye * args.kkt, weight, gamma: args.gamma, ..Default::default() };
    params.validate().map_err(|e| match e {
        RiccatiError::Parameter { name, .. } => {
            let (option, expected) = match name {
                "q0" => ("--q0", "a finite number > 0"),
                "kkt" => ("--kkt", "a finite number >= 0"),
                "Q" => ("--constant-q", "a finite number >= 0"),
                _ => ("--gamma", "a finite number > 0"),
            };
            CliError(format!("{option}: expected {expected}"))
        }
        other => CliError(other.to_string()),
    })?;
    in_range("gamma", args.gamma, 0.0, true, 1e6, "")?;
    in_range(
        "q0",
        args.q0,
        1e-15,
        false,
        10.0,
        " (Q0 = q0 I weighs the initial wrench error; larger values make eq. (11) too stiff to integrate at a log's step)",
    )?;
    in_range("kkt", args.kkt, 0.0, false, 1e6, "")?;
    if let Some(q) = args.constant_q {
        in_range("constant-q", q, 0.0, false, 1e6, "")?;
    }
    Ok(params)
}

/// How the EST file is written (atomically, see the module docs).
struct Est {
    path: String,
    w: AtomicFile,
}

impl Est {
    fn create(path: &std::path::Path, inputs: &Inputs) -> Result<Est, CliError> {
        let shown = path.display().to_string();
        let file = AtomicFile::create(path, inputs)?;
        let mut est = Est { path: shown, w: file };
        est.line(format_args!("t,tau_x,tau_y,tau_z,thrust,fault_rotor,alpha"))?;
        Ok(est)
    }

    fn line(&mut self, args: std::fmt::Arguments<'_>) -> Result<(), CliError> {
        writeln!(self.w, "{args}").map_err(|e| CliError(format!("{}: cannot write: {e}", self.path)))
    }

    fn commit(self) -> Result<(), CliError> {
        self.w.commit()?;
        Ok(())
    }
}

/// Run `identify`: exit 0 (fault or not, reported), 2 on bad input.
pub fn run(args: &IdentifyArgs) -> CliResult {
    let inputs = Inputs::new(&[args.log.as_str(), args.airframe.as_str()]);
    // Refuse an input as output before reading anything.
    inputs.check(&args.out)?;
    let airframe = Airframe::load(&args.airframe)?;
    let params = riccati_params(args)?;
    let mut identifier =
        Identifier::from_airframe(&airframe, params).map_err(|e| CliError(format!("{}: {e}", args.airframe)))?;
    let mut log = FlightSource::open(&args.log, &airframe)?;
    if !(args.isolate_after.is_finite() && args.isolate_after >= 0.0) {
        return Err(CliError("--isolate-after: expected a finite number of seconds >= 0".into()));
    }
    if !(args.smooth.is_finite() && args.smooth >= 0.0) {
        return Err(CliError("--smooth: expected a finite time constant in seconds >= 0".into()));
    }
    let mut config = MonitorConfig::default();
    config.alpha_threshold = args.alpha_threshold;
    config.min_confidence = args.min_confidence;
    config.hold_time = args.hold_time;
    config.input_time_constant = args.smooth;
    let mut decision = if !log.has_commands() {
        Decision::Off
    } else if args.detector == "glr" {
        let d = MonitorConfig::default();
        for (option, value, default) in [
            ("--alpha-threshold", args.alpha_threshold, d.alpha_threshold),
            ("--min-confidence", args.min_confidence, d.min_confidence),
            ("--hold-time", args.hold_time, d.hold_time),
            ("--smooth", args.smooth, DEFAULT_SMOOTH_S),
        ] {
            if value.to_bits() != default.to_bits() {
                tell!("warning: {option} applies to --detector paper only; the glr decision ignores it");
            }
        }
        if !(args.gyro_delay.is_finite() && (0.0..=MAX_GYRO_DELAY_S).contains(&args.gyro_delay)) {
            return Err(CliError(format!("--gyro-delay: expected a delay in [0, 1] s, got {}", args.gyro_delay)));
        }
        let mut config = DetectorConfig::default();
        config.gyro_noise = args.gyro_noise;
        config.minimum_loss = args.min_loss;
        config.learn_motor_lag = args.learn_motor_lag;
        config.learn_gain = args.learn_gain;
        config.validate().map_err(|e| match e {
            DetectorError::InvalidConfig { name: "minimum_loss", .. } => {
                CliError(format!("--min-loss: expected a number in [0, 1), got {}", args.min_loss))
            }
            _ => CliError(format!("--gyro-noise: expected a finite number > 0 (rad/s), got {}", args.gyro_noise)),
        })?;
        Decision::Glr(LogDetector::new(&airframe, config, args.gyro_delay)?)
    } else {
        let glr_default = DetectorConfig::default();
        for (option, given) in [
            ("--gyro-delay", args.gyro_delay.to_bits() != DEFAULT_GYRO_DELAY_S.to_bits()),
            ("--gyro-noise", args.gyro_noise.to_bits() != glr_default.gyro_noise.to_bits()),
            ("--min-loss", args.min_loss.to_bits() != glr_default.minimum_loss.to_bits()),
            ("--learn-motor-lag", args.learn_motor_lag),
            ("--learn-gain", args.learn_gain),
        ] {
            if given {
                return Err(CliError(format!(
                    "{option}: applies to --detector glr only; --detector paper has no such setting (drop {option}, or \
                     use --detector glr)"
                )));
            }
        }
        warn_about_decision_rule(&config);
        Decision::Paper(FaultMonitor::new(&airframe.allocation_matrix(), config).map_err(|e| match e {
            MonitorError::InvalidConfig { name, value, expected } => {
                CliError(format!("--{}: is {value}, expected {expected}", name.replace('_', "-")))
            }
            other => CliError(other.to_string()),
        })?)
    };

    let mut est = Est::create(&args.out, &inputs)?;
    let result = process(args, &mut log, &mut identifier, &mut decision, &mut est);
    est.commit()?;
    let stats = result?;
    if stats.samples < 2 {
        return Err(CliError(format!("{}: {} usable rows; expected at least two samples", args.log, stats.samples)));
    }
    summary(args, &airframe, &identifier, &decision, &stats, &log)?;
    Ok(ExitCode::SUCCESS)
}

/// A warning on stderr for each setting that makes the decision rule declare faults on
/// noise alone (accepted: someone may want to see the raw evidence).
fn warn_about_decision_rule(config: &MonitorConfig) {
    if config.hold_time == 0.0 {
        tell!(
            "warning: --hold-time 0: a single sample of evidence declares a fault, so sensor noise alone will \
             declare faults on a healthy flight (default {} s)",
            MonitorConfig::default().hold_time
        );
    }
    if config.min_confidence == 0.0 {
        tell!(
            "warning: --min-confidence 0: any rotor may be named, however ambiguous the deficit (default {})",
            MonitorConfig::default().min_confidence
        );
    }
}

/// Which fault decision runs over the log (`--detector`), if the log has commands.
enum Decision {
    /// No `cmd` columns: identification only.
    Off,
    /// The paper's: the identified wrench through Algorithm 1 and the hold-time rule.
    Paper(FaultMonitor),
    /// The sequential detector on the gyro.
    Glr(LogDetector),
}

impl Decision {
    /// Feed one used row; `armed` once `--isolate-after` has passed; `held` while the
    /// gyro is clipped or the identifier settles after it (the paper's monitor is not fed;
    /// the glr detector recognises the clipping itself).
    fn update(
        &mut self,
        t: f64,
        wrench: &[f64; 4],
        omega: &nalgebra::Vector3<f64>,
        commanded: &[f64],
        armed: bool,
        held: bool,
    ) -> Result<(), CliError> {
        match self {
            Decision::Off => {}
            Decision::Paper(m) => {
                if armed && !held {
                    m.update(t, wrench, commanded).map_err(|e| CliError(e.to_string()))?;
                }
            }
            Decision::Glr(g) => {
                g.update(t, omega, commanded, armed).map_err(|e| CliError(format!("t = {t} s: {e}")))?;
            }
        }
        Ok(())
    }

    /// The EST fault columns now: the last declared rotor (1-based, 0 if none; a
    /// parallel pair as `6|8`) and its current factor (empty if none).
    fn columns(&self) -> (String, String) {
        let none = || ("0".to_string(), String::new());
        match self {
            Decision::Off => none(),
            Decision::Paper(m) => match m.declarations().last() {
                Some(d) => ((d.rotor + 1).to_string(), format!("{}", m.alpha_estimates()[d.rotor])),
                None => none(),
            },
            Decision::Glr(g) => match (g.declarations().last(), g.factors()) {
                (Some(d), Some(f)) => (d.rotors_label(), format!("{}", f[d.rotor])),
                _ => none(),
            },
        }
    }
}

struct Stats {
    /// The gyro's flat tops (clipping).
    clip: FlatTop,
    samples: u64,
    skipped: u64,
    first_skipped: Option<(String, String)>,
    first_time: f64,
    last_time: f64,
}

fn process(
    args: &IdentifyArgs,
    log: &mut FlightSource,
    identifier: &mut Identifier,
    decision: &mut Decision,
    est: &mut Est,
) -> Result<Stats, CliError> {
    let mut stats = Stats {
        clip: FlatTop::gyro(),
        samples: 0,
        skipped: 0,
        first_skipped: None,
        first_time: f64::NAN,
        last_time: f64::NAN,
    };
    let mut previous: Option<f64> = None;
    while let Some(row) = log.next_row()? {
        match row {
            Row::Missing { t, column } => {
                stats.skipped += 1;
                if stats.first_skipped.is_none() {
                    stats.first_skipped = Some((log.place(), column));
                }
                let (rotor, alpha) = decision.columns();
                // A time that did not read is written empty, as the wrench is.
                let t = if t.is_nan() { String::new() } else { t.to_string() };
                est.line(format_args!("{t},,,,,{rotor},{alpha}"))?;
            }
            Row::Sample { t, omega, velocity, rotation } => {
                let dt = previous.map_or(0.0, |p| t - p);
                if dt > MAX_LOG_STEP_S {
                    return Err(CliError(format!(
                        "{}: {}, column `t`: a time step of {dt} s after t = {} s; expected at most {MAX_LOG_STEP_S} s \
                         between rows (a gap in the log: the identifier integrates eq. (11) across each step){}",
                        args.log,
                        log.place(),
                        previous.unwrap_or(f64::NAN),
                        log.gap_note(previous.unwrap_or(f64::NAN), t)
                    )));
                }
                let wrench = *identifier.step(dt, &omega, &velocity, &rotation).map_err(|e| {
                    let hint = match e {
                        IdentificationError::Riccati(RiccatiError::NotPositiveDefinite { .. })
                            if args.gamma < 1.0 || args.constant_q.is_some() =>
                        {
                            " (try a larger --gamma, or drop --constant-q)".to_string()
                        }
                        IdentificationError::Riccati(RiccatiError::NotPositiveDefinite { .. }) => format!(
                            " (gamma >= 1 with the paper's weight is attainable, so eq. (11) could not be integrated over \
                             this step of {dt} s with --q0 {} and --kkt {}: try values nearer the paper's, {PAPER_Q0} and {PAPER_KKT})",
                            args.q0, args.kkt
                        ),
                        _ => String::new(),
                    };
                    CliError(format!("{}: {} (t = {t} s): {e}{hint}", args.log, log.place()))
                })?;
                if previous.is_none() {
                    stats.first_time = t;
                }
                previous = Some(t);
                stats.samples += 1;
                stats.last_time = t;
                let armed = t - stats.first_time >= args.isolate_after;
                let clipped = stats.clip.update(t, &omega);
                // Held while clipped and for --isolate-after after each flat top (the
                // identifier's transient on the clipped rows).
                let held = clipped || stats.clip.intervals().last().is_some_and(|c| t - c.end < args.isolate_after);
                decision
                    .update(t, &wrench, &omega, log.commanded_effect(), armed, held)
                    .map_err(|e| CliError(format!("{}: {} (t = {t} s): {}", args.log, log.place(), e.0)))?;
                let (rotor, alpha) = decision.columns();
                let [tx, ty, tz, th] = wrench;
                est.line(format_args!("{t},{tx},{ty},{tz},{th},{rotor},{alpha}"))?;
            }
        }
    }
    if stats.samples == 0 && stats.skipped == 0 {
        return Err(CliError(format!("{}: no data rows after the header; expected at least two samples", args.log)));
    }
    Ok(stats)
}

fn summary(
    args: &IdentifyArgs,
    airframe: &Airframe,
    identifier: &Identifier,
    decision: &Decision,
    stats: &Stats,
    log: &FlightSource,
) -> Result<(), CliError> {
    say!(
        "identify: {} on {} ({} rotors): {} rows used, {} skipped, t = {} .. {} s",
        args.log,
        airframe.name(),
        airframe.rotor_count(),
        stats.samples,
        stats.skipped,
        stats.first_time,
        stats.last_time
    );
    if let Some((place, column)) = &stats.first_skipped {
        say!("skipped rows: no finite value in a used column (first: {place}, column `{column}`)");
    }
    if let FlightSource::Px4 { flight, .. } = log {
        px4_summary(&args.log, flight)?;
    }
    for c in stats.clip.intervals() {
        say!(
            "clipped: the gyro is flat at {} rad/s on axis {} from t = {} to {} s ({} rows): no fault is declared or refined from them",
            c.level,
            c.axes_label(),
            c.start,
            c.end,
            c.samples
        );
    }
    let w = identifier.wrench();
    say!("final wrench: tau = ({:.6}, {:.6}, {:.6}) N m, thrust = {:.6} N", w[0], w[1], w[2], w[3]);
    let factors = |f: &[f64]| f.iter().map(|a| format!("{a:.4}")).collect::<Vec<_>>().join(", ");
    match decision {
        Decision::Off => match log {
            FlightSource::Px4 { flight, .. } => {
                say!("isolation: off ({})", flight.motors_off.as_deref().unwrap_or("no motor outputs"))
            }
            FlightSource::Csv(_) => say!("isolation: off (the log has no cmd1..cmd{} columns)", airframe.rotor_count()),
        },
        Decision::Paper(m) => {
            if let Some(d) = m.declarations().first() {
                say!(
                    "fault: rotor {} declared at t = {} s (evidence from t = {} s), alpha = {:.4}",
                    d.rotor + 1,
                    d.time,
                    d.onset,
                    d.alpha
                );
                for later in m.declarations().iter().skip(1) {
                    say!(
                        "fault: rotor {} declared at t = {} s, alpha = {:.4}",
                        later.rotor + 1,
                        later.time,
                        later.alpha
                    );
                }
                say!("fault factors at the end: [{}]", factors(m.alpha_estimates()));
            } else if let Some(reason) = m.unavailable() {
                say!("isolation: no rotor can be named on this airframe: {reason}");
            } else {
                say!("fault: none declared");
            }
        }
        Decision::Glr(g) => {
            say!("decision: glr (the sequential detector on the gyro)");
            let steps = g.steps();
            let limit = MAX_DECISION_STEP * 1e3;
            if steps.all_gaps() {
                let message = format!(
                    "glr: this log is too slow for the decision: its shortest step is {:.3} ms ({:.1} Hz), and the \
                     decision supports steps up to {limit} ms (logs of 100 Hz to 1 kHz); it made no decision \
                     (try --detector paper)",
                    steps.shortest * 1e3,
                    1.0 / steps.shortest
                );
                eprintln!("warning: {message}");
                say!("{message}");
            } else if steps.gaps > 0 {
                let message = format!(
                    "glr: {} of {} steps are longer than {limit} ms (the longest {:.3} ms, {:.1} Hz): the decision \
                     supports steps up to {limit} ms and was not made across them",
                    steps.gaps,
                    steps.count,
                    steps.longest * 1e3,
                    1.0 / steps.longest
                );
                eprintln!("warning: {message}");
                say!("{message}");
            }
            for d in g.declarations() {
                match d.partner {
                    None => say!("fault: rotor {} declared at t = {} s, factor = {:.4}", d.rotor + 1, d.time, d.factor),
                    Some(_) => say!(
                        "fault: rotors {} declared at t = {} s, factor = {:.4} each (parallel columns: the pair's lost effect is known, not which rotor lost it)",
                        d.rotors_label(),
                        d.time,
                        d.factor
                    ),
                }
            }
            if let Some(d) = g.detector() {
                let b = d.disturbance();
                say!(
                    "glr estimates at the end: noise scale {:.5} rad/s, gain ({:.3}, {:.3}, {:.3}), motor-lag error {:.4} s, disturbance ({:.3}, {:.3}, {:.3}) rad/s^2",
                    d.noise_scale(),
                    d.nuisance_gain().x,
                    d.nuisance_gain().y,
                    d.nuisance_gain().z,
                    d.motor_lag_error(),
                    b.x,
                    b.y,
                    b.z
                );
            }
            for w in g.withdrawn() {
                say!(
                    "withdrawn: rotor {} (declared at t = {} s; its refined loss is below --min-loss)",
                    w.rotors_label(),
                    w.time
                );
            }
            match g.factors() {
                Some(f) if !g.declarations().is_empty() => say!("fault factors at the end: [{}]", factors(f)),
                _ => say!("fault: none declared"),
            }
        }
    }
    Ok(())
}

/// Where the rows come from: this project's CSV, or a PX4 ULog read and aligned
/// ([`rotor_ftc::identification::px4_log`]).
enum FlightSource {
    Csv(LogReader<rotor_ftc::files::LineBound<File>>),
    Px4 {
        flight: Px4Flight,
        /// The next row.
        next: usize,
        /// `W̄ = ω²` of the last row.
        commanded: Vec<f64>,
    },
}

impl FlightSource {
    /// A ULog (by its magic bytes, or a `.ulg` name) or a CSV log.
    fn open(path: &str, airframe: &Airframe) -> Result<FlightSource, CliError> {
        let mut head = [0u8; 7];
        let ulog_bytes = File::open(path)
            .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
            .is_ok_and(|()| rotor_ftc::identification::ulog::has_magic(&head));
        if ulog_bytes || path.ends_with(".ulg") {
            let flight = read_px4_log(path, airframe).map_err(|e| CliError(e.to_string()))?;
            return Ok(FlightSource::Px4 { flight, next: 0, commanded: vec![0.0; airframe.rotor_count()] });
        }
        Ok(FlightSource::Csv(LogReader::open(path, airframe.rotor_count())?))
    }

    fn has_commands(&self) -> bool {
        match self {
            FlightSource::Csv(r) => r.has_commands(),
            FlightSource::Px4 { flight, .. } => !flight.speeds.is_empty(),
        }
    }

    fn commanded_effect(&self) -> &[f64] {
        match self {
            FlightSource::Csv(r) => r.commanded_effect(),
            FlightSource::Px4 { commanded, .. } => commanded,
        }
    }

    /// The last row, for messages: `line 12` of a CSV, `row 12` of a ULog (1-based).
    fn place(&self) -> String {
        match self {
            FlightSource::Csv(r) => format!("line {}", r.line()),
            FlightSource::Px4 { flight, next, .. } => format!("row {next} (a `{}` sample)", flight.rate_topic),
        }
    }

    /// A note on a gap between `from` and `to` s: the dropout the logger recorded there.
    fn gap_note(&self, from: f64, to: f64) -> String {
        let FlightSource::Px4 { flight, .. } = self else { return String::new() };
        flight
            .dropouts
            .iter()
            .find(|d| d.t >= from - 1e-3 && d.t <= to)
            .map(|d| format!("; the logger recorded a dropout of {} ms at t = {} s", d.duration * 1e3, d.t))
            .unwrap_or_default()
    }

    fn next_row(&mut self) -> Result<Option<Row>, CliError> {
        match self {
            FlightSource::Csv(r) => Ok(r.next_row()?),
            FlightSource::Px4 { flight, next, commanded } => {
                let row = flight.log_row(*next, commanded);
                *next += 1;
                Ok(row)
            }
        }
    }
}

/// What was read from a PX4 log, and its warnings (on stderr).
fn px4_summary(path: &str, flight: &Px4Flight) -> Result<(), CliError> {
    let steps: Vec<f64> = flight.rows.windows(2).map(|w| (w[1].t - w[0].t) * 1e3).collect();
    let (lo, hi) = steps.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &s| (lo.min(s), hi.max(s)));
    say!(
        "ulog: rows on `{}` ({} rows, steps {:.3} .. {:.3} ms); attitude, velocity{} and motors as their latest sample at or before each row",
        flight.rate_topic,
        flight.rows.len(),
        lo,
        hi,
        if flight.rows.first().is_some_and(|r| r.specific_force.is_some()) { ", specific force" } else { "" }
    );
    if let Some(topic) = flight.motor_topic {
        say!("motors: `{topic}` through the airframe's [motor] map (or its default, docs/src/px4.md)");
    }
    if flight.rows_before_all_topics > 0 {
        say!("ulog: {} rows before every topic had a sample were left out", flight.rows_before_all_topics);
    }
    if flight.rates_out_of_order > 0 {
        eprintln!(
            "warning: {path}: {} `{}` samples whose time did not increase were left out",
            flight.rates_out_of_order, flight.rate_topic
        );
    }
    for d in &flight.dropouts {
        eprintln!("warning: {path}: the logger dropped {} ms of data at t = {} s", d.duration * 1e3, d.t);
    }
    if let Some(c) = flight.truncated {
        eprintln!(
            "warning: {path}: the file ends inside a message at byte {} (a log cut short, as a crash leaves it); read up \
             to the last complete message, t = {} s",
            c.offset, c.last_t
        );
    }
    Ok(())
}
