//! The command-line interface: one file per subcommand. Exit status 0 for success,
//! 1 for a valid input with a negative verdict (e.g. `check` on a non-isolable
//! airframe), 2 for bad input (with a message naming the file, field and what was
//! expected).

/// `say!(...)`: one line to stdout through [`emit`] (`?` on its error; used in the
/// subcommands' modules, whose parent holds `emit`), in place of
/// `println!`, which panics on a full disk or a closed pipe.
macro_rules! say {
    ($($arg:tt)*) => {
        super::emit(&format!("{}\n", format_args!($($arg)*)))?
    };
}

/// `tell!(...)`: one line to stderr through [`tell`], in place of `eprintln!`, which
/// panics when stderr is full or closed (`2>/dev/full`, a reader that has gone).
macro_rules! tell {
    ($($arg:tt)*) => {
        super::tell(&format!("{}\n", format_args!($($arg)*)))
    };
}

pub mod campaign;
pub mod check;
pub mod design;
pub mod identify;
pub mod import_px4;
pub mod isolate;
pub mod paper;
pub mod scenario_args;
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

/// Write `text` to stdout. A closed pipe (`rotor-ftc … | head`) is not an error: what
/// nobody reads is dropped quietly (every file of the command is written before it
/// prints). Any other failure (`> /dev/full`) is an error naming stdout.
pub fn emit(text: &str) -> Result<(), CliError> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(CliError(format!("stdout: cannot write the output: {e}"))),
        Ok(()) => Ok(()),
    }
}

/// Write `text` to stderr, ignoring a failure: a message that cannot be shown (stderr
/// full or closed) must not turn a clean exit status into a panic (exit 101); the
/// status still says what happened.
pub fn tell(text: &str) {
    use std::io::Write;
    let mut err = std::io::stderr().lock();
    let _ = err.write_all(text.as_bytes()).and_then(|()| err.flush());
}

/// Show a progress line on stderr: rewritten in place on a terminal, one line per
/// call otherwise (so a CI log stays readable). Call [`end_progress`] after the last.
pub fn progress(line: &str) {
    use std::io::{IsTerminal, Write};
    let mut err = std::io::stderr();
    if err.is_terminal() {
        let _ = write!(err, "\r{line}");
        let _ = err.flush();
    } else {
        let _ = writeln!(err, "{line}");
    }
}

/// Finish the progress line started by [`progress`] (a newline on a terminal).
pub fn end_progress() {
    use std::io::IsTerminal;
    if std::io::stderr().is_terminal() {
        tell("\n");
    }
}

/// `rows` as a text table for people: each column padded to its widest cell, two spaces
/// between columns, trailing spaces trimmed, and a rule of dashes under the first row (the
/// header).
pub fn text_table(rows: &[Vec<String>]) -> String {
    use std::fmt::Write as _;
    let cols = rows.iter().map(Vec::len).max().unwrap_or(0);
    let widths: Vec<usize> =
        (0..cols).map(|c| rows.iter().map(|r| r.get(c).map_or(0, |x| x.chars().count())).max().unwrap_or(0)).collect();
    let mut out = String::new();
    for (k, row) in rows.iter().enumerate() {
        let line: Vec<String> = row.iter().zip(&widths).map(|(x, w)| format!("{x:<w$}")).collect();
        let _ = writeln!(out, "{}", line.join("  ").trim_end());
        if k == 0 {
            let _ = writeln!(out, "{}", widths.iter().map(|w| "-".repeat(*w)).collect::<Vec<_>>().join("  "));
        }
    }
    out
}

/// A number for a message: plain for ordinary magnitudes, `1e308` style otherwise.
pub fn number(v: f64) -> String {
    rotor_ftc::text::number(v)
}

#[cfg(test)]
mod tests {
    use super::text_table;

    #[test]
    fn a_text_table_pads_each_column_to_its_widest_cell_and_rules_the_header() {
        let rows = vec![
            vec!["rotor".to_string(), "acai".to_string()],
            vec!["1".to_string(), "0.1234".to_string()],
            vec!["10".to_string(), "-".to_string()],
        ];
        assert_eq!(text_table(&rows), "rotor  acai\n-----  ------\n1      0.1234\n10     -\n");
        assert_eq!(text_table(&[]), "");
    }
}
