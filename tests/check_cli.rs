//! `rotor-ftc check` through the real binary: the design review's verdicts, the JSON
//! fields, the table, and the exit statuses 0 (isolable) and 1 (valid, not isolable).

use std::process::{Command, Output};

fn check(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
        .arg("check")
        .args(args)
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("the binary runs")
}

fn json(airframe: &str) -> (serde_json::Value, i32) {
    let out = check(&[airframe, "--json"]);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.is_empty(), "{airframe}: unexpected stderr {stderr}");
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object on stdout");
    (v, out.status.code().expect("an exit code"))
}

#[test]
fn printed_octorotor_is_not_isolable_with_pair_6_8_and_exits_1() {
    for airframe in ["paper-octorotor", "airframes/paper-octorotor.toml"] {
        let (v, code) = json(airframe);
        assert_eq!(code, 1, "{airframe}");
        assert_eq!(v["isolable"], false);
        assert_eq!(v["surjective"], true);
        assert_eq!(v["pairwise_independent"], false);
        assert_eq!(v["row_deletion_full_rank"], false);
        assert_eq!(v["parallel_pairs"], serde_json::json!([[6, 8]]));
        assert_eq!(v["rank_deficient_row_deletions"], serde_json::json!([[6, 8]]));
        assert_eq!(v["margins"]["pairwise_worst"], serde_json::json!([6, 8]));
        assert!(v["margins"]["pairwise"].as_f64().unwrap() <= 1e-9);
        assert!(v["margins"]["row_deletion"].as_f64().unwrap() <= 1e-9);
    }
}

#[test]
fn hexarotor_and_x8_are_isolable_and_exit_0() {
    for (airframe, n) in [
        ("paper-hexarotor", 6),
        ("x8-octorotor", 8),
        ("airframes/paper-hexarotor.toml", 6),
        ("airframes/x8-octorotor.toml", 8),
        ("airframes/pentarotor-example.toml", 5),
    ] {
        let (v, code) = json(airframe);
        assert_eq!(code, 0, "{airframe}");
        assert_eq!(v["rotors"], n);
        assert_eq!(v["rank"], 4);
        for key in ["surjective", "pairwise_independent", "row_deletion_full_rank", "redundant", "isolable"] {
            assert_eq!(v[key], true, "{airframe}: {key}");
        }
        assert_eq!(v["parallel_pairs"], serde_json::json!([]));
        assert_eq!(v["tilted_rotors"], serde_json::json!([]));
        for m in ["rank", "pairwise", "row_deletion"] {
            let x = v["margins"][m].as_f64().unwrap();
            assert!(x > 0.1 && x <= 1.0, "{airframe}: margin {m} = {x}");
        }
    }
}

#[test]
fn json_has_every_documented_field() {
    let (v, _) = json("paper-hexarotor");
    for key in [
        "name",
        "source",
        "rotors",
        "rank",
        "surjective",
        "pairwise_independent",
        "row_deletion_full_rank",
        "redundant",
        "isolable",
        "parallel_pairs",
        "zero_columns",
        "rank_deficient_row_deletions",
        "paper_rotor_count",
        "proof_rotor_count",
        "tolerance",
        "tilted_rotors",
        "notes",
        "margins",
    ] {
        assert!(v.get(key).is_some(), "missing {key}");
    }
    assert_eq!(v["name"], "paper-hexarotor");
    assert_eq!(v["source"], "preset");
    assert_eq!(v["tolerance"], 1e-9);
}

#[test]
fn table_has_one_row_per_condition_and_names_the_offenders() {
    let out = check(&["paper-octorotor"]);
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8(out.stdout).unwrap();
    for row in [
        "rotor count",
        "rank A = 4 (surjective, eq. 13)",
        "pairwise independence (eq. 14)",
        "row deletion (eq. 18)",
        "redundant (n > 4)",
        "ISOLABLE",
    ] {
        assert_eq!(text.lines().filter(|l| l.starts_with(row)).count(), 1, "row {row:?} in\n{text}");
    }
    let line = |start: &str| text.lines().find(|l| l.starts_with(start)).unwrap().to_string();
    assert!(line("pairwise").contains("FAIL") && line("pairwise").contains("rotors [6, 8]"), "{text}");
    assert!(line("row deletion").contains("FAIL") && line("row deletion").contains("rows [6, 8]"), "{text}");
    assert!(line("ISOLABLE").contains("NO"), "{text}");
    assert!(line("rotor count").contains("n >= 6: met") && line("rotor count").contains("n >= 4: met"));

    let out = check(&["paper-hexarotor"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.lines().any(|l| l.starts_with("ISOLABLE") && l.contains("YES")), "{text}");
    assert!(!text.contains("FAIL"), "{text}");
}

#[test]
fn tilted_axes_get_a_note_about_model_1() {
    let out = check(&["tests/data/px4/10019_omnicopter"]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("note: rotors 1, 2, 3, 4, 5, 6, 7, 8 have tilted thrust axes"), "{text}");
    assert!(text.contains("outside model (1)"), "{text}");
    let (v, _) = json("tests/data/px4/10019_omnicopter");
    assert_eq!(v["tilted_rotors"], serde_json::json!([1, 2, 3, 4, 5, 6, 7, 8]));
}

#[test]
fn a_quadrotor_is_isolable_but_not_redundant_and_the_table_says_why() {
    let (v, code) = json("tests/data/px4/4001_quad_x");
    assert_eq!(code, 0);
    assert_eq!(v["isolable"], true);
    assert_eq!(v["redundant"], false);
    assert_eq!(v["paper_rotor_count"], false);
    assert_eq!(v["proof_rotor_count"], true);
    let text = String::from_utf8(check(&["tests/data/px4/4001_quad_x"]).stdout).unwrap();
    assert!(text.contains("n >= 6: NOT met") && text.contains("no rotor is redundant"), "{text}");
}

#[test]
fn a_closed_pipe_is_not_a_panic() {
    use std::io::Read;
    use std::process::Stdio;
    let mut child = Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
        .args(["check", "paper-octorotor", "--json"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take()); // close the read end before the binary writes
    let mut stderr = String::new();
    child.stderr.take().unwrap().read_to_string(&mut stderr).unwrap();
    let status = child.wait().unwrap();
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert_eq!(status.code(), Some(1));
}

fn write(name: &str, text: &str) -> String {
    let d = std::path::PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("check_cli");
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

/// ArduPilot motor-matrix frames (angle from the nose towards the right, a spin, no
/// height): coaxial rotors share a position. Typed in from the frame tables' layout.
fn motor_table(name: &str, rows: &[(f64, &str)]) -> String {
    let mut s = format!("name = \"{name}\"\nthrust_coefficient = 6.5e-5\ntorque_coefficient = 1.7e-6\n");
    for (deg, spin) in rows {
        let (y, x) = deg.to_radians().sin_cos();
        s += &format!("[[rotor]]\nposition = [{:.6}, {:.6}, 0.0]\nspin = \"{spin}\"\n", 0.3 * x, 0.3 * y);
    }
    s
}

#[test]
fn ardupilot_coaxial_frames_and_geometry_only_files_are_read_with_a_note() {
    let octaquad = motor_table(
        "octaquad-x",
        &[
            (45.0, "ccw"),
            (-45.0, "cw"),
            (-135.0, "ccw"),
            (135.0, "cw"),
            (-45.0, "ccw"),
            (45.0, "cw"),
            (135.0, "ccw"),
            (-135.0, "cw"),
        ],
    );
    let y6 =
        motor_table("y6", &[(60.0, "ccw"), (60.0, "cw"), (-60.0, "cw"), (-60.0, "ccw"), (180.0, "ccw"), (180.0, "cw")]);
    for (file, text, pairs) in [
        ("octaquad.toml", octaquad, serde_json::json!([[1, 6], [2, 5], [3, 8], [4, 7]])),
        ("y6.toml", y6, serde_json::json!([[1, 2], [3, 4], [5, 6]])),
    ] {
        let p = write(file, &text);
        let (v, code) = json(&p);
        assert!(code == 0 || code == 1, "{file}: exit {code}");
        assert_eq!(v["coincident_rotors"], pairs, "{file}");
        assert!(v["notes"].to_string().contains("share a position"), "{file}: {}", v["notes"]);
        // Geometry only (no mass, no max_speed): the controllability index is skipped, said why.
        assert!(v["acai"].is_null() && v["acai_after_loss"].is_null(), "{file}");
        assert!(v["acai_skipped"].as_str().unwrap().contains("no mass"), "{file}");
        assert_eq!(v["separation"].as_array().unwrap().len(), v["rotors"].as_u64().unwrap() as usize);
    }
    // With a mass but no speed limits, the skip names the missing field.
    let p = write(
        "mass_only.toml",
        &format!(
            "mass = 2.0\n{}",
            motor_table("quad", &[(45.0, "ccw"), (-45.0, "cw"), (-135.0, "ccw"), (135.0, "cw")])
        ),
    );
    let (v, code) = json(&p);
    assert_eq!(code, 0);
    assert!(v["acai_skipped"].as_str().unwrap().contains("rotor 1 `max_speed`"), "{}", v["acai_skipped"]);
}

#[test]
fn the_px4_coaxial_octorotor_prints_the_review() {
    let out = check(&["tests/data/px4/12001_octo_cox"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert!(lines[1].starts_with("verdict: ISOLABLE BY THE LOOP"), "{text}");
    assert!(lines[2].starts_with("controllability (ACAI): skipped"), "{text}");
    let header = lines.iter().position(|l| l.starts_with("rotor  position")).expect("rotor table");
    for k in 1..=8 {
        assert!(lines[header + 1 + k].starts_with(&format!("{k} ")), "{text}");
    }
    assert!(text.contains("double faults"), "{text}");
}

/// The JSON fields of the review, on the paper hexarotor (mass and limits given).
#[test]
fn review_json_fields_on_the_paper_hexarotor() {
    let out = check(&["paper-hexarotor", "--json", "--alpha", "0.5"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["isolable_by_loop"], true);
    assert_eq!(v["isolable_in_exact_arithmetic"], true);
    for key in ["separation", "noise_margin", "acai_after_loss", "acai_with_alpha", "noise_margin_hover"] {
        assert_eq!(v[key].as_array().map(|a| a.len()), Some(6), "{key}");
    }
    for s in v["separation"].as_array().unwrap() {
        assert!((s.as_f64().unwrap() - 0.75).abs() < 1e-9);
    }
    assert!(v["acai"].as_f64().unwrap() > 0.1);
    for x in v["acai_after_loss"].as_array().unwrap() {
        assert!(x.as_f64().unwrap().abs() < 1e-9, "{x}");
    }
    assert_eq!(v["double_fault_ambiguous_pairs"], serde_json::json!([[1, 4], [2, 5], [3, 6]]));
    assert_eq!(v["double_fault_algebraic_pairs"].as_array().unwrap().len(), 15);
    assert_eq!(v["alpha"], 0.5);
    let bad = check(&["paper-hexarotor", "--alpha", "1.5"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--alpha: expected a fault factor in [0, 1], got 1.5"));
}

/// A hexarotor whose rotors 1 and 2 are nearly parallel (rotor 2 moved next to rotor 1,
/// same spin, δ = 1e-2 rad apart): isolable in exact arithmetic, but an exact-wrench
/// fault's confidence is far below the monitor's 0.2, so not isolable by the loop, exit 1.
#[test]
fn a_near_parallel_pair_is_isolable_only_in_exact_arithmetic() {
    let p = write("near_parallel.toml", &near_parallel_hexarotor(1e-2));
    let (v, code) = json(&p);
    assert_eq!(code, 1);
    assert_eq!(v["isolable_in_exact_arithmetic"], true);
    assert_eq!(v["isolable_by_loop"], false);
    let s: Vec<f64> = v["separation"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
    assert!(s[0] < 1e-3 && s[1] < 1e-3, "{s:?}");
    let text = String::from_utf8(check(&[&p]).stdout).unwrap();
    assert!(text.contains("verdict: ISOLABLE IN EXACT ARITHMETIC ONLY: rotors 1, 2"), "{text}");
}

fn near_parallel_hexarotor(delta: f64) -> String {
    let mut s =
        String::from("thrust_coefficient = 6.5e-5\ntorque_coefficient = 1.7e-6\nmax_speed = 625.0\nmass = 6.05\n");
    let mut angles = [30.0f64, -30.0, -90.0, -150.0, 150.0, 90.0].map(f64::to_radians);
    angles[1] = angles[0] + delta;
    let spins = ["ccw", "ccw", "ccw", "cw", "ccw", "cw"];
    for (a, sp) in angles.iter().zip(spins) {
        s += &format!("[[rotor]]\nposition = [{:?}, {:?}, 0.0]\nspin = \"{sp}\"\n", 0.45 * a.cos(), 0.45 * a.sin());
    }
    s
}

/// `import-px4` writes a TOML file that loads to the same airframe as the PX4 file, and
/// `check` gives it the same verdict; bad input exits 2.
#[test]
fn import_px4_writes_an_equivalent_toml_airframe() {
    let src = "tests/data/px4/12001_octo_cox";
    let out_path = write("octo_cox.toml", "");
    let out = Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
        .args(["import-px4", src, "-o", &out_path])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    let toml = rotor_ftc::airframe::Airframe::load(&out_path).unwrap();
    let px4 = rotor_ftc::airframe::Airframe::load(&format!("{}/{src}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    assert_eq!(toml.rotors(), px4.rotors());
    assert!(toml.rotors().iter().all(|r| r.max_speed.is_none()));
    let (a, _) = json(&out_path);
    let (b, _) = json(src);
    for key in ["isolable", "isolable_by_loop", "separation", "double_fault_ambiguous_pairs", "parallel_pairs"] {
        assert_eq!(a[key], b[key], "{key}");
    }
    let bad = write("bad.px4", "param set-default CA_ROTOR_COUNT 2\nparam set CA_ROTOR7_PX 1\n");
    let out = Command::new(env!("CARGO_BIN_EXE_rotor-ftc")).args(["import-px4", &bad]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("`CA_ROTOR7_PX` (line 2)"));
}

/// Speed limits are optional only where they are not used: `simulate` on a geometry-only
/// airframe (mass and inertia given, no `max_speed`) exits 2 naming the missing field.
#[test]
fn simulate_refuses_an_airframe_without_speed_limits_naming_the_field() {
    let frame = "mass = 6.05\ninertia = [0.2, 0.2, 0.35]\nthrust_coefficient = 6.5e-5\ntorque_coefficient = 1.7e-6\n";
    let rotors: String = [30.0f64, -30.0, -90.0, -150.0, 150.0, 90.0]
        .iter()
        .enumerate()
        .map(|(k, d)| {
            let (y, x) = d.to_radians().sin_cos();
            let spin = if k % 2 == 0 { "ccw" } else { "cw" };
            format!("[[rotor]]\nposition = [{:?}, {:?}, 0.0]\nspin = \"{spin}\"\n", 0.45 * x, 0.45 * y)
        })
        .collect();
    let airframe = write("geometry_hex.toml", &format!("{frame}{rotors}"));
    let scenario = write(
        "geometry_scenario.toml",
        &format!(
            "airframe = {airframe:?}\nduration = 0.1\n[trajectory]\nkind = \"hover\"\nposition = [0.0, 0.0, -1.0]\n"
        ),
    );
    let out_dir = write("geometry_out_placeholder", "");
    let out = Command::new(env!("CARGO_BIN_EXE_rotor-ftc"))
        .args(["simulate", &scenario, "--out", &format!("{out_dir}.d")])
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains("`airframe`") && stderr.contains("rotor 1 `max_speed`"), "{stderr}");
    // The same file is fine for `check`.
    let (v, code) = json(&airframe);
    assert_eq!(code, 0);
    assert!(v["acai_skipped"].as_str().unwrap().contains("max_speed"));
}
