//! Bad input to `rotor-ftc check`, each class through the real binary:
//! exit status 2, one `error:` message on stderr naming the file, the field (with the
//! rotor number) and what was expected, and never a panic.

use std::path::PathBuf;
use std::process::Command;

/// Valid top-level defaults; each case appends rotors or overrides.
const DEFAULTS: &str = "thrust_coefficient = 6.5e-5\ntorque_coefficient = 1.7e-6\nmax_speed = 625.0\n";
/// One valid rotor, to make cases whose fault is elsewhere otherwise valid.
const ROTOR: &str = "[[rotor]]\nposition = [-0.5, 0.0, 0.0]\nspin = \"cw\"\n";

fn dir() -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("check_bad_input");
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// Run `check` on `arg`; assert exit 2, no panic, no stdout, and that stderr contains
/// every one of `expected`. Returns stderr.
fn rejects(arg: &str, expected: &[&str]) -> String {
    let mut first = None;
    for flags in [&[][..], &["--json"][..]] {
        let out = Command::new(env!("CARGO_BIN_EXE_rotor-ftc")).arg("check").arg(arg).args(flags).output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).to_string();
        assert!(!stderr.contains("panicked"), "{arg}: panic\n{stderr}");
        assert_eq!(out.status.code(), Some(2), "{arg}: exit status; stderr:\n{stderr}");
        assert!(out.stdout.is_empty(), "{arg}: stdout {:?}", String::from_utf8_lossy(&out.stdout));
        assert!(stderr.starts_with("error: "), "{arg}: {stderr}");
        assert_eq!(stderr.matches("error: ").count(), 1, "{arg}: one message\n{stderr}");
        for e in expected {
            assert!(stderr.contains(e), "{arg}: expected {e:?} in\n{stderr}");
        }
        first.get_or_insert(stderr);
    }
    first.unwrap_or_default()
}

/// Write `text` to `name` in the test directory and check that it is rejected with a
/// message naming the file and containing each of `expected`.
fn file_rejects(name: &str, text: &str, expected: &[&str]) {
    let path = dir().join(name);
    std::fs::write(&path, text).unwrap();
    let p = path.to_str().unwrap();
    let mut all = vec![p];
    all.extend_from_slice(expected);
    rejects(p, &all);
}

#[test]
fn malformed_toml() {
    let text = format!("{DEFAULTS}[[rotor]\nposition = [0, 0, 0]\n");
    file_rejects("malformed.toml", &text, &["not valid TOML", "line 4", "expected `]`"]);
    file_rejects("unterminated.toml", "name = \"x\n", &["not valid TOML", "line 1"]);
}

#[test]
fn missing_fields() {
    let text = format!("{DEFAULTS}{ROTOR}[[rotor]]\nspin = \"cw\"\n");
    file_rejects("missing_position.toml", &text, &["rotor 2 `position`", "expected 3 numbers (m)", "missing"]);
    let text = format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [0.5, 0, 0]\n");
    file_rejects("missing_spin.toml", &text, &["rotor 2 `spin`", "\"ccw\" or \"cw\"", "missing"]);
    let text = format!("torque_coefficient = 1.7e-6\nmax_speed = 625.0\n{ROTOR}");
    file_rejects(
        "missing_thrust_coefficient.toml",
        &text,
        &["rotor 1 `thrust_coefficient`", "a number, given in the rotor or at the top level", "missing"],
    );
}

#[test]
fn mistyped_fields() {
    let text = format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = \"front\"\nspin = \"cw\"\n");
    file_rejects(
        "string_position.toml",
        &text,
        &["rotor 2 `position`", "an array of 3 numbers (m)", "the string \"front\""],
    );
    let text = format!("{DEFAULTS}[[rotor]]\nposition = [0.5, 0, 0]\nspin = 3\n{ROTOR}");
    file_rejects("integer_spin.toml", &text, &["rotor 1 `spin`", "\"ccw\" or \"cw\"", "the integer 3"]);
    let text = format!("{DEFAULTS}[[rotor]]\nposition = [0.5, 0, 0]\nspin = \"clockwise\"\n{ROTOR}");
    file_rejects("word_spin.toml", &text, &["rotor 1 `spin`", "\"ccw\" or \"cw\"", "\"clockwise\""]);
    let text = format!("mass = \"heavy\"\n{DEFAULTS}{ROTOR}");
    file_rejects("string_mass.toml", &text, &["`mass`", "a number (the mass in kg)", "the string \"heavy\""]);
    let text = format!("{DEFAULTS}rotor = 6\n");
    file_rejects("rotor_not_tables.toml", &text, &["`rotor`", "an array of [[rotor]] tables", "the integer 6"]);
}

#[test]
fn wrong_vector_lengths() {
    let text = format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [0.5, 0]\nspin = \"cw\"\n");
    file_rejects("short_position.toml", &text, &["rotor 2 `position`", "an array of 3 numbers (m)", "got 2 entries"]);
    let text = format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [0.5, 0, 0]\naxis = [0, 0, -1, 0]\nspin = \"cw\"\n");
    file_rejects("long_axis.toml", &text, &["rotor 2 `axis`", "an array of 3 numbers", "got 4 entries"]);
    let text = format!("inertia = [0.2, 0.2]\n{DEFAULTS}{ROTOR}");
    file_rejects("short_inertia.toml", &text, &["`inertia`", "3 principal moments", "got 2 entries"]);
}

#[test]
fn nan_and_infinity() {
    let text = format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [nan, 0, 0]\nspin = \"cw\"\n");
    file_rejects("nan_position.toml", &text, &["rotor 2 `position` entry 1", "a finite number (m)", "NaN"]);
    let text = format!("{DEFAULTS}[[rotor]]\nposition = [0.5, 0, 0]\nspin = \"cw\"\nthrust_coefficient = inf\n{ROTOR}");
    file_rejects("inf_thrust.toml", &text, &["rotor 1 `thrust_coefficient`", "a finite number", "got inf"]);
    let text = format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [0.5, 0, 0]\naxis = [0, -inf, -1]\nspin = \"cw\"\n");
    file_rejects("inf_axis.toml", &text, &["rotor 2 `axis` entry 2", "a finite number", "-inf"]);
    let text = format!("torque_coefficient = nan\nthrust_coefficient = 6.5e-5\nmax_speed = 625.0\n{ROTOR}");
    file_rejects("nan_default.toml", &text, &["`torque_coefficient`", "a finite number", "NaN"]);
    let text = format!("mass = inf\n{DEFAULTS}{ROTOR}");
    file_rejects("inf_mass.toml", &text, &["`mass`", "finite", "inf"]);
}

#[test]
fn negative_coefficients_and_zero_thrust_coefficient() {
    let text =
        format!("{DEFAULTS}[[rotor]]\nposition = [0.5, 0, 0]\nspin = \"cw\"\ntorque_coefficient = -1e-6\n{ROTOR}");
    file_rejects("negative_kd.toml", &text, &["rotor 1 `torque_coefficient`", "a finite number >= 0", "-0.000001"]);
    let text =
        format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [0.5, 0, 0]\nspin = \"cw\"\nthrust_coefficient = -6.5e-5\n");
    file_rejects("negative_kt.toml", &text, &["rotor 2 `thrust_coefficient`", "a finite number > 0", "-0.000065"]);
    // A bad top-level default is named as the top-level key, where it is written.
    let text = format!("thrust_coefficient = 0\ntorque_coefficient = 1.7e-6\nmax_speed = 625.0\n{ROTOR}");
    let path = dir().join("zero_kt_default.toml");
    std::fs::write(&path, text).unwrap();
    let stderr = rejects(path.to_str().unwrap(), &["`thrust_coefficient`: expected a finite number > 0", "got 0"]);
    assert!(!stderr.contains("rotor 1"), "{stderr}");
    let text = format!("{DEFAULTS}[[rotor]]\nposition = [0.5, 0, 0]\nspin = \"cw\"\nthrust_coefficient = 0.0\n{ROTOR}");
    file_rejects("zero_kt_rotor.toml", &text, &["rotor 1 `thrust_coefficient`", "> 0", "got 0"]);
    let text = format!("{DEFAULTS}min_speed = 700.0\n{ROTOR}");
    file_rejects("min_above_max.toml", &text, &["`max_speed`", "above min_speed = 700"]);
    let text = format!("mass = -6.05\n{DEFAULTS}{ROTOR}");
    file_rejects("negative_mass.toml", &text, &["`mass`", "a finite mass > 0 kg", "-6.05"]);
    let text = format!("inertia = [0.2, -0.2, 0.3]\n{DEFAULTS}{ROTOR}");
    file_rejects("negative_inertia.toml", &text, &["`inertia`", "positive definite"]);
}

#[test]
fn zero_length_axis() {
    let text = format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [0.5, 0, 0]\naxis = [0, 0, 0]\nspin = \"ccw\"\n");
    file_rejects("zero_axis.toml", &text, &["rotor 2 `axis`", "a direction of non-zero length", "zero vector"]);
}

#[test]
fn no_rotors() {
    file_rejects("no_rotors.toml", DEFAULTS, &["`rotor`", "at least one [[rotor]] table", "found none"]);
    file_rejects("empty.toml", "", &["`rotor`", "at least one [[rotor]] table"]);
    file_rejects("empty_rotor_array.toml", &format!("{DEFAULTS}rotor = []\n"), &["`rotor`", "at least one"]);
}

#[test]
fn more_rotors_than_the_limit_and_absurd_magnitudes() {
    let rotors: String =
        (0..65).map(|k| format!("[[rotor]]\nposition = [{}, 0.5, 0]\nspin = \"cw\"\n", k as f64 * 0.1)).collect();
    file_rejects(
        "65_rotors.toml",
        &format!("{DEFAULTS}{rotors}"),
        &["`rotor`", "at most 64 [[rotor]] tables, found 65"],
    );
    let text = format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [1e200, 0, 0]\nspin = \"cw\"\n");
    file_rejects("far.toml", &text, &["rotor 2 `position`", "magnitude at most 1e4"]);
    let text =
        format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [0.5, 0, 0]\nspin = \"cw\"\nthrust_coefficient = 1e200\n");
    file_rejects("huge_kt.toml", &text, &["rotor 2 `thrust_coefficient`", "<= 1e6"]);
    file_rejects(
        "px4_65.px4",
        "param set-default CA_ROTOR_COUNT 65\n",
        &["`CA_ROTOR_COUNT` (line 1)", "from 1 to 64, got 65"],
    );
}

/// The PX4 reader's strictness through the binary: exit 2 naming the line and parameter.
#[test]
fn px4_reader_is_strict_about_names_indices_values_and_duplicates() {
    let head = "param set-default CA_ROTOR_COUNT 2\n";
    file_rejects("novalue.px4", &format!("{head}param set CA_ROTOR0_PX\n"), &["`CA_ROTOR0_PX` (line 2)", "missing"]);
    file_rejects("unknown.px4", &format!("{head}param set CA_ROTOR0_PQ 1\n"), &["`CA_ROTOR0_PQ` (line 2)", "unknown"]);
    file_rejects(
        "index.px4",
        &format!("{head}param set CA_ROTOR5_PX 1\n"),
        &["`CA_ROTOR5_PX` (line 2)", "below CA_ROTOR_COUNT = 2"],
    );
    file_rejects(
        "dup.px4",
        &format!("{head}param set CA_ROTOR0_PX 1\nparam set-default CA_ROTOR0_PX 1\n"),
        &["`CA_ROTOR0_PX` (line 3)", "already set on line 2"],
    );
}

#[test]
fn unknown_keys() {
    let text = format!("{DEFAULTS}[[rotor]]\nposition = [0.5, 0, 0]\nspin = \"cw\"\nthrust_coeficient = 1e-5\n{ROTOR}");
    file_rejects("unknown_rotor_key.toml", &text, &["rotor 1 `thrust_coeficient`", "one of the known keys", "unknown"]);
    let text = format!("{DEFAULTS}colour = \"red\"\n{ROTOR}");
    file_rejects("unknown_top_key.toml", &text, &["`colour`", "one of the known keys", "unknown"]);
}

#[test]
fn absurd_sizes_do_not_overflow_into_nonsense() {
    // Finite numbers whose torque r × a overflows: rejected, not checked as inf/NaN.
    let text =
        format!("{DEFAULTS}{ROTOR}[[rotor]]\nposition = [1.7e308, -1.7e308, 0]\naxis = [1, 1, 0]\nspin = \"cw\"\n");
    file_rejects("overflow.toml", &text, &["rotor 2 `position`", "finite"]);
}

#[test]
fn nonexistent_path_and_directory() {
    let missing = dir().join("no_such_airframe.toml");
    rejects(
        missing.to_str().unwrap(),
        &["no_such_airframe.toml", "neither a preset", "paper-hexarotor", "existing file"],
    );
    rejects("paper-hexarotr", &["`paper-hexarotr` is neither a preset"]);
    let d = dir().join("a_directory.toml");
    std::fs::create_dir_all(&d).unwrap();
    rejects(d.to_str().unwrap(), &["a_directory.toml", "expected an airframe file", "got a directory"]);
}

#[test]
fn bad_px4_parameters() {
    file_rejects(
        "bad_number.px4",
        "param set-default CA_ROTOR_COUNT 2\nparam set-default CA_ROTOR0_PX abc\n",
        &["`CA_ROTOR0_PX` (line 2)", "expected a number", "\"abc\""],
    );
    file_rejects(
        "count.px4",
        "param set-default CA_ROTOR_COUNT 2.5\n",
        &["`CA_ROTOR_COUNT` (line 1)", "a whole number"],
    );
    file_rejects(
        "nan.px4",
        "param set-default CA_ROTOR_COUNT 1\nparam set-default CA_ROTOR0_AX nan\n",
        &["`CA_ROTOR0_AX` (line 2)", "a finite number"],
    );
    file_rejects("not_px4.txt", "hello world\n", &["not valid PX4 parameters", "no CA_ROTOR_COUNT"]);
    file_rejects(
        "zero_axis.px4",
        "param set-default CA_ROTOR_COUNT 1\nparam set-default CA_ROTOR0_AZ 0\n",
        &[
            "rotor 1 (`CA_ROTOR0_AX` = 0 (PX4's default), `CA_ROTOR0_AY` = 0 (PX4's default), `CA_ROTOR0_AZ` = 0 (line 2))",
            "non-zero length",
        ],
    );
}

/// A range error of a PX4 rotor names the PX4 parameter, its value as written and its
/// line, not the derived TOML field (`thrust_coefficient`) and its value (`-6.5e-5`).
#[test]
fn px4_range_errors_name_the_parameter_and_its_line() {
    let head = "param set-default CA_ROTOR_COUNT 2\nparam set-default CA_ROTOR0_PX 0.5\n";
    for (name, line, expected) in [
        (
            "negative_ct.px4",
            "param set CA_ROTOR1_CT -6.5\n",
            &["rotor 2 (`CA_ROTOR1_CT` = -6.5 (line 3))", "CT > 0"][..],
        ),
        (
            "far_py.px4",
            "param set CA_ROTOR1_PY 2e4\n",
            &["rotor 2 (`CA_ROTOR1_PY` = 20000 (line 3))", "at most 1e4"][..],
        ),
        (
            "huge_km.px4",
            "param set CA_ROTOR1_KM 1e300\n",
            &["rotor 2 (`CA_ROTOR1_KM` = 1e300 (line 3), `CA_ROTOR1_CT` = 6.5 (PX4's default))", "|KM|"][..],
        ),
    ] {
        let path = dir().join(name);
        std::fs::write(&path, format!("{head}{line}")).unwrap();
        let stderr = rejects(path.to_str().unwrap(), expected);
        assert!(!stderr.contains("thrust_coefficient") && !stderr.contains("e-5,"), "{stderr}");
    }
}

/// QGroundControl lines of 4 or 6 fields naming a `CA_` parameter are refused, never
/// skipped (which would leave the rotor at the origin); a UTF-8 byte-order mark before the
/// first line is read through.
#[test]
fn px4_lines_of_the_wrong_shape_are_refused_and_a_byte_order_mark_is_read_through() {
    let head = "1\t1\tCA_ROTOR_COUNT\t1\t6\n";
    for (name, line, fields) in
        [("four.params", "1\t1\tCA_ROTOR0_PX\t0.5\n", "4"), ("six.params", "1\t1\tCA_ROTOR0_PX\t0.5\t9\t0\n", "6")]
    {
        file_rejects(
            name,
            &format!("{head}{line}"),
            &["`CA_ROTOR0_PX` (line 2)", "5 fields", &format!("this one has {fields}")],
        );
    }
    let plain = "param set-default CA_ROTOR0_PX 0.5\nparam set-default CA_ROTOR_COUNT 1\n";
    let import = |name: &str, text: &str| {
        let path = dir().join(name);
        std::fs::write(&path, text).unwrap();
        let out = Command::new(env!("CARGO_BIN_EXE_rotor-ftc")).arg("import-px4").arg(&path).output().unwrap();
        assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
        // The body, without the header comment and the name, which name the file.
        String::from_utf8_lossy(&out.stdout)
            .lines()
            .filter(|l| !l.starts_with('#') && !l.starts_with("name ="))
            .collect::<Vec<_>>()
            .join("\n")
    };
    let without = import("plain.px4", plain);
    let with = import("bom.px4", &format!("\u{feff}{plain}"));
    assert!(without.contains("position = [0.5, 0.0, 0.0]"), "{without}");
    assert_eq!(with, without);
}

/// Random bytes are never a panic: every input is either an airframe or exit 2.
#[test]
fn garbage_is_never_a_panic() {
    let mut state = 0x9e37_79b9_7f4a_7c15u64;
    for k in 0..24 {
        let len = 1 + (k * 37) % 300;
        let bytes: Vec<u8> = (0..len)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state % 256) as u8
            })
            .collect();
        for ext in ["toml", "params"] {
            let path = dir().join(format!("garbage_{k}.{ext}"));
            std::fs::write(&path, &bytes).unwrap();
            let out = Command::new(env!("CARGO_BIN_EXE_rotor-ftc")).arg("check").arg(&path).output().unwrap();
            let stderr = String::from_utf8_lossy(&out.stderr);
            assert!(!stderr.contains("panicked"), "{}: {stderr}", path.display());
            assert_eq!(out.status.code(), Some(2), "{}", path.display());
        }
    }
}
