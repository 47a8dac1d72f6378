//! `rotor-ftc identify AIRFRAME LOG.csv --out EST.csv [options]`: the H∞ identifier
//! (§3.1) over a flight log, and the fault decision rule of
//! `rotor_ftc::isolation::monitor` on its output when the log has commanded speeds.
//!
//! EST.csv has one row per log row, `t,tau_x,tau_y,tau_z,thrust,fault_rotor,alpha`:
//! the wrench estimate after that row (empty for a skipped row), the last declared
//! rotor (1-based, `0` while none) and its running fault factor (empty while none).
//! Rows are written as they are computed, so when a later row turns out to be bad
//! (exit 2) every row before it is already in EST.csv.

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;

use super::{CliError, CliResult};
use rotor_ftc::airframe::Airframe;
use rotor_ftc::identification::log::{LogReader, Row};
use rotor_ftc::identification::riccati::{PAPER_KKT, PAPER_Q0};
use rotor_ftc::identification::{ChiWeight, IdentificationError, Identifier, RiccatiError, RiccatiParams};
use rotor_ftc::ftc::fault_loop::{GyroChannel, Timing};
use rotor_ftc::isolation::detector::{DetectorConfig, DetectorEvent};
use rotor_ftc::isolation::monitor::{Declaration, FaultMonitor, MonitorConfig, MonitorError};
use rotor_ftc::simulation::motors::{MOTOR_NATURAL_FREQUENCY, MOTOR_TWO_ZETA};
use rotor_ftc::simulation::sensors::Delays;

/// Arguments of `rotor-ftc identify`.
#[derive(Debug, Args)]
pub struct IdentifyArgs {
    /// A preset name or an airframe file (.toml or PX4 parameters); it must give the
    /// mass and the inertia.
    pub airframe: String,
    /// The flight log (CSV: t, wx..wz, vx..vz, r11..r33, optionally cmd1..cmdn).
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
    /// survive sensor noise at 1 kHz (see the README).
    #[arg(long, default_value_t = 0.1, allow_hyphen_values = true)]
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
    /// The fault decision: `paper` (the identifier's wrench, Algorithm 1 and the options
    /// above) or `glr` (the sequential detector on the gyro, `rotor_ftc::isolation::detector`,
    /// with the commands through the nominal motor model and the gyro delay below).
    #[arg(long, value_parser = ["paper", "glr"], default_value = "paper")]
    pub detector: String,
    /// glr: the log's gyro delay, s (the paper's: 0.02).
    #[arg(long, default_value_t = 0.02, allow_hyphen_values = true)]
    pub gyro_delay: f64,
    /// glr: the gyro noise, rad/s per axis and sample (the paper's: 0.001).
    #[arg(long, default_value_t = 0.001, allow_hyphen_values = true)]
    pub gyro_noise: f64,
}

/// The sequential detector over a log: built at the second sample (the motor model's
/// step is the log's), fed each row's rate with the previous row's command (a row's
/// command drives the motors until the next row).
struct GyroLog {
    airframe: Airframe,
    config: DetectorConfig,
    delay: f64,
    channel: Option<GyroChannel>,
    previous: Option<(f64, Vec<f64>, nalgebra::Vector3<f64>)>,
}

impl GyroLog {
    fn update(&mut self, t: f64, omega: &nalgebra::Vector3<f64>, commanded: &[f64], armed: bool) -> Result<Option<Declaration>, CliError> {
        let Some((t0, previous, omega0)) = self.previous.take() else {
            self.previous = Some((t, commanded.to_vec(), *omega));
            return Ok(None);
        };
        if self.channel.is_none() {
            let timing = Timing {
                step: t - t0,
                delays: Delays { angular_velocity: self.delay, ..Delays::NONE },
                motor_two_zeta: MOTOR_TWO_ZETA,
                motor_natural_frequency: MOTOR_NATURAL_FREQUENCY,
            };
            let mut channel =
                GyroChannel::new(&self.airframe, timing, self.config).map_err(|e| CliError(e.to_string()))?;
            channel.update(t0, &omega0, &previous, false).map_err(|e| CliError(e.to_string()))?;
            self.channel = Some(channel);
        }
        // Invariant: set just above.
        let Some(channel) = self.channel.as_mut() else { return Ok(None) };
        let event = channel.update(t, omega, &previous, armed).map_err(|e| CliError(format!("t = {t} s: {e}")))?;
        self.previous = Some((t, commanded.to_vec(), *omega));
        Ok(match event {
            DetectorEvent::Declared(d) => Some(d),
            _ => None,
        })
    }

    fn declarations(&self) -> &[Declaration] {
        self.channel.as_ref().map_or(&[], |c| c.detector().declarations())
    }

    fn factors(&self) -> Option<&[f64]> {
        self.channel.as_ref().map(|c| c.detector().factors())
    }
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
    Ok(params)
}

/// How the EST file is written.
struct Est {
    path: String,
    w: BufWriter<File>,
}

impl Est {
    fn create(path: &std::path::Path) -> Result<Est, CliError> {
        let shown = path.display().to_string();
        let file = File::create(path).map_err(|e| CliError(format!("{shown}: cannot create: {e}")))?;
        let mut est = Est { path: shown, w: BufWriter::new(file) };
        est.line(format_args!("t,tau_x,tau_y,tau_z,thrust,fault_rotor,alpha"))?;
        Ok(est)
    }

    fn line(&mut self, args: std::fmt::Arguments<'_>) -> Result<(), CliError> {
        writeln!(self.w, "{args}").map_err(|e| CliError(format!("{}: cannot write: {e}", self.path)))
    }

    fn flush(&mut self) -> Result<(), CliError> {
        self.w.flush().map_err(|e| CliError(format!("{}: cannot write: {e}", self.path)))
    }
}

/// Run `identify`: exit 0 (fault or not, reported), 2 on bad input.
pub fn run(args: &IdentifyArgs) -> CliResult {
    let airframe = Airframe::load(&args.airframe)?;
    let params = riccati_params(args)?;
    let mut identifier =
        Identifier::from_airframe(&airframe, params).map_err(|e| CliError(format!("{}: {e}", args.airframe)))?;
    let n = airframe.rotor_count();
    let mut log = LogReader::open(&args.log, n)?;
    if !(args.isolate_after.is_finite() && args.isolate_after >= 0.0) {
        return Err(CliError("--isolate-after: expected a finite number of seconds >= 0".into()));
    }
    if !(args.smooth.is_finite() && args.smooth >= 0.0) {
        return Err(CliError("--smooth: expected a finite time constant in seconds >= 0".into()));
    }
    let config = MonitorConfig {
        alpha_threshold: args.alpha_threshold,
        min_confidence: args.min_confidence,
        hold_time: args.hold_time,
        input_time_constant: args.smooth,
        ..MonitorConfig::default()
    };
    if args.detector == "glr" {
        return run_glr(args, &airframe, identifier, log);
    }
    let mut monitor = if log.has_commands() {
        Some(FaultMonitor::new(&airframe.allocation_matrix(), config).map_err(|e| match e {
            MonitorError::InvalidConfig { name, value, expected } => {
                CliError(format!("--{}: is {value}, expected {expected}", name.replace('_', "-")))
            }
            other => CliError(other.to_string()),
        })?)
    } else {
        None
    };

    let mut est = Est::create(&args.out)?;
    let result = process(args, &mut log, &mut identifier, monitor.as_mut(), &mut est);
    est.flush()?;
    let stats = result?;
    if stats.samples < 2 {
        return Err(CliError(format!("{}: {} usable rows; expected at least two samples", args.log, stats.samples)));
    }
    summary(args, &airframe, &identifier, monitor.as_ref(), &stats, log.has_commands());
    Ok(ExitCode::SUCCESS)
}

/// `identify --detector glr`: the identifier for the EST wrench columns, the sequential
/// detector for the fault columns (rotor 1-based, its factor).
fn run_glr(args: &IdentifyArgs, airframe: &Airframe, mut identifier: Identifier, mut log: LogReader<File>) -> CliResult {
    if !log.has_commands() {
        return Err(CliError(format!(
            "{}: --detector glr needs the commanded speeds cmd1..cmd{}",
            args.log,
            airframe.rotor_count()
        )));
    }
    if !(args.gyro_delay.is_finite() && args.gyro_delay >= 0.0) {
        return Err(CliError("--gyro-delay: expected a finite number of seconds >= 0".into()));
    }
    let config = DetectorConfig { gyro_noise: args.gyro_noise, ..DetectorConfig::default() };
    config.validate().map_err(|_| CliError("--gyro-noise: expected a finite number > 0 (rad/s)".into()))?;
    let mut gyro = GyroLog { airframe: airframe.clone(), config, delay: args.gyro_delay, channel: None, previous: None };
    let mut est = Est::create(&args.out)?;
    let (mut first, mut previous, mut samples) = (f64::NAN, None::<f64>, 0u64);
    let result = (|| -> Result<(), CliError> {
        while let Some(row) = log.next_row()? {
            let fault = |gyro: &GyroLog| match (gyro.declarations().last(), gyro.factors()) {
                (Some(d), Some(f)) => (d.rotor + 1, format!("{}", f[d.rotor])),
                _ => (0, String::new()),
            };
            let (t, omega, velocity, rotation) = match row {
                Row::Sample { t, omega, velocity, rotation } => (t, omega, velocity, rotation),
                Row::Missing { t, .. } => {
                    let (rotor, alpha) = fault(&gyro);
                    est.line(format_args!("{t},,,,,{rotor},{alpha}"))?;
                    continue;
                }
            };
            let dt = previous.map_or(0.0, |p| t - p);
            let wrench = *identifier
                .step(dt, &omega, &velocity, &rotation)
                .map_err(|e| CliError(format!("{}: line {} (t = {t} s): {e}", args.log, log.line())))?;
            if previous.is_none() {
                first = t;
            }
            previous = Some(t);
            samples += 1;
            gyro.update(t, &omega, log.commanded_effect(), t - first >= args.isolate_after)?;
            let (rotor, alpha) = fault(&gyro);
            let [tx, ty, tz, th] = wrench;
            est.line(format_args!("{t},{tx},{ty},{tz},{th},{rotor},{alpha}"))?;
        }
        Ok(())
    })();
    est.flush()?;
    result?;
    if samples < 2 {
        return Err(CliError(format!("{}: {samples} usable rows; expected at least two samples", args.log)));
    }
    println!("identify: {} on {} ({} rotors): {samples} rows used, decision glr", args.log, airframe.name(), airframe.rotor_count());
    for d in gyro.declarations() {
        println!("fault: rotor {} declared at t = {} s, factor = {:.4}", d.rotor + 1, d.time, d.factor);
    }
    match gyro.factors() {
        Some(f) if !gyro.declarations().is_empty() => {
            let f: Vec<String> = f.iter().map(|a| format!("{a:.4}")).collect();
            println!("fault factors at the end: [{}]", f.join(", "));
        }
        _ => println!("fault: none declared"),
    }
    Ok(ExitCode::SUCCESS)
}

struct Stats {
    samples: u64,
    skipped: u64,
    first_skipped: Option<(u64, String)>,
    first_time: f64,
    last_time: f64,
    first: Option<Declaration>,
}

fn process(
    args: &IdentifyArgs,
    log: &mut LogReader<File>,
    identifier: &mut Identifier,
    mut monitor: Option<&mut FaultMonitor>,
    est: &mut Est,
) -> Result<Stats, CliError> {
    let mut stats =
        Stats { samples: 0, skipped: 0, first_skipped: None, first_time: f64::NAN, last_time: f64::NAN, first: None };
    let mut previous: Option<f64> = None;
    let mut declared: Option<usize> = None;
    while let Some(row) = log.next_row()? {
        let fault = |monitor: &Option<&mut FaultMonitor>, declared: Option<usize>| match (monitor, declared) {
            (Some(m), Some(r)) => (r + 1, format!("{}", m.alpha_estimates()[r])),
            _ => (0, String::new()),
        };
        match row {
            Row::Missing { t, column } => {
                stats.skipped += 1;
                if stats.first_skipped.is_none() {
                    stats.first_skipped = Some((log.line(), column));
                }
                let (rotor, alpha) = fault(&monitor, declared);
                est.line(format_args!("{t},,,,,{rotor},{alpha}"))?;
            }
            Row::Sample { t, omega, velocity, rotation } => {
                let dt = previous.map_or(0.0, |p| t - p);
                let wrench = *identifier.step(dt, &omega, &velocity, &rotation).map_err(|e| {
                    let hint = match e {
                        IdentificationError::Riccati(RiccatiError::NotPositiveDefinite { .. }) => {
                            " (try a larger --gamma, or drop --constant-q)"
                        }
                        _ => "",
                    };
                    CliError(format!("{}: line {} (t = {t} s): {e}{hint}", args.log, log.line()))
                })?;
                if previous.is_none() {
                    stats.first_time = t;
                }
                previous = Some(t);
                stats.samples += 1;
                stats.last_time = t;
                if let Some(m) = monitor.as_deref_mut() {
                    if t - stats.first_time >= args.isolate_after {
                        if let Some(d) =
                            m.update(t, &wrench, log.commanded_effect()).map_err(|e| CliError(e.to_string()))?
                        {
                            declared = Some(d.rotor);
                            stats.first.get_or_insert(d);
                        }
                    }
                }
                let (rotor, alpha) = fault(&monitor, declared);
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
    monitor: Option<&FaultMonitor>,
    stats: &Stats,
    has_commands: bool,
) {
    println!(
        "identify: {} on {} ({} rotors): {} rows used, {} skipped, t = {} .. {} s",
        args.log,
        airframe.name(),
        airframe.rotor_count(),
        stats.samples,
        stats.skipped,
        stats.first_time,
        stats.last_time
    );
    if let Some((line, column)) = &stats.first_skipped {
        println!("skipped rows: no finite value in a used column (first: line {line}, column `{column}`)");
    }
    let w = identifier.wrench();
    println!("final wrench: tau = ({:.6}, {:.6}, {:.6}) N m, thrust = {:.6} N", w[0], w[1], w[2], w[3]);
    match monitor {
        None if !has_commands => {
            println!("isolation: off (the log has no cmd1..cmd{} columns)", airframe.rotor_count())
        }
        None => {}
        Some(m) => {
            if let Some(d) = stats.first {
                println!(
                    "fault: rotor {} declared at t = {} s (evidence from t = {} s), alpha = {:.4}",
                    d.rotor + 1,
                    d.time,
                    d.onset,
                    d.alpha
                );
                for later in m.declarations().iter().skip(1) {
                    println!(
                        "fault: rotor {} declared at t = {} s, alpha = {:.4}",
                        later.rotor + 1,
                        later.time,
                        later.alpha
                    );
                }
                let alphas: Vec<String> = m.alpha_estimates().iter().map(|a| format!("{a:.4}")).collect();
                println!("fault factors at the end: [{}]", alphas.join(", "));
            } else if let (Some(reason), true) = (m.unavailable(), m.declarations().is_empty()) {
                println!("isolation: no rotor can be named on this airframe: {reason}");
            } else {
                println!("fault: none declared");
            }
        }
    }
}
