//! `rotor-ftc check` through the real binary: the done-when verdicts, the JSON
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
