//! What `simulate` and `campaign` read the same way: `--set KEY=VALUE` overrides (and
//! `KEY=V1,V2` sweeps) and the files a scenario run reads.

use std::path::{Path, PathBuf};

use super::CliError;
use rotor_ftc::campaign::grid;
use rotor_ftc::files::{read_text, MAX_TEXT_BYTES};

/// `KEY=VALUE` → `(key, value)`; the error names the argument.
pub fn parse_set(text: &str) -> Result<(String, String), CliError> {
    match text.split_once('=') {
        Some((k, v)) if !k.trim().is_empty() => Ok((k.trim().to_string(), v.trim().to_string())),
        _ => Err(CliError(format!("`--set {text}`: expected KEY=VALUE, e.g. --set noise.velocity=0.04"))),
    }
}

/// Every `--set KEY=VALUE` as a one-value override.
pub fn overrides(sets: &[String]) -> Result<Vec<(String, String)>, CliError> {
    sets.iter().map(|s| parse_set(s)).collect()
}

/// Every `--set KEY=V1,V2…` as a sweep `(key, values)` ([`grid::split_sweep`]).
pub fn sweeps(sets: &[String]) -> Result<Vec<(String, Vec<String>)>, CliError> {
    sets.iter().map(|s| parse_set(s).map(|(k, v)| (k, grid::split_sweep(&v)))).collect()
}

/// The files a scenario run reads: the scenario file and, if it names one, the
/// airframe file (presets and built-ins are not files and are skipped).
pub fn scenario_inputs(scenario: &str) -> Vec<PathBuf> {
    let path = Path::new(scenario);
    let mut inputs = vec![path.to_path_buf()];
    if let Ok(text) = read_text(path, MAX_TEXT_BYTES) {
        if let Some(name) = text.parse::<toml::Table>().ok().and_then(|t| t.get("airframe")?.as_str().map(String::from))
        {
            inputs.push(path.parent().unwrap_or(Path::new("")).join(name));
        }
    }
    inputs
}
