//! The command-line interface: one file per subcommand. Exit status 0 for success,
//! 1 for a valid input with a negative verdict (e.g. `check` on a non-isolable
//! airframe), 2 for bad input (with a message naming the file, field and what was
//! expected).

pub mod check;
pub mod identify;
pub mod isolate;
pub mod simulate;

use std::process::ExitCode;

/// A failure the user must fix: printed as `error: {message}`, exit status 2.
#[derive(Debug)]
pub struct CliError(pub String);

impl<E: std::error::Error> From<E> for CliError {
    fn from(e: E) -> Self {
        CliError(e.to_string())
    }
}

/// What a subcommand returns: its exit status, or a bad-input error.
pub type CliResult = Result<ExitCode, CliError>;
