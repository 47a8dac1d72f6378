//! Tests that a plausible bug in the report fails: the colour ramp by hand, the worst
//! cell and its title, the heat map's cells, labels and colour scale read back from the
//! SVG (each cell in its column and row, its label inside it, the axis labels under the
//! cells' centres), the histogram bins by hand and their bars side by side, the labels
//! of the settings, the markdown's optional parts, and which figures `write_report`
//! writes for which groups, with which data.

use std::path::PathBuf;

use super::super::stats::mutation_tests::row;
use super::super::stats::statistics;
use super::*;
use crate::files::{Inputs, OutputDir};
use crate::simulation::output::plots::Rgb;

#[path = "../../../tests/support/svg_reading.rs"]
mod svg_reading;
use svg_reading::{placed_texts, rects, size, texts, PlacedText, Rect};

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("rotor-ftc-report-mutation-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("a temporary folder");
    d
}

fn read(path: &Path) -> String {
    std::fs::read_to_string(path).expect("written")
}

fn hex(c: RGBColor) -> String {
    Rgb(c.0, c.1, c.2).hex()
}

/// Red (215, 48, 39) at 0, yellow (254, 224, 139) at ½, green (26, 152, 80) at 1,
/// straight lines between (each channel truncated to an integer), clamped outside.
#[test]
fn the_colour_ramp_runs_red_yellow_green_by_hand() {
    let c = |r| {
        let c = rate_colour(r);
        (c.0, c.1, c.2)
    };
    assert_eq!(c(0.0), (215, 48, 39));
    assert_eq!(c(-1.0), (215, 48, 39));
    // 215 + ½·39 = 234.5, 48 + ½·176 = 136, 39 + ½·100 = 89.
    assert_eq!(c(0.25), (234, 136, 89));
    assert_eq!(c(0.5), (254, 224, 139));
    // 254 − ½·228 = 140, 224 − ½·72 = 188, 139 − ½·59 = 109.5.
    assert_eq!(c(0.75), (140, 188, 109));
    assert_eq!(c(1.0), (26, 152, 80));
    assert_eq!(c(2.0), (26, 152, 80));
    // Just below ½, still on the red–yellow line: 215 + 0.98·39 = 253.22, ….
    assert_eq!(c(0.49), (253, 220, 137));
}

/// A faulty row of rotor `rotor` at `alpha`, isolated correctly or not.
fn faulty(rotor: usize, alpha: f64, correct: bool) -> RunRow {
    let mut r = row(Some((rotor, alpha)), 1, false);
    if !correct {
        r.verdict.isolated_rotor = Some(rotor + 1);
        r.verdict.wrong_declarations = 1;
    }
    r
}

/// `cells`: `(rotor, α, correct, runs)`.
fn rows_of(cells: &[(usize, f64, usize, usize)]) -> Vec<RunRow> {
    cells
        .iter()
        .flat_map(|&(rotor, alpha, correct, runs)| (0..runs).map(move |k| faulty(rotor, alpha, k < correct)))
        .collect()
}

/// Rotors 1 and 3 (0 and 2) × α 0.3, 0.6, 0.9, every cell's rate different.
const CELLS: [(usize, f64, usize, usize); 6] =
    [(0, 0.3, 0, 1), (0, 0.6, 1, 4), (0, 0.9, 1, 2), (2, 0.3, 2, 3), (2, 0.6, 3, 4), (2, 0.9, 1, 1)];

#[test]
fn the_worst_cell_is_the_first_of_the_lowest_and_cells_without_runs_are_passed_over() {
    let rows = rows_of(&[(0, 0.3, 1, 2), (0, 0.6, 1, 4), (1, 0.3, 1, 4), (1, 0.6, 1, 1)]);
    let mut g = statistics(&rows).groups.remove(0);
    let worst = worst_cell(&g).expect("cells");
    assert_eq!((worst.rotor, worst.alpha), (0, 0.6));
    assert_eq!(heat_map_title(&g), "s: isolation accuracy (worst: rotor 1, α = 0.6: 1/4 = 25 %)");
    // A cell without runs is no worst cell, wherever it stands.
    let empty = stats::AccuracyCell { rotor: 3, alpha: 0.1, correct: Rate { runs: 0, count: 0, rate: None } };
    g.accuracy.insert(0, empty.clone());
    g.accuracy.push(empty.clone());
    assert_eq!(worst_cell(&g).map(|c| (c.rotor, c.alpha)), Some((0, 0.6)));
    g.accuracy = vec![empty];
    assert!(worst_cell(&g).is_none());
    assert_eq!(heat_map_title(&g), "s: isolation accuracy per rotor and fault factor");
}

#[test]
fn the_heat_map_is_wide_enough_for_its_cells_and_its_title() {
    // 160 + 110 · 6 = 820 ≥ 9 · 20 + 40 = 220; the scale's 110 px beside it.
    assert_eq!(heat_map_size(6, 2, &"t".repeat(20)), (930, 270));
    // 9 · 60 + 40 = 580 ≥ 160 + 110 = 270.
    assert_eq!(heat_map_size(1, 3, &"t".repeat(60)), (690, 330));
    // Characters, not bytes: "α" is one.
    assert_eq!(heat_map_size(1, 1, &"α".repeat(60)), (690, 210));
}

fn centre_x(r: &Rect) -> f64 {
    r.x + 0.5 * r.width
}

fn centre_y(r: &Rect) -> f64 {
    r.y + 0.5 * r.height
}

fn one<'a>(texts: &'a [PlacedText], text: &str) -> &'a PlacedText {
    let found: Vec<&PlacedText> = texts.iter().filter(|t| t.text == text).collect();
    assert_eq!(found.len(), 1, "`{text}` once: {texts:?}");
    found[0]
}

/// Plotters writes whole pixels: positions are compared to 1.5 px.
fn near(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1.5
}

#[test]
fn the_heat_map_puts_each_cell_in_its_place_with_its_colour_label_and_the_scale_beside() {
    let g = statistics(&rows_of(&CELLS)).groups.remove(0);
    let dir = temp("heat-map");
    let path = dir.join("accuracy.svg");
    accuracy_heat_map(&path, &g).expect("drawn");
    let svg = read(&path);
    let (width, height) = size(&svg).expect("an svg element");
    assert_eq!((width, height), heat_map_size(3, 2, &heat_map_title(&g)));
    let split = f64::from(width - SCALE_WIDTH);
    let all = rects(&svg);
    let coloured: Vec<&Rect> = all.iter().filter(|r| r.fill != "#FFFFFF").collect();
    let cells: Vec<&Rect> = coloured.iter().copied().filter(|r| r.x + r.width <= split).collect();
    assert_eq!(cells.len(), 6, "{cells:?}");
    // Each cell by its colour (the rates differ), in the grid (α along x, rotor up y).
    let alphas = [0.3, 0.6, 0.9];
    let rotors = [0, 2];
    let at = |i: usize, j: usize| -> &Rect {
        let c = g.accuracy.iter().find(|c| c.alpha == alphas[i] && c.rotor == rotors[j]).expect("a cell");
        let colour = hex(rate_colour(c.correct.rate.expect("runs")));
        let found: Vec<&&Rect> = cells.iter().filter(|r| r.fill == colour).collect();
        assert_eq!(found.len(), 1, "cell ({i}, {j}) coloured {colour} once");
        found[0]
    };
    let (cw, ch) = (at(1, 0).x - at(0, 0).x, at(0, 0).y - at(0, 1).y);
    assert!(cw > 50.0 && ch > 30.0, "pitch {cw} × {ch} px");
    let texts = placed_texts(&svg);
    for i in 0..3 {
        for j in 0..2 {
            let r = at(i, j);
            // Pitch: α to the right, rotor upwards; the cell 0.94 × 0.90 of its pitch,
            // 0.03 and 0.05 of it in from the left and bottom.
            assert!(
                near(r.x, at(0, j).x + i as f64 * cw) && near(r.y, at(i, 0).y - j as f64 * ch),
                "({i}, {j}): {r:?}"
            );
            assert!(near(r.width, 0.94 * cw) && near(r.height, 0.90 * ch), "({i}, {j}): {r:?} at pitch {cw} × {ch}");
            // `correct/runs` at 0.38, 0.6 of the cell's square: 0.35 of the pitch in from
            // the rectangle's left edge, 0.35 down from its top.
            let c = g.accuracy.iter().find(|c| c.alpha == alphas[i] && c.rotor == rotors[j]).expect("a cell");
            let label = one(&texts, &format!("{}/{}", c.correct.count, c.correct.runs));
            assert!(near(label.x, r.x + 0.35 * cw) && near(label.y, r.y + 0.35 * ch), "({i}, {j}): {label:?} in {r:?}");
        }
    }
    // Axis labels: each factor once, under its column's centre; each rotor once, 1-based,
    // beside its row's centre; no other label.
    for (i, a) in alphas.iter().enumerate() {
        let t = one(&texts, &format!("α = {a}"));
        assert!(near(t.x, centre_x(at(i, 0))) && t.y > at(i, 0).y + at(i, 0).height, "{t:?}");
    }
    for (j, r) in rotors.iter().enumerate() {
        let t = one(&texts, &format!("rotor {}", r + 1));
        assert!(near(t.y, centre_y(at(0, j))) && t.x < at(0, j).x, "{t:?}");
    }
    let labels = texts.iter().filter(|t| t.text.starts_with("α = ") || t.text.starts_with("rotor ")).count();
    assert_eq!(labels, 5, "{texts:?}");
    // The colour scale beside: 50 bars from 0 % (bottom) to 100 % (top), each the colour
    // of its middle, stacked without gaps, of equal heights (to a pixel).
    let mut scale: Vec<&Rect> = coloured.iter().copied().filter(|r| r.x >= split).collect();
    assert_eq!(scale.len(), 50, "{scale:?}");
    scale.sort_by(|a, b| b.y.total_cmp(&a.y));
    let heights: Vec<f64> = scale.iter().map(|r| r.height).collect();
    let (lo, hi) = heights.iter().fold((f64::INFINITY, 0.0f64), |(a, b), &h| (a.min(h), b.max(h)));
    assert!(lo > 0.0 && hi - lo <= 1.0, "{heights:?}");
    for (k, r) in scale.iter().enumerate() {
        assert_eq!(r.fill, hex(rate_colour((k as f64 + 0.5) / 50.0)), "bar {k} from the bottom");
        if k + 1 < scale.len() {
            assert!(near(scale[k + 1].y + scale[k + 1].height, r.y), "bar {k} and the next: {r:?}, {:?}", scale[k + 1]);
        }
    }
    // The scale spans the cells' rows, from the bottom row's foot to the top row's head.
    let (bottom, top) = (scale[0].y + scale[0].height, scale[49].y);
    assert!(bottom > at(0, 0).y && top < at(0, 1).y + at(0, 1).height, "{bottom} … {top}");
    for tick in ["0 %", "100 %"] {
        assert!(texts.iter().any(|t| t.text == tick && t.x > split), "{tick}: {texts:?}");
    }
}

fn set(label: &str, values: &[f64]) -> (String, Vec<f64>) {
    (label.to_string(), values.to_vec())
}

#[test]
fn bins_span_the_finite_values_by_hand() {
    // 0..1 in two bins of ½: 0, 0.1, 0.1 | 0.95, 1 (the largest in the last bin).
    let b = bin(&[set("", &[0.0, 0.1, 0.1, 0.95, 1.0, f64::NAN, f64::INFINITY])], 2);
    assert_eq!(b, Bins { log: false, lo: 0.0, hi: 1.0, width: 0.5, counts: vec![vec![3, 2]], top: 3.0 * 1.1 });
    // Two sets on common bins: −1..3 in four bins of 1.
    let b = bin(&[set("a", &[-1.0, 0.5, 2.9]), set("b", &[3.0, 3.0, 1.0])], 4);
    assert_eq!((b.lo, b.hi, b.width), (-1.0, 3.0, 1.0));
    assert_eq!(b.counts, vec![vec![1, 1, 0, 1], vec![0, 0, 1, 2]]);
    assert!((b.top - 2.2).abs() < 1e-12);
    // One value: half a unit either side; none: 0..1 with top 1.1; no bins asked: one.
    let b = bin(&[set("", &[2.0, 2.0])], 3);
    assert_eq!((b.log, b.lo, b.hi, b.counts.clone()), (false, 1.5, 2.5, vec![vec![0, 2, 0]]));
    let b = bin(&[set("", &[f64::NAN])], 2);
    assert_eq!((b.lo, b.hi, b.counts.clone(), b.top), (0.0, 1.0, vec![vec![0, 0]], 1.1));
    assert_eq!(bin(&[set("", &[1.0, 2.0])], 0).counts, vec![vec![2]]);
}

#[test]
fn bins_are_logarithmic_only_for_positive_values_spanning_more_than_twenty_times() {
    // 0.01, 0.1, 1: log10 −2, −1, 0 in two bins of 1 (the largest in the last).
    let b = bin(&[set("", &[0.01, 0.1, 1.0])], 2);
    assert_eq!((b.log, b.lo, b.hi, b.width), (true, -2.0, 0.0, 1.0));
    assert_eq!(b.counts, vec![vec![1, 2]]);
    // Exactly twenty times: linear; a little more: logarithmic.
    assert!(!bin(&[set("", &[1.0, 20.0])], 2).log);
    assert!(bin(&[set("", &[1.0, 20.001])], 2).log);
    assert!(!bin(&[set("", &[0.04, 0.5])], 2).log);
    // A zero or a negative value: linear whatever the span.
    assert!(!bin(&[set("", &[0.0, 100.0])], 2).log);
    assert!(!bin(&[set("", &[-1.0, 100.0])], 2).log);
}

#[test]
fn histogram_bars_stand_side_by_side_in_each_bin_with_heights_in_proportion() {
    let dir = temp("histograms");
    let path = dir.join("h.svg");
    // Bins of ½ on 0..1: set a 2 | 1, set b 1 | 3.
    let sets = [set("first", &[0.0, 0.2, 1.0]), set("second", &[0.3, 0.6, 0.7, 0.9])];
    histograms(&path, "t", "x", &sets, 2).expect("drawn");
    let svg = read(&path);
    let colour = |s: usize| Rgb::hex(PALETTE[s]);
    // A set's bars stand on the axis; its legend's swatch, in the same colour, is a
    // 16 × 10 px box above them.
    let mut swatches = Vec::new();
    let bars: Vec<Vec<Rect>> = (0..2)
        .map(|s| {
            let mut v: Vec<Rect> = rects(&svg).into_iter().filter(|r| r.fill == colour(s)).collect();
            let axis = v.iter().map(|r| r.y + r.height).fold(0.0, f64::max);
            swatches.extend(v.iter().filter(|r| !near(r.y + r.height, axis)).cloned());
            v.retain(|r| near(r.y + r.height, axis));
            v.sort_by(|a, b| a.x.total_cmp(&b.x));
            v
        })
        .collect();
    assert_eq!(swatches.len(), 2, "one swatch a set: {swatches:?}");
    for r in &swatches {
        assert!(near(r.width, 16.0) && near(r.height, 10.0), "{r:?}");
    }
    assert!(near(swatches[0].x, swatches[1].x) && swatches[1].y > swatches[0].y, "{swatches:?}");
    // The legend's box (white, not the background at the origin) holds both swatches, each
    // left of its label.
    let boxes: Vec<Rect> = rects(&svg).into_iter().filter(|r| r.fill == "#FFFFFF" && r.x > 0.0).collect();
    assert_eq!(boxes.len(), 1, "one legend box: {boxes:?}");
    let b = &boxes[0];
    let labels = placed_texts(&svg);
    for (r, name) in swatches.iter().zip(["first", "second"]) {
        assert!(
            r.x >= b.x && r.x + r.width <= b.x + b.width && r.y >= b.y && r.y + r.height <= b.y + b.height,
            "{r:?} in {b:?}"
        );
        assert!(r.x + r.width < one(&labels, name).x, "{r:?} left of `{name}`");
    }
    assert_eq!((bars[0].len(), bars[1].len()), (2, 2), "{bars:?}");
    // Bin k holds set 0 then set 1, each half the bin wide, without gaps.
    let w = bars[0][0].width;
    let order = [&bars[0][0], &bars[1][0], &bars[0][1], &bars[1][1]];
    for (k, r) in order.iter().enumerate() {
        assert!(near(r.width, w) && near(r.x, order[0].x + k as f64 * w), "bar {k}: {r:?}, width {w}");
    }
    // Heights: counts 2, 1, 1, 3 on an axis up to 3.3; bottoms on one line.
    let unit = order[3].height / 3.0;
    for (r, count) in order.iter().zip([2.0, 1.0, 1.0, 3.0]) {
        assert!(near(r.height, count * unit), "{r:?}: {count} × {unit}");
        assert!(near(r.y + r.height, order[0].y + order[0].height));
    }
    // The axis is 1.1 × the largest count: the tallest bar's top is 0.3 units below it.
    let text = texts(&svg);
    assert!(text.contains(&"first".into()) && text.contains(&"second".into()), "a legend: {text:?}");
    assert!(!text.iter().any(|t| t.contains("log scale")));
    // One set, even a labelled one: no legend.
    histograms(&path, "t", "x", &[set("only", &[0.1, 0.2])], 2).expect("drawn");
    let one_set = read(&path);
    assert!(!texts(&one_set).contains(&"only".to_string()), "{:?}", texts(&one_set));
    assert_eq!(rects(&one_set).iter().filter(|r| r.fill == colour(0)).count(), 2);
    assert!(!rects(&one_set).iter().any(|r| r.fill == "#FFFFFF" && r.x > 0.0), "no legend box");
    // Logarithmic bins say so on the axis.
    histogram(&path, "t", "x", &[0.01, 1.0], 2).expect("drawn");
    let text = texts(&read(&path));
    assert!(text.iter().any(|t| t == "x, log scale"), "{text:?}");
    assert!(rects(&read(&path)).iter().filter(|r| r.fill == colour(0)).count() == 2);
    // Four decades (0.001 … 10): only whole decades are labelled, as plain numbers (on a
    // short axis every tick would be, to two digits: `0.0010`, `0.0032`, …).
    histogram(&path, "t", "x", &[0.001, 0.02, 10.0], 4).expect("drawn");
    let text = texts(&read(&path));
    for decade in ["0.001", "0.01", "0.1", "1", "10"] {
        assert!(text.iter().any(|t| t == decade), "{decade}: {text:?}");
    }
    assert!(!text.iter().any(|t| t.starts_with("0.00") && t.len() > 5), "{text:?}");
}

#[test]
fn the_decision_is_read_from_the_settings_label() {
    assert_eq!(detector_setting("a=1;ftc.detector=paper;b=2"), Some("paper"));
    assert_eq!(detector_setting(" ftc.detector = glr "), Some("glr"));
    assert_eq!(detector_setting("ftc.detectors=glr;a=1"), None);
    assert_eq!(detector_setting(""), None);
    assert_eq!(without_detector("a=1;ftc.detector=paper;b=2"), "a=1;b=2");
    assert_eq!(without_detector("ftc.detector=glr"), "");
    assert_eq!(without_detector("a=1"), "a=1");
    assert_eq!(without_detector("flag;;ftc.detector=glr"), "flag");
    let mut g = statistics(&[faulty(0, 0.3, true)]).groups.remove(0);
    assert_eq!(decision_name(&g), "the scenario's own");
    let file = super::super::run::mutation_tests::hover_file("decision");
    g.scenario = file.display().to_string();
    let loaded = crate::simulation::scenario::Scenario::load(&g.scenario).expect("a scenario file");
    assert_eq!(decision_name(&g), format!("{} (the scenario's)", loaded.ftc.detector.name()));
    g.settings = "x=1;ftc.detector=paper".into();
    assert_eq!(decision_name(&g), "paper");
}

#[test]
fn figures_are_formatted_by_hand() {
    assert_eq!(rate(&Rate { runs: 4, count: 1, rate: Some(0.25) }), "25.0 % (1/4)");
    assert_eq!(rate(&Rate { runs: 0, count: 0, rate: None }), "—");
    let d = Distribution { count: 3, min: 0.01, mean: 0.1, median: 0.05, p95: 0.1, max: 0.2 };
    assert_eq!(dist(&Some(d), " s", 3), "median 0.050 s, 95th percentile 0.100 s, max 0.200 s (n = 3)");
    assert_eq!(dist(&None, " s", 3), "— (none)");
    // 1 − 0.7 is 0.30000000000000004: shown rounded to nine digits.
    assert_eq!(loss(Some(0.7)), "70 % (α = 0.3)");
    assert_eq!(loss(None), "—");
    assert_eq!(round(1.0 - 0.7), 0.3);
    assert_eq!(round(0.1234567891), 0.123456789);
    assert_eq!(round(2.4e-10), 0.0);
    assert_eq!(round(-2.5), -2.5);
}

#[test]
fn the_markdown_shows_stopped_runs_and_the_survival_comparison_only_when_there_are_any() {
    let mut rows = rows_of(&[(0, 0.3, 1, 2)]);
    let plain = markdown(&statistics(&rows), &[vec!["accuracy_1.svg".into()]], &["runs.csv".into()]);
    assert!(plain.starts_with("# Fault campaign report\n\n2 runs from runs.csv.\n"), "{plain}");
    assert!(plain.contains("## Group 1: s, scenario as is, FTC on"), "{plain}");
    assert!(plain.contains("![accuracy_1.svg](accuracy_1.svg)"), "{plain}");
    assert!(!plain.contains("runs stopped for another reason"), "{plain}");
    assert!(!plain.contains("## Survival with and without FTC"), "{plain}");
    rows[0].failure = "the loop stopped".into();
    let mut without = rows_of(&[(0, 0.3, 0, 2)]);
    for r in &mut without {
        r.ftc = false;
    }
    rows.extend(without);
    let both = markdown(&statistics(&rows), &[], &["runs.csv".into()]);
    assert!(both.contains("| runs stopped for another reason (see `failure` in runs.csv) | 1 |"), "{both}");
    assert!(both.contains("## Survival with and without FTC"), "{both}");
}

/// Rows of `scenario` with `settings`, FTC `ftc`: two faulty runs (latencies 0.1 and
/// `latency`, `α̂ − α` = 0.02 and −0.01; one more isolated wrongly) and one fault-free.
fn group(scenario: &str, settings: &str, ftc: bool, latency: f64) -> Vec<RunRow> {
    let mut rows = vec![faulty(1, 0.5, true), faulty(1, 0.5, true), faulty(1, 0.5, false), row(None, 0, false)];
    rows[0].verdict.alpha_hat = Some(0.52);
    rows[1].verdict.alpha_hat = Some(0.49);
    rows[1].verdict.latency_s = Some(latency);
    rows[2].verdict.alpha_hat = Some(0.9);
    rows[2].verdict.latency_s = Some(7.0);
    for r in &mut rows {
        r.scenario = scenario.into();
        r.settings = settings.into();
        r.ftc = ftc;
    }
    rows
}

#[test]
fn each_ftc_group_with_faulty_runs_gets_its_figures_with_its_own_data() {
    let mut rows = group("s", "k=1;ftc.detector=glr", true, 0.2);
    rows.extend(group("s", "ftc.detector=paper;k=1", true, 0.4));
    rows.extend(group("s", "k=2;ftc.detector=paper", true, 0.8));
    rows.extend(group("t", "k=1;ftc.detector=paper", true, 1.6));
    rows.extend(group("s", "k=1;ftc.detector=glr", false, 3.2));
    rows.extend(group("s", "k=3", true, 6.4).into_iter().filter(|r| r.fault.is_none()));
    rows.extend(group("s", "ftc.detector=other;k=1", true, 12.8).into_iter().filter(|r| r.fault.is_none()));
    let stats = statistics(&rows);
    let label = |g: &GroupStats| (g.scenario.clone(), g.settings.clone(), g.ftc);
    let index = |s: &str, settings: &str, ftc: bool| {
        stats.groups.iter().position(|g| label(g) == (s.into(), settings.into(), ftc)).expect("a group")
    };
    let glr = &stats.groups[index("s", "k=1;ftc.detector=glr", true)];
    let data = figure_data(&stats, &rows, glr);
    // The group itself first, then only the other decision of the same scenario and
    // settings that has faulty runs; the latencies its own (the wrong isolation's 7 s included: it is the
    // first declaration naming the faulty rotor).
    assert_eq!(data.latency, vec![set("glr", &[0.1, 0.2, 7.0]), set("paper", &[0.1, 0.4, 7.0])]);
    assert_eq!(data.latency_title, "s: detection latency by decision");
    let errors: Vec<f64> = data.alpha_errors.iter().map(|e| round(*e)).collect();
    assert_eq!(errors, vec![0.02, -0.01], "correct isolations only");
    let alone = figure_data(&stats, &rows, &stats.groups[index("t", "k=1;ftc.detector=paper", true)]);
    assert_eq!(alone.latency, vec![set("paper", &[0.1, 1.6, 7.0])]);
    assert_eq!(alone.latency_title, "t: detection latency");

    let path = temp("write-report");
    let mut dir = OutputDir::prepare(&path, Inputs::default(), false).expect("a fresh folder");
    let (written_stats, written) = write_report(&mut dir, &rows, &["r.csv".into()]).expect("written");
    assert_eq!(written_stats, stats);
    let mut expected: Vec<PathBuf> = Vec::new();
    for (k, g) in stats.groups.iter().enumerate() {
        if g.ftc && g.faulty_runs > 0 {
            for kind in ["accuracy", "latency", "alpha_error"] {
                expected.push(path.join(format!("{kind}_{}.svg", k + 1)));
            }
        }
    }
    assert_eq!(expected.len(), 12, "four FTC groups with faulty runs");
    expected.push(path.join("summary.json"));
    expected.push(path.join("report.md"));
    assert_eq!(written, expected);
    for p in &written {
        assert!(p.is_file(), "{}", p.display());
    }
    let n = index("s", "k=1;ftc.detector=glr", true) + 1;
    let md = read(&path.join("report.md"));
    assert!(md.contains(&format!("![latency_{n}.svg](latency_{n}.svg)")), "{md}");
    assert!(md.contains("r.csv"), "{md}");
    let json: serde_json::Value = serde_json::from_str(&read(&path.join("summary.json"))).expect("JSON");
    assert_eq!(json["runs"], rows.len());
    let latency = texts(&read(&path.join(format!("latency_{n}.svg"))));
    assert!(latency.contains(&"s: detection latency by decision".into()), "{latency:?}");
}

/// A larger map (9 factors × 4 rotors: the tick count `2n + 1` asks for every half
/// step, which plotters gives only if asked for enough): each factor and rotor labelled
/// once, in order, evenly spaced.
#[test]
fn every_factor_and_rotor_of_a_larger_map_is_labelled_once_in_order() {
    let alphas: Vec<f64> = (1..=9).map(|k| f64::from(k) / 10.0).collect();
    let cells: Vec<(usize, f64, usize, usize)> =
        (0..4).flat_map(|r| alphas.iter().map(move |&a| (r, a, 1, 1))).collect();
    let g = statistics(&rows_of(&cells)).groups.remove(0);
    let dir = temp("larger-map");
    let path = dir.join("accuracy.svg");
    accuracy_heat_map(&path, &g).expect("drawn");
    let texts = placed_texts(&read(&path));
    let xs: Vec<f64> = alphas.iter().map(|a| one(&texts, &format!("α = {a}")).x).collect();
    let ys: Vec<f64> = (1..=4).map(|r| one(&texts, &format!("rotor {r}")).y).collect();
    let even = |v: &[f64], increasing: bool| {
        let step = v[1] - v[0];
        (step > 0.0) == increasing && v.windows(2).all(|w| near(w[1] - w[0], step))
    };
    assert!(even(&xs, true), "{xs:?}");
    assert!(even(&ys, false), "{ys:?}");
    let labels = texts.iter().filter(|t| t.text.starts_with("α = ") || t.text.starts_with("rotor ")).count();
    assert_eq!(labels, 13, "{texts:?}");
}

/// A group without cells (none of its runs faulty) still gets a map: the general title,
/// one empty cell's axes, no factor or rotor label (and no index past the empty lists).
#[test]
fn a_group_without_cells_draws_an_empty_map() {
    let mut g = statistics(&rows_of(&CELLS)).groups.remove(0);
    g.accuracy.clear();
    let dir = temp("empty-map");
    let path = dir.join("accuracy.svg");
    accuracy_heat_map(&path, &g).expect("drawn");
    let texts = texts(&read(&path));
    assert!(texts.contains(&"s: isolation accuracy per rotor and fault factor".to_string()), "{texts:?}");
    assert!(!texts.iter().any(|t| t.starts_with("α = ") || t.starts_with("rotor ")), "{texts:?}");
}
