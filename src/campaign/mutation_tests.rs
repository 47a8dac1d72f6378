//! Tests that a plausible bug in planning a campaign fails: the sweep checks (keys the
//! grid sets, keys and values given twice, values compared as TOML reads them), the
//! rotor-count and onset checks of [`Campaign::plan`], and the run key, written out by
//! hand, that resume and merged reports match rows by.

use super::*;

fn sweeps(list: &[(&str, &[&str])]) -> Vec<(String, Vec<String>)> {
    list.iter().map(|(k, v)| (k.to_string(), v.iter().map(|s| s.to_string()).collect())).collect()
}

fn refusal(result: Result<(), CampaignError>) -> String {
    match result {
        Err(CampaignError::Argument { argument: "--set", message }) => message,
        other => panic!("expected a refused --set, got {other:?}"),
    }
}

#[test]
fn sweeps_of_grid_keys_repeated_keys_and_repeated_values_are_refused_and_others_accepted() {
    assert_eq!(check_sweeps(&sweeps(&[])), Ok(()));
    assert_eq!(check_sweeps(&sweeps(&[("duration", &["1", "2"]), ("mismatch.factor", &["0.8", "1.0"])])), Ok(()));
    // Each grid key is refused with its own replacement named.
    let seed = refusal(check_sweeps(&sweeps(&[("seed", &["1"])])));
    assert!(seed.contains("`seed`") && seed.contains("--seeds A:B"), "{seed}");
    let fault = refusal(check_sweeps(&sweeps(&[("duration", &["1"]), ("fault", &["[]"])])));
    assert!(fault.contains("`fault`") && fault.contains("--rotors, --alpha and --onset"), "{fault}");
    let twice = refusal(check_sweeps(&sweeps(&[("duration", &["1"]), ("duration", &["2"])])));
    assert!(twice.contains("`duration` is given twice"), "{twice}");
    let value = refusal(check_sweeps(&sweeps(&[("duration", &["12", " 12"])])));
    assert!(value.contains("the value `12` is given twice"), "{value}");
    // Equal as TOML values though written differently.
    assert!(check_sweeps(&sweeps(&[("mismatch.factor", &["1.0", "1.00"])])).is_err());
    assert!(check_sweeps(&sweeps(&[("airframe", &["\"x8-octorotor\"", "x8-octorotor"])])).is_err());
}

#[test]
fn a_value_is_normalised_as_the_override_reads_it() {
    assert_eq!(normalised_value(" 12 "), "12");
    assert_eq!(normalised_value("1.0"), normalised_value("1.00"));
    assert_ne!(normalised_value("1"), normalised_value("1.5"));
    assert_eq!(normalised_value("[1, 2]"), normalised_value("[1,2]"));
    // Not a TOML value: the text as a string, as the override reads it; so a word and the
    // same word quoted are one value, and two different words stay different.
    assert_eq!(normalised_value("paper-hexarotor"), normalised_value("\"paper-hexarotor\""));
    assert_ne!(normalised_value("paper-hexarotor"), normalised_value("x8-octorotor"));
    assert_ne!(normalised_value("1"), normalised_value("\"1\""));
    // Numbers compare as numbers, in arrays and tables too.
    assert_eq!(normalised_value("1"), normalised_value("1.0"));
    assert_eq!(normalised_value("0"), normalised_value("-0.0"));
    assert_eq!(normalised_value("[0,0,-5]"), normalised_value("[0.0, 0.0, -5.0]"));
    assert_eq!(normalised_value("{ a = 2 }"), normalised_value("{ a = 2.0 }"));
    assert_eq!(normalised_value("0.5"), normalised_value("5e-1"));
    assert_ne!(normalised_value("1"), normalised_value("1.5"));
    assert_ne!(normalised_value("[0,0,-5]"), normalised_value("[0,0,5]"));
    assert_ne!(normalised_value("1e300"), normalised_value("1e299"));
    assert!(check_sweeps(&sweeps(&[("initial.position", &["[0,0,-5]", "[0.0,0.0,-5.0]"])])).is_err());
}

/// The hover of [`run::mutation_tests::HOVER`] (a file named after `name`), rotor 2
/// (1-based, as `--rotors` reads it), α 0.3, seed 7; `sweeps` and `onsets` as given. Also
/// the campaign of the parallel driver's tests.
pub(super) fn spec(name: &str, sweeps: Vec<(String, Vec<String>)>, onsets: &str, ftc: bool) -> CampaignSpec {
    CampaignSpec {
        scenario: run::mutation_tests::hover_file(name).display().to_string(),
        sweeps,
        rotors: "2".into(),
        alphas: "0.3".into(),
        onsets: Some(onsets.into()),
        seeds: "7:7".into(),
        ftc,
    }
}

#[test]
fn the_onset_must_come_before_the_end_of_the_shortest_flight() {
    let short = || sweeps(&[("duration", &["1.0"])]);
    assert!(Campaign::plan(&spec("onset", short(), "0.5", true)).is_ok());
    for onset in ["1", "1.5"] {
        match Campaign::plan(&spec("onset", short(), onset, true)) {
            Err(CampaignError::Argument { argument: "--onset", message }) => {
                assert!(message.contains("not before the end of the flight (1 s)"), "{message}")
            }
            other => panic!("onset {onset}: expected a refused --onset, got {other:?}"),
        }
    }
}

#[test]
fn every_combination_must_have_the_same_rotor_count() {
    let mixed = sweeps(&[("duration", &["1.0"]), ("airframe", &["paper-hexarotor", "paper-octorotor"])]);
    match Campaign::plan(&spec("mixed", mixed, "0.5", true)) {
        Err(CampaignError::Argument { argument: "--set", message }) => {
            assert!(message.contains("same rotor count") && message.contains("has 8, the first 6"), "{message}")
        }
        other => panic!("expected the mixed rotor counts refused, got {other:?}"),
    }
    let same = sweeps(&[("duration", &["1.0"]), ("airframe", &["paper-octorotor", "x8-octorotor"])]);
    assert_eq!(Campaign::plan(&spec("same", same, "0.5", true)).map(|c| c.scenarios.len()).ok(), Some(2));
}

/// The key names scenario, settings label, whether the loop runs (the campaign's switch
/// and the scenario's), the 1-based rotor, α, onset and seed; the planned key is the key
/// of the row the run gives.
#[test]
fn the_run_key_is_written_out_and_is_the_flown_rows_key() {
    for (ftc, shown) in [(true, "true"), (false, "false")] {
        let campaign = Campaign::plan(&spec("key", sweeps(&[("duration", &["1.0"])]), "0.5", ftc)).expect("plans");
        let runs = campaign.grid.runs();
        assert_eq!(runs.len(), 2);
        assert_eq!(campaign.key(&runs[0]), format!("hover|duration=1.0|{shown}|0|||7"));
        assert_eq!(campaign.key(&runs[1]), format!("hover|duration=1.0|{shown}|2|0.3|0.5|7"));
        let row = campaign.run(&runs[1]).expect("flies");
        assert_eq!(row.key(), campaign.key(&runs[1]));
    }
}
