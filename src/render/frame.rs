//! What frames the map: the title line (what is drawn, the seed, the game
//! time), the axes with their ticks in metres (a user reads coordinates off
//! them for `plan --to X,Y`), and the scale bar under the map.

use super::canvas::{Canvas, PAD};
use std::fmt::Write as _;

/// Legend and axis text size, px.
pub(super) const TEXT: f32 = 15.0;

/// Text for SVG.
pub(super) fn xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Text at (x, y), px, `anchor` start, middle or end.
pub(super) fn text(canvas: &mut Canvas, (x, y): (f32, f32), size: f32, anchor: &str, body: &str) {
    let _ = writeln!(
        canvas.out,
        r#"<text x="{x:.1}" y="{y:.1}" font-size="{size}" text-anchor="{anchor}">{}</text>"#,
        xml(body)
    );
}

/// The title line over the map.
pub(super) fn title(canvas: &mut Canvas, title: &str, seed: u64, time: f64) {
    let line = format!("{title} — seed {seed}, game time t = {time:.1} s");
    text(canvas, (PAD, 29.0), 20.0, "start", &line);
}

/// The smallest length of 1, 2 or 5 × 10ⁿ metres at least `m`.
fn nice_length(m: f32) -> f32 {
    let ten = 10f32.powf(m.max(1e-6).log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|f| f * ten)
        .find(|&l| l >= m * 0.999)
        .unwrap_or(10.0 * ten)
}

/// A scale bar under the map's lower-left corner, about a fifth of its
/// width, in metres.
pub(super) fn scale_bar(canvas: &mut Canvas) {
    let metres = nice_length((canvas.max.x - canvas.min.x) / 5.0);
    let (x0, y) = (
        canvas.origin.0,
        canvas.origin.1 + canvas.map_size().1 + 56.0,
    );
    let x1 = x0 + metres * canvas.scale;
    let _ = writeln!(
        canvas.out,
        r#"<path class="scale" d="M{x0:.1},{y:.1} L{x1:.1},{y:.1} M{x0:.1},{:.1} L{x0:.1},{:.1} M{x1:.1},{:.1} L{x1:.1},{:.1}" stroke="black" stroke-width="2"/>"#,
        y - 6.0,
        y + 6.0,
        y - 6.0,
        y + 6.0
    );
    let label = format!("{} m", super::number(metres));
    text(canvas, (x1 + 8.0, y + 5.0), TEXT, "start", &label);
}

/// The smallest step of 1, 2 or 5 × 10ⁿ that cuts `span` into at most
/// `parts` pieces.
pub(super) fn nice_step(span: f32, parts: usize) -> f32 {
    let raw = span.max(1e-9) / parts.max(1) as f32;
    let ten = 10f32.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|f| f * ten)
        .find(|&s| s >= raw * 0.999)
        .unwrap_or(10.0 * ten)
}

/// The multiples of `step` in [lo, hi].
pub(super) fn ticks(lo: f32, hi: f32, step: f32) -> Vec<f32> {
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-4).floor() as i64;
    (first..=last).map(|i| i as f32 * step).collect()
}

/// The map's axes: ticks every 1, 2 or 5 × 10ⁿ m along its bottom and left
/// edges, labelled in metres.
pub(super) fn axes(canvas: &mut Canvas) {
    let (w, h) = canvas.map_size();
    let (left, top) = canvas.origin;
    let (bottom, right) = (top + h, left + w);
    let step = nice_step((canvas.max - canvas.min).max_element(), 8);
    let tick = 6.0;
    let xs = ticks(canvas.min.x, canvas.max.x, step);
    let ys = ticks(canvas.min.y, canvas.max.y, step);
    let mut d = format!(
        "M{left:.1},{bottom:.1} L{right:.1},{bottom:.1} M{left:.1},{top:.1} L{left:.1},{bottom:.1}"
    );
    for &x in &xs {
        let (px, _) = canvas.map(glam::Vec2::new(x, canvas.min.y));
        let _ = write!(d, " M{px:.1},{bottom:.1} L{px:.1},{:.1}", bottom + tick);
    }
    for &y in &ys {
        let (_, py) = canvas.map(glam::Vec2::new(canvas.min.x, y));
        let _ = write!(d, " M{left:.1},{py:.1} L{:.1},{py:.1}", left - tick);
    }
    let _ = writeln!(
        canvas.out,
        r#"<path class="axes" d="{d}" fill="none" stroke="black" stroke-width="1"/>"#
    );
    for &x in &xs {
        let (px, _) = canvas.map(glam::Vec2::new(x, canvas.min.y));
        text(
            canvas,
            (px, bottom + tick + 15.0),
            13.0,
            "middle",
            &super::number(x),
        );
    }
    for &y in &ys {
        let (_, py) = canvas.map(glam::Vec2::new(canvas.min.x, y));
        text(
            canvas,
            (left - tick - 4.0, py + 4.5),
            13.0,
            "end",
            &super::number(y),
        );
    }
    text(
        canvas,
        (right, bottom + tick + 15.0 + 16.0),
        13.0,
        "end",
        "x (m)",
    );
    let middle = top + h / 2.0;
    let _ = writeln!(
        canvas.out,
        r#"<text x="14" y="{middle:.1}" font-size="13" text-anchor="middle" transform="rotate(-90 14 {middle:.1})">y (m)</text>"#
    );
}
