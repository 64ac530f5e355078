//! What makes the map readable on its own: the title line (what is drawn,
//! the seed, the game time), the scale bar in metres, and the legend beside
//! the map, which draws each mark with the layers' own functions and, under
//! a heat map, its colour scale with the field's name and range.

use super::canvas::{Canvas, LEGEND, PAD};
use super::layers::{self, CONE_FILL, PURSUER, ZONE_FILL};
use super::{heat, FieldOverlay};
use crate::game::SensorView;
use crate::world::SensorKind;
use std::fmt::Write as _;

/// One legend row's height, px.
const ROW: f32 = 25.0;
/// The heat scale's block height, px.
const HEAT: f32 = 96.0;
/// Rows besides the sensor kinds: header, pursuer, disc, target, trail,
/// detection, capture, C-target, obstacle, zone, area.
const FIXED_ROWS: usize = 11;
/// Legend text size, px.
const TEXT: f32 = 15.0;

/// The sensor kinds present, in kind order.
pub(super) fn kinds(sensors: &[SensorView]) -> Vec<SensorKind> {
    let mut kinds: Vec<SensorKind> = sensors.iter().map(|s| s.kind).collect();
    kinds.sort_by_key(|k| k.index());
    kinds.dedup();
    kinds
}

/// The legend's height, px, for `kinds` sensor kinds and maybe a heat map.
pub(super) fn height(kinds: usize, heat: bool) -> f32 {
    (FIXED_ROWS + kinds) as f32 * ROW + if heat { HEAT } else { 0.0 } + PAD
}

/// Text for SVG.
fn xml(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Text at (x, y), px, `anchor` start, middle or end.
fn text(canvas: &mut Canvas, (x, y): (f32, f32), size: f32, anchor: &str, body: &str) {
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
        canvas.origin.1 + canvas.map_size().1 + 30.0,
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

/// The heat map shown: which field, its range (`None`: no cell had a
/// value), and whether fields were computed at all.
pub(super) type HeatScale = (FieldOverlay, Option<(f32, f32)>, bool);

/// The legend, right of the map.
pub(super) fn legend(canvas: &mut Canvas, kinds: &[SensorKind], heat: Option<HeatScale>) {
    let x = canvas.origin.0 + canvas.map_size().0 + 2.0 * PAD;
    let mut y = canvas.origin.1 + 4.0;
    text(canvas, (x, y + 6.0), 17.0, "start", "Legend");
    y += ROW + 4.0;
    let (sx, tx) = (x + 12.0, x + 32.0);
    let mut row = |canvas: &mut Canvas, label: &str, mark: &dyn Fn(&mut Canvas, f32, f32)| {
        mark(canvas, sx, y);
        text(canvas, (tx, y + 5.0), TEXT, "start", label);
        y += ROW;
    };
    for &k in kinds {
        let colour = k.spec().colour;
        row(canvas, k.spec().label, &|c, x, y| {
            layers::square(c, x, y, colour)
        });
    }
    row(canvas, "pursuer", &|c, x, y| {
        layers::square(c, x, y, PURSUER)
    });
    row(canvas, "sensing disc", &|c, x, y| {
        let _ = writeln!(
            c.out,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="9" fill="none" stroke="red" stroke-width="{:.2}"/>"#,
            c.stroke
        );
    });
    row(canvas, "target", &|c, x, y| layers::diamond(c, x, y, true));
    row(canvas, "target trail", &|c, x, y| {
        let _ = writeln!(
            c.out,
            r#"<path d="M{:.1},{y:.1} L{:.1},{y:.1}" stroke="blue" stroke-opacity="0.7" stroke-width="{:.2}"/>"#,
            x - 11.0,
            x + 11.0,
            c.stroke
        );
    });
    row(canvas, "detection", &|c, x, y| layers::cross(c, x, y));
    row(canvas, "capture", &|c, x, y| {
        layers::diamond(c, x, y, false);
        layers::ring(c, x, y);
    });
    row(canvas, "C-target (partial track)", &|c, x, y| {
        let _ = writeln!(
            c.out,
            r#"<polygon points="{:.1},{:.1} {:.1},{:.1} {:.1},{:.1} {:.1},{:.1}" {CONE_FILL} stroke="blue" stroke-opacity="0.45"/>"#,
            x - 3.0,
            y + 8.0,
            x + 3.0,
            y + 8.0,
            x + 11.0,
            y - 8.0,
            x - 11.0,
            y - 8.0
        );
    });
    let swatch = |fill: &'static str, stroke: &'static str| {
        move |c: &mut Canvas, x: f32, y: f32| {
            let _ = writeln!(
                c.out,
                r#"<rect x="{:.1}" y="{:.1}" width="22" height="14" {fill} stroke="{stroke}" stroke-width="1.3"/>"#,
                x - 11.0,
                y - 7.0
            );
        }
    };
    row(canvas, "obstacle", &swatch(r#"fill="black""#, "black"));
    row(canvas, "comm-poor zone", &swatch(ZONE_FILL, "red"));
    row(canvas, "area S", &swatch(r#"fill="none""#, "black"));
    if let Some(scale) = heat {
        heat_scale(canvas, x, y, scale);
    }
}

/// The heat map's colour bar with the field's name and range.
fn heat_scale(canvas: &mut Canvas, x: f32, y: f32, (kind, range, computed): HeatScale) {
    let name = match kind {
        FieldOverlay::Gain => "heat map: best gain per cell",
        FieldOverlay::PR => "heat map: best P_R per cell",
    };
    text(canvas, (x, y + 10.0), TEXT, "start", name);
    let (lo, hi) = match (range, computed) {
        (Some(r), _) => r,
        (None, true) => {
            let why = match kind {
                FieldOverlay::Gain => "(no cell has a value)",
                FieldOverlay::PR => "(no partially observed track)",
            };
            text(canvas, (x, y + 34.0), TEXT, "start", why);
            return;
        }
        (None, false) => {
            text(
                canvas,
                (x, y + 34.0),
                TEXT,
                "start",
                "(no fields were computed)",
            );
            return;
        }
    };
    let (bar_w, bar_y, steps) = (LEGEND - 3.0 * PAD, y + 24.0, 48);
    for i in 0..steps {
        let s = (i as f32 + 0.5) / steps as f32;
        let _ = writeln!(
            canvas.out,
            r#"<rect x="{:.2}" y="{bar_y:.1}" width="{:.2}" height="16" fill="{}"/>"#,
            x + bar_w * i as f32 / steps as f32,
            bar_w / steps as f32 + 0.3,
            heat::colour(s)
        );
    }
    let _ = writeln!(
        canvas.out,
        r#"<rect class="heat-scale" x="{x:.1}" y="{bar_y:.1}" width="{bar_w:.1}" height="16" fill="none" stroke="black" stroke-width="0.8"/>"#
    );
    let below = bar_y + 34.0;
    text(canvas, (x, below), TEXT, "start", &super::number(lo));
    text(canvas, (x + bar_w, below), TEXT, "end", &super::number(hi));
}
