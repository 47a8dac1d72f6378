//! Tests that a plausible bug in the parallel driver fails: every pending run is flown
//! once and handed to the sink, with its record when asked, on any number of threads;
//! a sink's refusal stops the campaign with its message.

use std::sync::Mutex;

use super::*;
use crate::campaign::mutation_tests::spec;

/// The hover cut to 0.5 s: seeds 7 and 8, each a fault-free run and rotor 2 at 0.3 s.
fn campaign() -> Campaign {
    let mut s = spec("parallel", vec![("duration".into(), vec!["0.5".into()])], "0.3", true);
    s.seeds = "7:8".into();
    Campaign::plan(&s).expect("plans")
}

#[test]
fn every_pending_run_reaches_the_sink_once_on_any_number_of_threads() {
    let campaign = campaign();
    let runs = campaign.grid.runs();
    assert_eq!(runs.len(), 4);
    let mut expected: Vec<String> = runs.iter().map(|r| campaign.key(r)).collect();
    expected.sort();
    for jobs in [0, 1, 2] {
        let rows = Mutex::new(Vec::new());
        let sink = |row: RunRow| {
            rows.lock().map_err(|e| e.to_string())?.push(row.key());
            Ok(())
        };
        run_all(&campaign, &runs, jobs, &sink).expect("runs");
        let mut got = rows.into_inner().expect("not poisoned");
        got.sort();
        assert_eq!(got, expected, "jobs {jobs}");
    }
    let recorded = Mutex::new(Vec::new());
    let sink = |row: RunRow, spec: &RunSpec, record: Record| {
        assert_eq!(row.key(), campaign.key(spec));
        recorded.lock().map_err(|e| e.to_string())?.push((row.key(), record.timeseries_rows()));
        Ok(())
    };
    run_all_recorded(&campaign, &runs[1..3], 2, &sink).expect("runs");
    let mut got = recorded.into_inner().expect("not poisoned");
    got.sort();
    let mut want: Vec<(String, usize)> = runs[1..3].iter().map(|r| (campaign.key(r), 51)).collect();
    want.sort();
    assert_eq!(got, want, "0.5 s at 100 Hz: 51 rows each");
}

#[test]
fn a_sinks_refusal_stops_the_campaign_with_its_message() {
    let campaign = campaign();
    let runs = campaign.grid.runs();
    let refuse = |_: RunRow| Err("disk full".to_string());
    match run_all(&campaign, &runs[..1], 1, &refuse) {
        Err(ParallelError::Sink(message)) => assert_eq!(message, "disk full"),
        other => panic!("expected the sink's refusal, got {other:?}"),
    }
    let refuse = |_: RunRow, _: &RunSpec, _: Record| Err("no room".to_string());
    match run_all_recorded(&campaign, &runs[..1], 1, &refuse) {
        Err(ParallelError::Sink(message)) => assert_eq!(message, "no room"),
        other => panic!("expected the sink's refusal, got {other:?}"),
    }
    assert!(run_all(&campaign, &[], 2, &refuse_nothing).is_ok());
}

fn refuse_nothing(_: RunRow) -> Result<(), String> {
    Err("never called: no run is pending".into())
}
