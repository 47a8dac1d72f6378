//! Every `rotor-ftc …` and `cargo run --release -- …` command quoted in the README and
//! the guide (`docs/src/*.md`) parses with today's command line: each is handed to the
//! binary's own clap parser (`Cli::try_parse_from`, compiled here from `src/main.rs`),
//! so a renamed subcommand or option, or a value of the wrong form, fails this test
//! with the file and the command. A bare mention (`rotor-ftc check`) must name a
//! subcommand; a synopsis with optional parts (`[--alpha A]`) only its subcommand.

use std::path::{Path, PathBuf};

use clap::error::ErrorKind;
use clap::Parser;

#[allow(dead_code, unused_imports)]
#[path = "../src/main.rs"]
mod rotor_ftc_main;

use rotor_ftc_main::Cli;

/// The Markdown files whose commands are checked: the README and every guide page.
fn documents() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut files = vec![root.join("README.md")];
    let mut pages: Vec<PathBuf> = std::fs::read_dir(root.join("docs/src"))
        .expect("docs/src")
        .map(|e| e.expect("a directory entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "md"))
        .collect();
    pages.sort();
    files.extend(pages);
    files
}

/// Split a shell line into words: single and double quotes, backslash escapes; a `#`
/// at the start of a word starts a comment.
fn shell_words(line: &str) -> Vec<String> {
    let (mut words, mut word, mut in_word) = (Vec::new(), String::new(), false);
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '\'' => {
                in_word = true;
                for q in chars.by_ref() {
                    if q == '\'' {
                        break;
                    }
                    word.push(q);
                }
            }
            '"' => {
                in_word = true;
                while let Some(q) = chars.next() {
                    match q {
                        '"' => break,
                        '\\' => word.extend(chars.next()),
                        _ => word.push(q),
                    }
                }
            }
            '\\' => {
                in_word = true;
                word.extend(chars.next());
            }
            '#' if !in_word => break,
            c if c.is_whitespace() => {
                if in_word {
                    words.push(std::mem::take(&mut word));
                    in_word = false;
                }
            }
            c => {
                in_word = true;
                word.push(c);
            }
        }
    }
    if in_word {
        words.push(word);
    }
    words
}

/// The `rotor-ftc` commands among a line's words: from `rotor-ftc` (or `cargo run
/// --release --`) to the end of the command (`|`, `;`, `&&`, `>`), and any quoted word
/// that is itself a command (GNU parallel's argument).
fn commands_in(words: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < words.len() {
        let start = if words[i] == "rotor-ftc" {
            Some(i + 1)
        } else if words[i..].starts_with(&["cargo".into(), "run".into(), "--release".into(), "--".into()]) {
            Some(i + 4)
        } else {
            None
        };
        if let Some(s) = start {
            let end = (s..words.len())
                .find(|&k| matches!(words[k].as_str(), "|" | ";" | "&&" | ">" | "2>&1"))
                .unwrap_or(words.len());
            // A subcommand or an option follows; anything else (`rotor-ftc = { … }` in
            // TOML, `rotor-ftc …` for any command) is the name, not a command.
            if words.get(s).is_none_or(|w| w.starts_with(|c: char| c.is_ascii_lowercase() || c == '-')) {
                out.push(words[s..end].to_vec());
            }
            i = end;
            continue;
        }
        if words[i].starts_with("rotor-ftc ") {
            out.extend(commands_in(&shell_words(&words[i])));
        }
        i += 1;
    }
    out
}

/// Every command quoted in `text`: in shell code blocks line by line (with `\`
/// continuations), in indented `$ …` lines, and in inline code spans of the prose.
fn quoted_commands(text: &str) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let mut prose = String::new();
    let mut fence: Option<String> = None;
    let mut pending = String::new();
    for line in text.lines() {
        let trimmed = line.trim_start();
        if let Some(info) = trimmed.strip_prefix("```") {
            fence = match fence {
                None => Some(info.trim().to_string()),
                Some(_) => None,
            };
            continue;
        }
        match &fence {
            Some(lang) if matches!(lang.as_str(), "" | "sh" | "bash" | "shell" | "console") => {
                // Commands in a comment's code spans, then the line itself.
                if let Some(hash) = line.find('#') {
                    out.extend(spans(&line[hash..]).iter().flat_map(|s| commands_in(&shell_words(s))));
                }
                if let Some(cont) = line.strip_suffix('\\') {
                    pending.push_str(cont);
                    continue;
                }
                pending.push_str(line);
                out.extend(commands_in(&shell_words(&std::mem::take(&mut pending))));
            }
            Some(_) => {}
            None => {
                if let Some(cmd) = line.strip_prefix("    $ ") {
                    out.extend(commands_in(&shell_words(cmd)));
                } else {
                    prose.push(' ');
                    prose.push_str(line);
                }
            }
        }
    }
    out.extend(spans(&prose).iter().flat_map(|s| commands_in(&shell_words(s))));
    out
}

/// The inline code spans of a piece of prose: text between single backticks (a span
/// between double backticks, which may hold single ones, is an error message, skipped).
fn spans(prose: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut rest = prose;
    while let Some(i) = rest.find('`') {
        if rest[i..].starts_with("``") {
            let after = &rest[i + 2..];
            rest = after.find("``").map_or("", |j| &after[j + 2..]);
            continue;
        }
        let after = &rest[i + 1..];
        let Some(j) = after.find('`') else { break };
        out.push(after[..j].to_string());
        rest = &after[j + 1..];
    }
    out
}

/// Placeholders of the cluster recipes, given a value a shard would see.
fn substitute(word: &str) -> String {
    word.replace("${SLURM_ARRAY_TASK_ID}", "1").replace("${SLURM_CPUS_PER_TASK}", "2").replace("{}", "1")
}

/// A synopsis rather than a command: optional parts in brackets, or `…`/`...`.
fn is_synopsis(args: &[String]) -> bool {
    args.iter()
        .any(|a| a.starts_with('[') && a.get(1..2).is_some_and(|c| c == "-") || a.contains("...") || a.contains('…'))
}

#[derive(Debug, PartialEq)]
enum Checked {
    /// Parsed as a whole.
    Command,
    /// Only the subcommand's name was checked (a mention or a synopsis).
    Subcommand,
}

/// Parse one quoted command (without the program name); `Err` names what is wrong.
fn check(args: &[String]) -> Result<Checked, String> {
    let argv: Vec<String> =
        std::iter::once("rotor-ftc".to_string()).chain(args.iter().map(|a| substitute(a))).collect();
    if args.len() == 1 || is_synopsis(args) {
        let e = Cli::try_parse_from([argv[0].as_str(), argv[1].as_str(), "--help"]).expect_err("--help stops parsing");
        return match e.kind() {
            ErrorKind::DisplayHelp => Ok(Checked::Subcommand),
            _ => Err(format!("`{}` is not a subcommand: {e}", argv[1])),
        };
    }
    match Cli::try_parse_from(&argv) {
        Ok(_) => Ok(Checked::Command),
        Err(e) if e.kind() == ErrorKind::DisplayHelp || e.kind() == ErrorKind::DisplayVersion => Ok(Checked::Command),
        Err(e) => Err(e.to_string()),
    }
}

#[test]
fn every_quoted_command_parses_with_todays_cli() {
    let (mut whole, mut names, mut failures) = (0, 0, Vec::new());
    let mut readme = Vec::new();
    for file in documents() {
        let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
        for args in quoted_commands(&text) {
            if args.is_empty() {
                continue; // the program named alone (`rotor-ftc`)
            }
            if file.ends_with("README.md") {
                readme.push(args.join(" "));
            }
            match check(&args) {
                Ok(Checked::Command) => whole += 1,
                Ok(Checked::Subcommand) => names += 1,
                Err(e) => failures.push(format!("{}: `rotor-ftc {}`:\n{e}", file.display(), args.join(" "))),
            }
        }
    }
    assert!(failures.is_empty(), "{} quoted commands do not parse:\n\n{}", failures.len(), failures.join("\n\n"));
    // The README's five things people do and its two main commands are all found.
    for wanted in [
        "paper",
        "check paper-hexarotor",
        "isolate paper-hexarotor",
        "identify paper-hexarotor",
        "simulate paper-case1",
        "campaign paper-case1",
    ] {
        assert!(readme.iter().any(|c| c.starts_with(wanted)), "the README quotes no `rotor-ftc {wanted}…`: {readme:?}");
    }
    assert!(whole >= 40, "only {whole} whole commands found (and {names} mentions): the extraction lost some");
}

/// The extraction itself, on the forms the documents use.
#[test]
fn commands_are_found_in_every_form() {
    let text = "Run `rotor-ftc check x8-octorotor --alpha 0.5` (not `rotor-ftc = { path = \"..\" }` nor `rotor-ftc …`) or\n`rotor-ftc simulate\npaper-case1 --no-ftc`.\n\n    $ rotor-ftc isolate paper-hexarotor --commanded 1,2\n\n```sh\ncargo run --release -- paper   # the main job\nrotor-ftc campaign paper-case1 --alpha 0:0.95:0.05 \\\n  --shard \"${SLURM_ARRAY_TASK_ID}/100\" --resume\nseq 1 100 | parallel 'rotor-ftc campaign paper-case1 --shard {}/100 --out runs/shard-{}'\n# then `rotor-ftc campaign-report runs/shard-* --out runs/report`\n```\n\n```toml\nrotor-ftc = { path = \"..\" }\n```\n";
    let found: Vec<String> = quoted_commands(text).iter().map(|c| c.join(" ")).collect();
    for wanted in [
        "check x8-octorotor --alpha 0.5",
        "simulate paper-case1 --no-ftc",
        "isolate paper-hexarotor --commanded 1,2",
        "paper",
        "campaign paper-case1 --alpha 0:0.95:0.05 --shard ${SLURM_ARRAY_TASK_ID}/100 --resume",
        "campaign paper-case1 --shard {}/100 --out runs/shard-{}",
        "campaign-report runs/shard-* --out runs/report",
    ] {
        assert!(found.iter().any(|f| f == wanted), "`{wanted}` not found in {found:?}");
    }
    assert_eq!(found.len(), 7, "nothing else (not the TOML line): {found:?}");
}

/// A misspelt option, a bad value and an unknown subcommand are refused, a mention
/// and a synopsis are checked by their subcommand only.
#[test]
fn bad_commands_are_refused() {
    let words = |s: &str| shell_words(s);
    assert_eq!(check(&words("check paper-hexarotor --alpha 0.5")), Ok(Checked::Command));
    assert!(check(&words("check paper-hexarotor --alfa 0.5")).is_err());
    assert!(check(&words("check paper-hexarotor --alpha half")).is_err());
    assert!(check(&words("simulate paper-case1 --no-ftc extra")).is_err());
    assert!(check(&words("simulate")).is_ok());
    assert!(check(&words("simulat")).is_err());
    assert_eq!(check(&words("check AIRFRAME [--alpha A] [--json]")), Ok(Checked::Subcommand));
    assert!(check(&words("chek AIRFRAME [--alpha A]")).is_err());
}
