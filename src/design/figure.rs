//! The figure of a search (feature `plots`): the Pareto front of worst post-loss ACAI with
//! yaw against hover efficiency, every ranked design, and the base frame marked.

use plotters::prelude::*;

use super::{DesignError, SearchReport};

/// The SVG text of the front of `report` (x: efficiency `η`, y: worst post-loss ACAI with
/// yaw, raw wrench units; the base frame a black cross).
pub fn front_svg(report: &SearchReport, title: &str) -> Result<String, DesignError> {
    let err = |e: &dyn std::fmt::Display| DesignError::Plot(e.to_string());
    let pts = |d: &super::Design| (d.objectives.efficiency, d.objectives.worst_acai_after_loss);
    let front: Vec<(f64, f64)> = report.front.iter().map(pts).collect();
    let ranked: Vec<(f64, f64)> = report.designs.iter().map(pts).collect();
    let base = pts(&report.base);
    let all: Vec<(f64, f64)> =
        front.iter().chain(&ranked).chain([&base]).copied().filter(|p| p.0.is_finite() && p.1.is_finite()).collect();
    let (mut x0, mut x1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.0), b.max(p.0)));
    let (mut y0, mut y1) = all.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| (a.min(p.1), b.max(p.1)));
    if !(x0.is_finite() && x1.is_finite()) {
        (x0, x1) = (0.0, 1.0);
    }
    if !(y0.is_finite() && y1.is_finite()) {
        (y0, y1) = (0.0, 1.0);
    }
    let pad = |lo: f64, hi: f64| {
        let w = (hi - lo).max(1e-3 * hi.abs().max(1e-9));
        (lo - 0.08 * w, hi + 0.08 * w)
    };
    let (x0, x1) = pad(x0, x1.min(1.0).max(x0));
    let (y0, y1) = pad(y0.min(0.0), y1);
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (800, 520)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| err(&e))?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 18))
            .margin(14)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc("hover efficiency (weight / thrust needed)")
            .y_desc("worst post-loss ACAI with yaw")
            .x_label_formatter(&|v: &f64| format!("{v:.3}"))
            .y_label_formatter(&|v: &f64| format!("{v:.3}"))
            .label_style(("sans-serif", 13))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|e| err(&e))?;
        let blue = RGBColor(31, 119, 180);
        let orange = RGBColor(255, 127, 14);
        chart
            .draw_series(LineSeries::new(front.iter().copied(), blue.stroke_width(2)))
            .map_err(|e| err(&e))?
            .label("Pareto front")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 16, y)], blue.stroke_width(2)));
        chart.draw_series(front.iter().map(|&p| Circle::new(p, 4, blue.filled()))).map_err(|e| err(&e))?;
        chart
            .draw_series(ranked.iter().map(|&p| Circle::new(p, 6, orange.stroke_width(2))))
            .map_err(|e| err(&e))?
            .label("ranked designs")
            .legend(move |(x, y)| Circle::new((x + 8, y), 5, orange.stroke_width(2)));
        chart
            .draw_series([Cross::new(base, 8, BLACK.stroke_width(3))])
            .map_err(|e| err(&e))?
            .label("base frame")
            .legend(|(x, y)| Cross::new((x + 8, y), 5, BLACK.stroke_width(2)));
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .label_font(("sans-serif", 14))
            .draw()
            .map_err(|e| err(&e))?;
        root.present().map_err(|e| err(&e))?;
    }
    Ok(text)
}
