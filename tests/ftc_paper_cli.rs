//! `rotor-ftc paper --out DIR` writes every run's outputs, the comparison figures,
//! `report.md` (whose every figure link resolves) and `report.json`.

use std::process::Command;

#[test]
fn paper_writes_the_report_with_every_figure() {
    let dir = std::env::temp_dir().join(format!("rotor-ftc-paper-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_rotor-ftc")).args(["paper", "--out"]).arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("paper: case1 paper"), "progress line on stderr");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let mut links = 0;
    for part in md.split("](").skip(1) {
        let target = &part[..part.find(')').unwrap()];
        assert!(dir.join(target).is_file(), "report.md links {target}, which is missing");
        links += 1;
    }
    assert_eq!(
        links,
        2 * (1 + 3 * 4),
        "two cases, each a comparison figure and 4 figures per run of its three decisions"
    );
    for run in ["case1-paper", "case1-glr", "case1-no-ftc", "case2-paper", "case2-glr", "case2-no-ftc"] {
        for f in ["timeseries.csv", "summary.json"] {
            assert!(dir.join(run).join(f).is_file(), "{run}/{f}");
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap()).unwrap();
    let cases = json["cases"].as_array().unwrap();
    assert_eq!(cases.len(), 2);
    assert_eq!(cases[0]["with_ftc"]["isolated_rotor"], 1);
    assert_eq!(cases[1]["with_ftc"]["isolated_rotor"], 1);
    assert_eq!(cases[0]["without_ftc"]["diverged"], true);
    assert!(md.contains("Where the model here disagrees with the paper"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn paper_to_an_unwritable_place_exits_2() {
    let file = std::env::temp_dir().join(format!("rotor-ftc-paper-file-{}", std::process::id()));
    std::fs::write(&file, "not a directory").unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_rotor-ftc")).args(["paper", "--out"]).arg(&file).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(stderr.contains("error:") && stderr.contains(&*file.to_string_lossy()), "{stderr}");
    let _ = std::fs::remove_file(&file);
}
