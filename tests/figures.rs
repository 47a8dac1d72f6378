//! Every figure kind rendered from a short flight of case 1 (12 s: the fault at 10 s and
//! both decisions' first declarations fall inside) and from hand-made campaign rows, then
//! read back: legend entries, which series are coloured, marks present. Not pixels.

#[path = "support/svg_reading.rs"]
mod svg_reading;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use rotor_ftc::campaign::grid::GridFault;
use rotor_ftc::campaign::report::write_report;
use rotor_ftc::campaign::run::{RunRow, Verdict};
use rotor_ftc::files::{Inputs, OutputDir};
use rotor_ftc::ftc::fault_loop::DetectorKind;
use rotor_ftc::ftc::paper::{decisions_figure, run_scenario, run_scenario_with, CaseRun, DecisionFlights};
use rotor_ftc::simulation::output::plots::{fault_factor_lines, Dash, HEALTHY_GREY, PALETTE};
use rotor_ftc::simulation::output::write_plots;
use rotor_ftc::simulation::scenario::Scenario;
use svg_reading::{in_colour, polylines, rect_fills, texts};

/// Case 1 cut to 12 s, and its three flights: no FTC, the paper's decision, the default.
struct Flights {
    scenario: Scenario,
    no_ftc: CaseRun,
    paper: CaseRun,
    default: CaseRun,
}

fn flights() -> &'static Flights {
    static FLIGHTS: OnceLock<Flights> = OnceLock::new();
    FLIGHTS.get_or_init(|| {
        let mut scenario = Scenario::load("paper-case1").unwrap();
        scenario.duration = 12.0;
        let no_ftc = run_scenario(&scenario, false, &mut |_| {}).unwrap();
        let paper = run_scenario(&scenario, true, &mut |_| {}).unwrap();
        let default = run_scenario_with(&scenario, Some(scenario.ftc.detector), &mut |_| {}).unwrap();
        Flights { scenario, no_ftc, paper, default }
    })
}

fn out_dir(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("figures").join(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The per-run figures of the flight with the paper's decision.
fn run_figures() -> &'static PathBuf {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let f = flights();
        let path = out_dir("case1-paper");
        let mut dir = OutputDir::prepare(&path, Inputs::default(), false).unwrap();
        write_plots(&mut dir, &f.paper.record, &f.scenario).unwrap();
        path
    })
}

fn first_declaration(run: &CaseRun) -> f64 {
    run.declarations.first().expect("the 12 s flight declares").time
}

#[test]
fn fault_factor_plot_of_case1_has_rotor1_true_and_estimated_in_one_colour_and_one_grey_entry() {
    let f = flights();
    let rec = &f.paper.record;
    let col = |name: &str| rec.timeseries_column(name).unwrap();
    let t = col("t");
    let truth: Vec<Vec<f64>> = (1..=6).map(|i| col(&format!("alpha_{i}"))).collect();
    let estimates: Vec<Vec<f64>> = (1..=6).map(|i| col(&format!("alpha_hat_{i}"))).collect();
    let lines = fault_factor_lines(&t, &truth, &estimates);
    // The plan: two coloured series (rotor 1 true dashed, estimated solid, one colour)
    // and the ten lines of rotors 2–6 grey, one of them in the legend.
    let coloured: Vec<_> = lines.iter().filter(|l| l.colour != HEALTHY_GREY).collect();
    let labels: Vec<_> = coloured.iter().map(|l| l.label.as_deref().unwrap()).collect();
    assert_eq!(labels, ["rotor 1 true", "rotor 1 estimate"]);
    assert_eq!((coloured[0].dash, coloured[1].dash), (Dash::Dashed, Dash::Solid));
    assert_eq!((coloured[0].colour, coloured[1].colour), (PALETTE[0], PALETTE[0]));
    let grey: Vec<_> = lines.iter().filter(|l| l.colour == HEALTHY_GREY).collect();
    assert_eq!(grey.len(), 10);
    let grey_labels: Vec<_> = grey.iter().filter_map(|l| l.label.as_deref()).collect();
    assert_eq!(grey_labels, ["healthy rotors"]);

    // The file: those three legend entries, no other rotor named, the fault and the
    // declaration marked.
    let svg = read(&run_figures().join("fault_factors.svg"));
    let text = texts(&svg);
    for entry in ["rotor 1 true", "rotor 1 estimate", "healthy rotors", "fault: rotor 1 → α = 0.3 at 10.00 s"] {
        assert_eq!(text.iter().filter(|t| *t == entry).count(), 1, "legend entry {entry:?} in {text:?}");
    }
    let declared = format!("declared rotor 1 at {:.2} s", first_declaration(&f.paper));
    assert!(text.contains(&declared), "{declared:?} in {text:?}");
    assert!(!text.iter().any(|t| (2..=6).any(|i| t.starts_with(&format!("rotor {i}")))), "{text:?}");
    let lines = polylines(&svg);
    // The estimate is one unbroken solid line (its 1201 samples, fewer after plotters
    // drops repeated pixels); the truth is dashed: many short pieces.
    let blue = in_colour(&lines, &PALETTE[0].hex());
    assert!(blue.iter().any(|l| l.points > 50), "no solid rotor-1 line");
    assert!(blue.iter().filter(|l| l.points <= 3).count() > 20, "the true factor is not dashed");
    assert!(in_colour(&lines, &HEALTHY_GREY.hex()).len() >= 10, "the healthy rotors' lines are grey");
    // No other palette colour carries a data line.
    for c in &PALETTE[1..] {
        if *c != PALETTE[4] {
            assert!(in_colour(&lines, &c.hex()).is_empty(), "colour {} used", c.hex());
        }
    }
}

#[test]
fn path_and_position_plots_mark_the_fault_and_the_declaration() {
    let f = flights();
    let declared = format!("declared rotor 1 at {:.2} s", first_declaration(&f.paper));
    let fault = "fault: rotor 1 → α = 0.3 at 10.00 s";
    let svg = read(&run_figures().join("path_3d.svg"));
    let text = texts(&svg);
    for entry in [fault, declared.as_str(), "reference", "actual"] {
        assert_eq!(text.iter().filter(|t| *t == entry).count(), 1, "{entry:?} in {text:?}");
    }
    // The symbols: a black cross (a polyline of 5 points) and a purple filled circle (an
    // outline of 13 points) on the path, each also in the legend.
    let lines = polylines(&svg);
    assert_eq!(in_colour(&lines, "#000000").iter().filter(|l| l.is_cross()).count(), 2, "fault cross + legend");
    assert_eq!(in_colour(&lines, &PALETTE[4].hex()).iter().filter(|l| l.points == 13).count(), 2);

    let svg = read(&run_figures().join("position.svg"));
    let text = texts(&svg);
    for entry in [fault, declared.as_str()] {
        assert_eq!(text.iter().filter(|t| *t == entry).count(), 1, "named once (first panel's legend): {entry:?}");
    }
    // The declaration is a vertical dashed line in each of the three panels: its pieces
    // stand at one x.
    let lines = polylines(&svg);
    let purple: Vec<_> = in_colour(&lines, &PALETTE[4].hex()).into_iter().filter(|l| l.vertical).collect();
    let mut xs: Vec<i64> = purple.iter().map(|l| l.first_x).collect();
    xs.sort();
    xs.dedup();
    assert_eq!(xs.len(), 1, "one x for the declaration in every panel: {xs:?}");
    assert!(purple.len() >= 3 * 10, "dashed across three panels: {} pieces", purple.len());
}

#[test]
fn headline_figure_shows_three_flights_and_each_decisions_declaration() {
    let f = flights();
    let dir = out_dir("headline");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("case1_position_error.svg");
    let kind = f.scenario.ftc.detector;
    let flights = DecisionFlights { no_ftc: &f.no_ftc, paper: &f.paper, default: (kind, &f.default) };
    decisions_figure(&path, "case1", &f.scenario, &flights).unwrap();
    let svg = read(&path);
    let text = texts(&svg);
    let has = |prefix: &str| text.iter().filter(|t| t.starts_with(prefix)).count();
    assert_eq!(has("no FTC ("), 1, "{text:?}");
    assert_eq!(has("paper's decision (max "), 1, "{text:?}");
    assert_eq!(has(&format!("{}, the default decision (max ", kind.name())), 1, "{text:?}");
    assert_eq!(has("fault: rotor 1 → α = 0.3 at 10.00 s"), 1);
    assert_eq!(has(&format!("paper declares rotor 1 at {:.2} s", first_declaration(&f.paper))), 1, "{text:?}");
    let default_declares = format!("{} declares rotor 1 at {:.2} s", kind.name(), first_declaration(&f.default));
    assert_eq!(has(&default_declares), 1, "{text:?}");
    // The three flights as long lines in three colours; before the fault they coincide.
    let lines = polylines(&svg);
    for c in [PALETTE[7], PALETTE[1], PALETTE[0]] {
        assert!(in_colour(&lines, &c.hex()).iter().any(|l| l.points > 50), "no long line in {}", c.hex());
    }
    // The log axis labels whole decades only.
    assert!(text.iter().any(|t| t == "0.1") && text.iter().any(|t| t == "1"), "{text:?}");
    assert!(!text.iter().any(|t| t.starts_with("0.0000")), "axis stretched below four decades: {text:?}");
    // The paper's decision and the default are different decisions here.
    assert_eq!(kind == DetectorKind::Paper, first_declaration(&f.paper) == first_declaration(&f.default));
}

fn row(settings: &str, rotor: usize, alpha: f64, correct: bool, latency: f64) -> RunRow {
    RunRow {
        fault: Some(GridFault { rotor, alpha, onset: 10.0 }),
        seed: 1,
        verdict: Verdict {
            isolated_rotor: Some(if correct { rotor } else { (rotor + 1) % 6 }),
            isolated_partner: None,
            alpha_hat: Some(alpha),
            latency_s: correct.then_some(latency),
            false_alarm: false,
            wrong_declarations: usize::from(!correct),
            declarations: 1,
        },
        max_err_m: 1.0,
        rmse_after_m: 0.5,
        diverged: false,
        wall_s: 0.1,
        flight_s: 40.0,
        monitored_s: 35.0,
        ftc: true,
        scenario: "paper-case1".into(),
        settings: settings.into(),
        failure: String::new(),
    }
}

#[test]
fn campaign_figures_compare_the_decisions_and_name_the_worst_cell() {
    // Two groups that differ only in the decision: the scenario's default ("") and the
    // paper's. The paper's misses rotor 2 at α = 0.3 once in two runs.
    let mut rows = Vec::new();
    for (settings, latency) in [("", 0.02), ("ftc.detector=paper", 0.6)] {
        for rotor in 0..2 {
            for alpha in [0.0, 0.3] {
                for k in 0..2 {
                    let miss = settings.ends_with("paper") && rotor == 1 && alpha == 0.3 && k == 1;
                    rows.push(row(settings, rotor, alpha, !miss, latency * (1.0 + 0.1 * k as f64)));
                }
            }
        }
    }
    let path = out_dir("campaign");
    let mut dir = OutputDir::prepare(&path, Inputs::default(), false).unwrap();
    write_report(&mut dir, &rows, &["hand-made".into()]).unwrap();

    let default_name = Scenario::load("paper-case1").unwrap().ftc.detector.name();
    for n in [1, 2] {
        let svg = read(&path.join(format!("latency_{n}.svg")));
        let text = texts(&svg);
        assert!(text.iter().any(|t| t.ends_with("detection latency by decision")), "{text:?}");
        assert!(text.contains(&"paper".to_string()), "{text:?}");
        assert!(text.contains(&format!("{default_name} (the scenario's)")), "{text:?}");
        // Latencies 30× apart: the axis is logarithmic.
        assert!(text.iter().any(|t| t.ends_with("log scale")), "{text:?}");
        let fills = rect_fills(&svg);
        assert!(fills.contains(&PALETTE[0].hex()) && fills.contains(&PALETTE[1].hex()), "two sets of bars");
    }
    let heat = read(&path.join("accuracy_2.svg"));
    let text = texts(&heat);
    assert!(text.iter().any(|t| t.contains("(worst: rotor 2, α = 0.3: 1/2 = 50 %)")), "{text:?}");
    for tick in ["0 %", "50 %", "100 %"] {
        assert!(text.contains(&tick.to_string()), "colour scale tick {tick}: {text:?}");
    }
    // The scale: 50 steps of colour beside the cells.
    assert!(rect_fills(&heat).len() >= 50 + 4, "{} rects", rect_fills(&heat).len());
    let heat = read(&path.join("accuracy_1.svg"));
    assert!(texts(&heat).iter().any(|t| t.contains("(worst: rotor 1, α = 0: 2/2 = 100 %)")));
}

#[test]
fn a_campaign_with_one_decision_draws_one_histogram_without_legend() {
    let rows: Vec<RunRow> = (0..4).map(|k| row("", k % 2, 0.3, true, 0.02 + 0.001 * k as f64)).collect();
    let path = out_dir("campaign-one");
    let mut dir = OutputDir::prepare(&path, Inputs::default(), false).unwrap();
    write_report(&mut dir, &rows, &["hand-made".into()]).unwrap();
    let svg = read(&path.join("latency_1.svg"));
    let text = texts(&svg);
    assert!(text.iter().any(|t| t.ends_with(": detection latency")), "{text:?}");
    assert!(!text.iter().any(|t| t.contains("log scale") || t.contains("the scenario")), "{text:?}");
}
