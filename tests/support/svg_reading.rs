//! Reading back what plotters' SVG backend wrote, for the figure tests: the text of
//! every `<text>` element and the stroke colour and point count of every `<polyline>`.
//! Used with `#[path = "support/svg_reading.rs"] mod svg_reading;`.

#![allow(dead_code)]

/// The contents of every `<text …>…</text>` element, trimmed, in document order, with
/// the entities plotters writes decoded.
pub fn texts(svg: &str) -> Vec<String> {
    placed_texts(svg).into_iter().map(|t| t.text).collect()
}

fn decode(text: &str) -> String {
    text.replace("&apos;", "'")
        .replace("&#39;", "'")
        .replace("&quot;", "\"")
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&amp;", "&")
}

/// One `<polyline>`: its stroke colour as written (`#1F77B4`) and number of points.
#[derive(Debug, Clone, PartialEq)]
pub struct Polyline {
    /// The `stroke` attribute.
    pub stroke: String,
    /// How many points it has.
    pub points: usize,
    /// The first point's x, px.
    pub first_x: i64,
    /// Whether every point has the same x (a vertical line or a piece of one).
    pub vertical: bool,
    /// The points, px.
    pub coords: Vec<(i64, i64)>,
}

impl Polyline {
    /// Drawn as a diagonal cross: five points, the middle one halfway between the
    /// first two, the first two on a diagonal.
    pub fn is_cross(&self) -> bool {
        let c = &self.coords;
        c.len() == 5
            && 2 * c[2].0 == c[0].0 + c[1].0
            && 2 * c[2].1 == c[0].1 + c[1].1
            && (c[1].0 - c[0].0).abs() == (c[1].1 - c[0].1).abs()
            && c[1].0 != c[0].0
    }
}

fn attribute<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let key = format!(" {name}=\"");
    let start = tag.find(&key)? + key.len();
    let end = tag[start..].find('"')? + start;
    Some(&tag[start..end])
}

/// Every `<polyline …/>` of the file.
pub fn polylines(svg: &str) -> Vec<Polyline> {
    svg.split("<polyline")
        .skip(1)
        .filter_map(|rest| {
            let tag = &rest[..rest.find('>')?];
            let points: Vec<(i64, i64)> = attribute(tag, "points")?
                .split_whitespace()
                .filter_map(|p| {
                    let (x, y) = p.split_once(',')?;
                    Some((x.parse().ok()?, y.parse().ok()?))
                })
                .collect();
            let first_x = points.first()?.0;
            Some(Polyline {
                stroke: attribute(tag, "stroke")?.to_string(),
                points: points.len(),
                first_x,
                vertical: points.iter().all(|p| p.0 == first_x),
                coords: points,
            })
        })
        .collect()
}

/// The polylines stroked in `colour` (`#RRGGBB`).
pub fn in_colour<'a>(lines: &'a [Polyline], colour: &str) -> Vec<&'a Polyline> {
    lines.iter().filter(|l| l.stroke == colour).collect()
}

/// The fill colours of every `<rect>` (bars, cells, the colour scale).
pub fn rect_fills(svg: &str) -> Vec<String> {
    svg.split("<rect")
        .skip(1)
        .filter_map(|rest| attribute(&rest[..rest.find('>')?], "fill").map(str::to_string))
        .collect()
}

/// One `<rect …/>`: its top-left corner and size, px, and its fill as written.
#[derive(Debug, Clone, PartialEq)]
pub struct Rect {
    /// Left edge, px.
    pub x: f64,
    /// Top edge, px (y grows downwards).
    pub y: f64,
    /// Width, px.
    pub width: f64,
    /// Height, px.
    pub height: f64,
    /// The `fill` attribute (`#RRGGBB`).
    pub fill: String,
}

/// Every `<rect …/>` of the file with its geometry, in document order.
pub fn rects(svg: &str) -> Vec<Rect> {
    svg.split("<rect")
        .skip(1)
        .filter_map(|rest| {
            let tag = &rest[..rest.find('>')?];
            let number = |name| attribute(tag, name)?.parse::<f64>().ok();
            Some(Rect {
                x: number("x")?,
                y: number("y")?,
                width: number("width")?,
                height: number("height")?,
                fill: attribute(tag, "fill")?.to_string(),
            })
        })
        .collect()
}

/// One `<text>` element: its anchor point, px, and its contents as [`texts`] reads them.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedText {
    /// The `x` attribute, px.
    pub x: f64,
    /// The `y` attribute, px.
    pub y: f64,
    /// The contents, trimmed and decoded.
    pub text: String,
}

/// Every `<text>` element with its anchor point, in document order.
pub fn placed_texts(svg: &str) -> Vec<PlacedText> {
    let mut out = Vec::new();
    let mut rest = svg;
    while let Some(start) = rest.find("<text") {
        let after = &rest[start..];
        let Some(open_end) = after.find('>') else { break };
        let Some(close) = after.find("</text>") else { break };
        let tag = &after[..open_end];
        let number = |name| attribute(tag, name).and_then(|v| v.parse::<f64>().ok()).unwrap_or(f64::NAN);
        out.push(PlacedText { x: number("x"), y: number("y"), text: decode(after[open_end + 1..close].trim()) });
        rest = &after[close + "</text>".len()..];
    }
    out
}

/// The `width` and `height` of the `<svg>` element, px.
pub fn size(svg: &str) -> Option<(u32, u32)> {
    let tag = &svg[svg.find("<svg")?..];
    let tag = &tag[..tag.find('>')?];
    Some((attribute(tag, "width")?.parse().ok()?, attribute(tag, "height")?.parse().ok()?))
}
