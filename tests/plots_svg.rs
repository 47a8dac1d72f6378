//! SVG plots: files are written, contain the title and labels, skip NaN samples, and
//! bad input is an error naming the file.

use std::path::PathBuf;

use rotor_ftc::simulation::flight::trajectory::{paper_case1, paper_case2};
use rotor_ftc::simulation::output::plots::{line_chart, path_3d, stacked_line_charts, Panel, PlotError, Series, ZAxis};

fn out(name: &str) -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("plots_svg");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    let _ = std::fs::remove_file(&path);
    path
}

/// Well-formed enough: one root `<svg …>…</svg>`, every `<` opens a tag that closes
/// (`>`), and the number of opening and closing `text` tags match.
fn assert_svg(text: &str) {
    let body = text.trim();
    assert!(body.starts_with("<svg") || body.starts_with("<?xml"), "starts with {:?}", &body[..20.min(body.len())]);
    assert!(body.ends_with("</svg>"));
    assert_eq!(body.matches("<svg").count(), 1);
    assert_eq!(body.matches('<').count(), body.matches('>').count());
    assert_eq!(body.matches("<text").count(), body.matches("</text>").count());
    assert!(!body.contains("NaN") && !body.contains("inf"), "non-finite coordinates leaked into the SVG");
}

#[test]
fn line_chart_writes_title_and_labels_and_skips_nan() {
    let path = out("line.svg");
    let t: Vec<f64> = (0..200).map(|i| i as f64 * 0.1).collect();
    let a: Vec<f64> = t.iter().map(|t| if (5.0..6.0).contains(t) { f64::NAN } else { t.sin() }).collect();
    let b: Vec<f64> = t.iter().map(|t| 0.5 * t.cos()).collect();
    let series = [Series { label: "rotor 1", x: &t, y: &a }, Series { label: "rotor 2 & <3>", x: &t, y: &b }];
    line_chart(&path, "Fault factors, case 1", "t (s)", "α", &series).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_svg(&text);
    for needle in ["Fault factors, case 1", "rotor 1", "rotor 2 &amp; &lt;3&gt;", "t (s)", "α"] {
        assert!(text.contains(needle), "missing {needle}");
    }
    // The NaN gap splits rotor 1 into two polylines: three lines in all (+ legend marks).
    let lines = text.matches("<polyline").count();
    assert!(lines >= 3, "{lines} polylines");
}

#[test]
fn stacked_panels_have_their_titles() {
    let path = out("stacked.svg");
    let traj = paper_case1();
    let t: Vec<f64> = (0..=400).map(|i| i as f64 * 0.1).collect();
    let axis = |k: usize| -> Vec<f64> { t.iter().map(|&t| traj.sample(t).position[k]).collect() };
    let (x, y, z) = (axis(0), axis(1), axis(2));
    let xs = [Series { label: "reference", x: &t, y: &x }];
    let ys = [Series { label: "reference", x: &t, y: &y }];
    let zs = [Series { label: "reference", x: &t, y: &z }];
    let panels = [
        Panel { title: "x", y_label: "x (m)", series: &xs },
        Panel { title: "y", y_label: "y (m)", series: &ys },
        Panel { title: "z (down)", y_label: "z (m)", series: &zs },
    ];
    stacked_line_charts(&path, "Position, case 1", "t (s)", &panels).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert_svg(&text);
    for needle in ["Position, case 1", "z (down)", "x (m)", "y (m)", "reference"] {
        assert!(text.contains(needle), "missing {needle}");
    }
}

#[test]
fn path_3d_draws_reference_and_actual() {
    for (name, title, traj, duration) in [
        ("case1_3d.svg", "Minimum-snap reference, case 1", paper_case1(), 40.0),
        ("case2_3d.svg", "Circle reference, case 2", paper_case2(), 16.0),
    ] {
        let path = out(name);
        let reference: Vec<[f64; 3]> =
            (0..=800).map(|i| traj.sample(duration * i as f64 / 800.0).position.into()).collect();
        let mut actual: Vec<[f64; 3]> = reference
            .iter()
            .enumerate()
            .map(|(i, p)| [p[0] + 0.5 * (i as f64 * 0.05).sin(), p[1], p[2] - 0.3])
            .collect();
        actual[100] = [f64::NAN, 0.0, 0.0];
        path_3d(&path, title, &actual, &reference, ZAxis::Down).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert_svg(&text);
        for needle in [title, "reference", "actual", "height −z (m)", "x (m)", "y (m)"] {
            assert!(text.contains(needle), "missing {needle}");
        }
    }
    // Only a reference is fine.
    let path = out("ref_only.svg");
    path_3d(&path, "ref", &[], &[[0.0, 0.0, 0.0], [1.0, 1.0, -1.0]], ZAxis::Up).unwrap();
    assert!(std::fs::read_to_string(&path).unwrap().contains("z (m)"));
}

#[test]
fn empty_or_all_nan_input_is_no_data_and_writes_nothing() {
    let path = out("empty.svg");
    let err = line_chart(&path, "Empty", "t", "y", &[]).unwrap_err();
    assert!(matches!(err, PlotError::NoData { .. }));
    assert!(err.to_string().contains("empty.svg") && err.to_string().contains("Empty"), "{err}");
    let nan = [f64::NAN; 4];
    let x = [0.0, 1.0, 2.0, 3.0];
    let err = line_chart(&path, "All NaN", "t", "y", &[Series { label: "a", x: &x, y: &nan }]).unwrap_err();
    assert!(matches!(err, PlotError::NoData { .. }));
    let err = path_3d(&path, "none", &[], &[[f64::NAN, 0.0, 0.0]], ZAxis::Down).unwrap_err();
    assert!(matches!(err, PlotError::NoData { .. }));
    let err = stacked_line_charts(&path, "no panels", "t", &[]).unwrap_err();
    assert!(matches!(err, PlotError::NoData { .. }));
    let series = [Series { label: "a", x: &x, y: &x }];
    let empty_panel: [Series; 0] = [];
    let panels = [
        Panel { title: "full", y_label: "y", series: &series },
        Panel { title: "hollow", y_label: "y", series: &empty_panel },
    ];
    let err = stacked_line_charts(&path, "one empty panel", "t", &panels).unwrap_err();
    assert!(err.to_string().contains("hollow"), "{err}");
    assert!(!path.exists(), "no file is written for bad input");
    // An empty series next to a full one is simply left out.
    let series = [Series { label: "full", x: &x, y: &x }, Series { label: "nothing", x: &[], y: &[] }];
    line_chart(&path, "One empty", "t", "y", &series).unwrap();
    let text = std::fs::read_to_string(&path).unwrap();
    assert!(text.contains("full") && !text.contains("nothing"));
}

#[test]
fn mismatched_lengths_and_unwritable_paths_are_errors_naming_the_file() {
    let path = out("mismatch.svg");
    let err = line_chart(&path, "m", "t", "y", &[Series { label: "short", x: &[0.0, 1.0], y: &[0.0] }]).unwrap_err();
    assert_eq!(err.to_string(), format!("{}: series \"short\" has 2 x samples but 1 y samples", path.display()));
    let bad = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("no_such_dir").join("x.svg");
    let err = line_chart(&bad, "m", "t", "y", &[Series { label: "a", x: &[0.0, 1.0], y: &[0.0, 1.0] }]).unwrap_err();
    assert!(matches!(err, PlotError::Draw { .. }), "{err:?}");
    assert!(err.to_string().contains("no_such_dir"), "{err}");
}

#[path = "support/svg_reading.rs"]
mod svg_reading;

use rotor_ftc::simulation::output::plots::{
    chart, fault_factor_lines, path_3d_marked, point_marks, rotor_style, Chart, Dash, Line, Mark, Marker, PointMark,
    Rgb, YScale, DISTINCT_STYLES, HEALTHY_GREY, PALETTE,
};

#[test]
fn rotor_styles_tell_64_rotors_apart_palette_first_then_markers() {
    let n = rotor_ftc::airframe::MAX_ROTORS;
    let styles: Vec<(Rgb, Marker)> = (0..n).map(rotor_style).collect();
    let mut distinct = styles.clone();
    distinct.sort_by_key(|(c, m)| (c.0, c.1, c.2, *m as u8));
    distinct.dedup();
    assert_eq!(distinct.len(), n);
    assert_eq!(DISTINCT_STYLES, 70);
    // After the distinct styles, they repeat.
    assert_eq!(rotor_style(DISTINCT_STYLES), styles[0]);
    // The first ten are the ten Tableau colours without markers, in order; the eleventh
    // the first colour again with a marker.
    for (k, c) in PALETTE.iter().enumerate() {
        assert_eq!(styles[k], (*c, Marker::None));
    }
    assert_eq!(styles[10], (PALETTE[0], Marker::Circle));
    assert_eq!(styles[63].0, PALETTE[3]);
    assert!(!PALETTE.contains(&HEALTHY_GREY));
}

#[test]
fn fault_factor_lines_colour_only_rotors_that_leave_one() {
    let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
    let ones = vec![1.0; 100];
    let step = |at: usize, to: f64| -> Vec<f64> { (0..100).map(|i| if i >= at { to } else { 1.0 }).collect() };
    let nan = vec![f64::NAN; 100];
    // 64 rotors: rotor 3 loses effect (truth and estimate), rotor 40's estimate alone
    // dips (a wrong declaration), rotor 64's truth drops but it has no estimate yet.
    let mut truth = vec![ones.clone(); 64];
    let mut estimates = vec![ones.clone(); 64];
    truth[2] = step(50, 0.3);
    estimates[2] = step(55, 0.32);
    estimates[39] = step(60, 0.9);
    truth[63] = step(70, 0.5);
    estimates[63] = nan.clone();
    let lines = fault_factor_lines(&t, &truth, &estimates);
    let labelled: Vec<(&str, Rgb, Dash)> =
        lines.iter().filter_map(|l| Some((l.label.as_deref()?, l.colour, l.dash))).collect();
    assert_eq!(
        labelled,
        [
            ("healthy rotors", HEALTHY_GREY, Dash::Solid),
            ("rotor 3 true", PALETTE[0], Dash::Dashed),
            ("rotor 3 estimate", PALETTE[0], Dash::Solid),
            ("rotor 40 true", PALETTE[1], Dash::Dashed),
            ("rotor 40 estimate", PALETTE[1], Dash::Solid),
            ("rotor 64 true", PALETTE[2], Dash::Dashed),
        ]
    );
    // 61 healthy rotors × (truth + estimate), grey, drawn first (under the coloured ones).
    let grey = lines.iter().take_while(|l| l.colour == HEALTHY_GREY).count();
    assert_eq!(grey, 61 * 2);
    assert_eq!(lines.len(), grey + 5);
    // A factor a hair from 1 (below the tolerance) is healthy; one 1e-3 off is not.
    let almost = vec![vec![1.0 - 1e-9; 100], step(10, 0.999)];
    let lines = fault_factor_lines(&t, &almost, &[]);
    let names: Vec<&str> = lines.iter().filter_map(|l| l.label.as_deref()).collect();
    assert_eq!(names, ["healthy rotors", "rotor 2 true"]);
}

#[test]
fn chart_draws_styles_marks_and_a_log_axis() {
    use svg_reading::{in_colour, polylines, texts};
    let path = out("styled.svg");
    let t: Vec<f64> = (0..400).map(|i| i as f64 * 0.1).collect();
    // From 1e-7 (the start of a flight) to 50: the axis keeps four decades below 50.
    let e: Vec<f64> = t.iter().map(|&t| if t < 1.0 { 1e-7 } else { 0.05 * t * t / 32.0 }).collect();
    let f: Vec<f64> = t.iter().map(|&t| 0.2 + 0.01 * t).collect();
    let mut dashed = Line::solid("dashed one", &t, &f, PALETTE[2]);
    dashed.dash = Dash::Dashed;
    dashed.marker = Marker::Square;
    let lines = vec![Line::solid("solid one", &t, &e, PALETTE[0]), dashed];
    let marks = vec![
        Mark::fault(10.0, 1, 0.3),
        Mark::declaration(10.6, 1, "paper", PALETTE[1]),
        // Outside the x range: not drawn, not in the legend.
        Mark::declaration(99.0, 2, "late", PALETTE[5]),
    ];
    let c = Chart { title: "styled", x_label: "t (s)", y_label: "e (m)", y_scale: YScale::Log10, lines, marks };
    chart(&path, &c).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert_svg(&svg);
    let text = texts(&svg);
    for entry in ["solid one", "dashed one", "fault: rotor 1 → α = 0.3 at 10.00 s", "paper declares rotor 1 at 10.60 s"]
    {
        assert_eq!(text.iter().filter(|t| *t == entry).count(), 1, "{entry:?} in {text:?}");
    }
    assert!(!text.iter().any(|t| t.contains("late")), "{text:?}");
    assert!(in_colour(&polylines(&svg), &PALETTE[5].hex()).is_empty());
    // Decade labels only, the lowest four decades below the top (50 m → 0.001 m... 10 m).
    for tick in ["0.01", "0.1", "1", "10"] {
        assert!(text.contains(&tick.to_string()), "tick {tick} in {text:?}");
    }
    assert!(!text.iter().any(|t| t.starts_with("0.0000")), "{text:?}");
    let lines = polylines(&svg);
    // Squares every tenth sample on the dashed line and in its legend entry: closed
    // 5-point outlines in its colour.
    let green = in_colour(&lines, &PALETTE[2].hex());
    let squares = green.iter().filter(|l| l.points == 5 && l.coords[0] == l.coords[4]).count();
    assert_eq!(squares, 10 + 1, "markers on the line and in the legend");
    // The marks are vertical lines.
    let orange: Vec<_> = in_colour(&lines, &PALETTE[1].hex()).into_iter().filter(|l| l.vertical).collect();
    assert!(orange.len() > 10, "a dashed vertical declaration mark: {} pieces", orange.len());
    let black_dots = in_colour(&lines, "#000000").into_iter().filter(|l| l.vertical && l.points == 2).count();
    assert!(black_dots > 50, "a dotted vertical fault mark: {black_dots} dots");
}

#[test]
fn path_marks_sit_where_the_vehicle_was_at_their_time() {
    let t: Vec<f64> = (0..=100).map(|i| i as f64 * 0.1).collect();
    let points: Vec<[f64; 3]> = t.iter().map(|&t| [t, 2.0 * t, -t]).collect();
    let marks = [Mark::fault(2.05, 1, 0.3), Mark::declaration(2.5, 1, "", PALETTE[4]), Mark::fault(50.0, 2, 0.0)];
    let on_path = point_marks(&marks, &t, &points);
    // The first sample at or after the mark's time; a mark after the run is left out.
    assert_eq!(on_path.len(), 2);
    assert_eq!(on_path[0].point, points[21]);
    assert_eq!((on_path[0].marker, on_path[0].colour), (Marker::Cross, Rgb(0, 0, 0)));
    assert_eq!(on_path[1].point, points[25]);
    assert_eq!(on_path[1].label, "declared rotor 1 at 2.50 s");
    let path = out("marked_3d.svg");
    let extra =
        PointMark { point: [f64::NAN, 0.0, 0.0], label: "nowhere".into(), colour: PALETTE[6], marker: Marker::Square };
    let mut all = on_path.clone();
    all.push(extra);
    path_3d_marked(&path, "marked", &points, &[], ZAxis::Down, &all).unwrap();
    let svg = std::fs::read_to_string(&path).unwrap();
    assert_svg(&svg);
    let text = svg_reading::texts(&svg);
    assert!(text.contains(&"declared rotor 1 at 2.50 s".to_string()) && !text.contains(&"nowhere".to_string()));
    let crosses =
        svg_reading::in_colour(&svg_reading::polylines(&svg), "#000000").into_iter().filter(|l| l.is_cross()).count();
    assert_eq!(crosses, 2, "the fault's cross on the path and in the legend");
}
