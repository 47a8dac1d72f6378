//! `rotor-ftc import-px4 FILE [-o airframe.toml]`: a PX4 parameter set (airframe script,
//! QGroundControl `.params`, or the `CA_*` parameters of a flight log `.ulg`) as the native
//! TOML airframe file.
//!
//! The geometry, spins and coefficient ratios are PX4's (see `airframe::px4`); mass,
//! inertia and speed limits are not PX4 parameters and are left out, so the written file
//! is geometry only: `check` reads it as is, `simulate` asks for the missing fields.

use std::io::Write;
use std::path::Path;
use std::process::ExitCode;

use clap::Args;

use super::{CliError, CliResult};
use rotor_ftc::airframe::{file, px4};
use rotor_ftc::files::{read_text, AtomicFile, FilesError, Inputs, MAX_TEXT_BYTES};
use rotor_ftc::identification::px4_log::{control_allocation_script, read_ulog_parameters};
use rotor_ftc::identification::ulog;

/// Arguments of `rotor-ftc import-px4`.
#[derive(Debug, Args)]
pub struct ImportPx4Args {
    /// The PX4 parameter file, or a PX4 flight log (.ulg, PX4 >= 1.13: its CA_* parameters).
    pub file: String,
    /// Write the TOML airframe here instead of to stdout.
    #[arg(short, long, value_name = "airframe.toml")]
    pub output: Option<String>,
}

/// Run `import-px4`: exit 0 with the file written, 2 on bad input. The output is
/// written atomically and never over the input (also through a link).
pub fn run(args: &ImportPx4Args) -> CliResult {
    let mut head = [0u8; 7];
    let is_ulog = std::fs::File::open(&args.file)
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut head))
        .is_ok_and(|()| ulog::has_magic(&head));
    let text = if is_ulog || args.file.ends_with(".ulg") {
        // A flight log: its CA_* parameters, as parameter lines.
        let parameters = read_ulog_parameters(&args.file).map_err(|e| CliError(e.to_string()))?;
        if !parameters.contains_key("CA_ROTOR_COUNT") {
            return Err(CliError(format!(
                "{}: the log has no CA_ROTOR_COUNT parameter; expected the control-allocation geometry (CA_ROTOR*), \
                 which PX4 logs from version 1.13 on",
                args.file
            )));
        }
        control_allocation_script(&parameters)
    } else {
        read_text(Path::new(&args.file), MAX_TEXT_BYTES)
            .map_err(|e| CliError(format!("{}: cannot read the file: {e}", args.file)))?
    };
    let airframe = px4::from_px4_str(&text, &args.file)?;
    let header = format!(
        "# Imported by `rotor-ftc import-px4` from {}.\n# Geometry only: add mass, inertia and max_speed \
         (rad/s) to simulate.\n",
        args.file
    );
    let out = header + &file::to_toml_string(&airframe);
    match &args.output {
        Some(path) => {
            let cannot = |e: &dyn std::fmt::Display| CliError(format!("{path}: cannot write the file: {e}"));
            let mut f = AtomicFile::create(Path::new(path), &Inputs::new(&[&args.file])).map_err(|e| match e {
                FilesError::SameAsInput { .. } | FilesError::NotARegularFile { .. } => CliError(format!("{e}")),
                e => cannot(&e),
            })?;
            f.write_all(out.as_bytes()).map_err(|e| cannot(&e))?;
            f.commit().map_err(|e| cannot(&e))?;
        }
        None => super::emit(&out)?,
    }
    Ok(ExitCode::SUCCESS)
}
