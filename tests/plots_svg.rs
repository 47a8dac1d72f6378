//! SVG plots: files are written, contain the title and labels, skip NaN samples, and
//! bad input is an error naming the file.

use std::path::PathBuf;

use rotor_ftc::simulation::plots::{line_chart, path_3d, stacked_line_charts, Panel, PlotError, Series, ZAxis};
use rotor_ftc::simulation::trajectory::{paper_case1, paper_case2};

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
