//! The legend beside the map: each mark the picture holds, drawn with the
//! layers' own functions, and nothing it does not hold; under a heat map its
//! colour bar with the field's name, ticks and range.

use super::canvas::{Canvas, LEGEND, PAD};
use super::frame::{nice_step, text, ticks, TEXT};
use super::heat::Scale;
use super::layers::{self, CONE_FILL, PURSUER, ZONE_FILL};
use super::FieldOverlay;
use crate::game::target::TargetMode;
use crate::game::FinalState;
use crate::world::{SensorKind, World};
use std::fmt::Write as _;

/// One legend row's height, px.
const ROW: f32 = 25.0;
/// The heat scale's block height, px.
const HEAT: f32 = 110.0;

/// What the picture holds, so that the legend names that and nothing else.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Drawn {
    /// The sensor kinds present, in kind order.
    pub(super) kinds: Vec<SensorKind>,
    pursuer: bool,
    discs: bool,
    targets: bool,
    escaped: bool,
    trails: bool,
    detections: bool,
    captures: bool,
    cones: bool,
    obstacles: bool,
    zones: bool,
}

impl Drawn {
    /// What `state` of `world` puts on the map.
    pub(super) fn of(world: &World, state: &FinalState) -> Drawn {
        let mut kinds: Vec<SensorKind> = state.sensors.iter().map(|s| s.kind).collect();
        kinds.sort_by_key(|k| k.index());
        kinds.dedup();
        let mode = |m: TargetMode| state.targets.iter().any(|t| t.mode == m);
        Drawn {
            kinds,
            pursuer: state.sensors.iter().any(layers::is_pursuer),
            discs: !state.sensors.is_empty(),
            targets: mode(TargetMode::Active) || mode(TargetMode::AvoidingObstacles),
            escaped: mode(TargetMode::Escaped),
            trails: state.targets.iter().any(|t| t.trail.len() > 1),
            detections: !state.detections.is_empty(),
            captures: mode(TargetMode::Captured),
            cones: !state.cones.is_empty(),
            obstacles: !world.obstacles.is_empty(),
            zones: !world.zones.is_empty(),
        }
    }

    /// Legend rows: the header, the kinds, every mark present, the area.
    fn rows(&self) -> usize {
        let marks = [
            self.pursuer,
            self.discs,
            self.targets,
            self.escaped,
            self.trails,
            self.detections,
            self.captures,
            self.cones,
            self.obstacles,
            self.zones,
        ];
        2 + self.kinds.len() + marks.iter().filter(|&&m| m).count()
    }

    /// The legend's height, px, with a heat map or without.
    pub(super) fn height(&self, heat: bool) -> f32 {
        self.rows() as f32 * ROW + if heat { HEAT } else { 0.0 } + PAD
    }
}

/// The heat map shown: which field, its range (`None`: no cell had a
/// value), and whether fields were computed at all.
pub(super) type HeatScale = (FieldOverlay, Option<Scale>, bool);

/// The legend, right of the map.
pub(super) fn legend(canvas: &mut Canvas, drawn: &Drawn, heat: Option<HeatScale>) {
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
    for &k in &drawn.kinds {
        let colour = k.spec().colour;
        row(canvas, k.spec().label, &|c, x, y| {
            layers::square(c, x, y, colour)
        });
    }
    if drawn.pursuer {
        row(canvas, "pursuer", &|c, x, y| {
            layers::square(c, x, y, PURSUER)
        });
    }
    let mut row =
        |on: bool, canvas: &mut Canvas, label: &str, mark: &dyn Fn(&mut Canvas, f32, f32)| {
            if on {
                row(canvas, label, mark);
            }
        };
    row(drawn.discs, canvas, "sensing disc", &disc_mark);
    row(drawn.targets, canvas, "target", &|c, x, y| {
        layers::diamond(c, x, y, true)
    });
    row(drawn.escaped, canvas, "escaped target", &|c, x, y| {
        layers::escaped(c, x, y)
    });
    row(drawn.trails, canvas, "target trail", &trail_mark);
    row(drawn.detections, canvas, "detection", &|c, x, y| {
        layers::cross(c, x, y)
    });
    row(drawn.captures, canvas, "capture", &|c, x, y| {
        layers::diamond(c, x, y, false);
        layers::ring(c, x, y);
    });
    row(drawn.cones, canvas, "C-target (partial track)", &cone_mark);
    row(
        drawn.obstacles,
        canvas,
        "obstacle",
        &swatch(r#"fill="black""#, "black"),
    );
    row(
        drawn.zones,
        canvas,
        "comm-poor zone",
        &swatch(ZONE_FILL, "red"),
    );
    row(true, canvas, "area S", &swatch(r#"fill="none""#, "black"));
    if let Some(scale) = heat {
        heat_scale(canvas, x, y, scale);
    }
}

/// A sensing disc's mark: a small circle.
fn disc_mark(c: &mut Canvas, x: f32, y: f32) {
    let _ = writeln!(
        c.out,
        r#"<circle cx="{x:.1}" cy="{y:.1}" r="9" fill="none" stroke="red" stroke-width="{:.2}"/>"#,
        c.stroke
    );
}

/// A target trail's mark: a short line.
fn trail_mark(c: &mut Canvas, x: f32, y: f32) {
    let _ = writeln!(
        c.out,
        r#"<path d="M{:.1},{y:.1} L{:.1},{y:.1}" stroke="blue" stroke-opacity="0.7" stroke-width="{:.2}"/>"#,
        x - 11.0,
        x + 11.0,
        c.stroke
    );
}

/// A C-target's mark: a widening cone, apex down.
fn cone_mark(c: &mut Canvas, x: f32, y: f32) {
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
}

/// A filled rectangle's mark (obstacles, zones, the area).
fn swatch(fill: &'static str, stroke: &'static str) -> impl Fn(&mut Canvas, f32, f32) {
    move |c: &mut Canvas, x: f32, y: f32| {
        let _ = writeln!(
            c.out,
            r#"<rect x="{:.1}" y="{:.1}" width="22" height="14" {fill} stroke="{stroke}" stroke-width="1.3"/>"#,
            x - 11.0,
            y - 7.0
        );
    }
}

/// The heat map's colour bar with the field's name and range.
fn heat_scale(canvas: &mut Canvas, x: f32, y: f32, (kind, range, computed): HeatScale) {
    let name = match kind {
        FieldOverlay::Gain => "heat map: best gain per cell",
        FieldOverlay::PR => "heat map: best P_R per cell",
    };
    text(canvas, (x, y + 10.0), TEXT, "start", name);
    let scale = match (range, computed) {
        (Some(scale), _) => scale,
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
    let _ = writeln!(canvas.out, r#"<g opacity="{}">"#, super::heat::OPACITY);
    for i in 0..steps {
        let s = (i as f32 + 0.5) / steps as f32;
        let _ = writeln!(
            canvas.out,
            r#"<rect x="{:.2}" y="{bar_y:.1}" width="{:.2}" height="16" fill="{}"/>"#,
            x + bar_w * i as f32 / steps as f32,
            bar_w / steps as f32 + 0.3,
            scale.colour_at(s)
        );
    }
    canvas.out.push_str("</g>\n");
    let _ = writeln!(
        canvas.out,
        r#"<rect class="heat-scale" x="{x:.1}" y="{bar_y:.1}" width="{bar_w:.1}" height="16" fill="none" stroke="black" stroke-width="0.8"/>"#
    );
    // Ticks at round values, labelled; a diverging scale's 0 among them.
    let mut parts = 4;
    let mut step = nice_step(scale.hi - scale.lo, parts);
    while ticks(scale.lo, scale.hi, step).len() < 3 && parts < 16 {
        parts += 2;
        step = nice_step(scale.hi - scale.lo, parts);
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    let below = bar_y + 16.0;
    for v in ticks(scale.lo, scale.hi, step) {
        let px = x + bar_w * scale.position(v);
        let _ = writeln!(
            canvas.out,
            r#"<path class="heat-tick" d="M{px:.1},{below:.1} L{px:.1},{:.1}" stroke="black" stroke-width="0.8"/>"#,
            below + 5.0
        );
        let label = format!("{v:.decimals$}")
            .replace("-0.", "−0.")
            .replace('-', "−");
        let label = if v == 0.0 { "0".to_string() } else { label };
        text(canvas, (px, below + 19.0), 12.0, "middle", &label);
    }
    if scale.signed {
        text(
            canvas,
            (x, below + 38.0),
            12.0,
            "start",
            "brown: loss, teal: gain, white: 0",
        );
    }
}
