//! `rotor-ftc import-px4 FILE [-o airframe.toml]`: a PX4 parameter set (airframe script
//! or QGroundControl `.params`) as the native TOML airframe file.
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

/// Arguments of `rotor-ftc import-px4`.
#[derive(Debug, Args)]
pub struct ImportPx4Args {
    /// The PX4 parameter file.
    pub file: String,
    /// Write the TOML airframe here instead of to stdout.
    #[arg(short, long, value_name = "airframe.toml")]
    pub output: Option<String>,
}

/// Run `import-px4`: exit 0 with the file written, 2 on bad input. The output is
/// written atomically and never over the input (also through a link).
pub fn run(args: &ImportPx4Args) -> CliResult {
    let text = read_text(Path::new(&args.file), MAX_TEXT_BYTES)
        .map_err(|e| CliError(format!("{}: cannot read the file: {e}", args.file)))?;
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
