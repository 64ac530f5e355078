//! The picture's layers drawn from the world and the game's final state, in
//! Figure 2's colours: the area outlined, comm-poor zones shaded red,
//! obstacles black, C-targets shaded blue, targets blue with their trails,
//! detections as crosses, captures ringed green, sensors as sensing circles
//! and squares coloured by kind (pursuers green). Cones and trails are
//! clipped to S (`clip.rs`). The legend (`legend.rs`) draws the same marks
//! with the functions here.

use super::canvas::Canvas;
use super::clip::Area;
use crate::fields::ctarget::TrackCone;
use crate::game::sensor::{SensorMode, Task};
use crate::game::target::TargetMode;
use crate::game::{SensorView, TargetView};
use crate::world::{Scenario, World};
use glam::Vec2;
use std::fmt::Write as _;

/// A pursuer's colour, whatever its kind.
pub(super) const PURSUER: &str = "green";

/// Fill of C-targets and comm-poor zones, as SVG attributes.
pub(super) const CONE_FILL: &str = r#"fill="blue" fill-opacity="0.15""#;
/// See [`CONE_FILL`].
pub(super) const ZONE_FILL: &str = r#"fill="red" fill-opacity="0.25""#;

/// The area S, outlined twice as thick as the other lines.
pub(super) fn area(canvas: &mut Canvas, world: &World) {
    let _ = writeln!(
        canvas.out,
        r#"<polygon id="area" points="{}" fill="none" stroke="black" stroke-width="{:.2}"/>"#,
        canvas.points(world.area.vertices()),
        2.0 * canvas.stroke
    );
}

/// Comm-poor zones, shaded red.
pub(super) fn zones(canvas: &mut Canvas, world: &World) {
    let stroke = canvas.stroke;
    for z in &world.zones {
        let _ = writeln!(
            canvas.out,
            r#"<polygon class="zone" points="{}" {ZONE_FILL} stroke="red" stroke-width="{stroke:.2}"/>"#,
            canvas.points(z.vertices())
        );
    }
}

/// Obstacles, filled black.
pub(super) fn obstacles(canvas: &mut Canvas, world: &World) {
    for o in &world.obstacles {
        let _ = writeln!(
            canvas.out,
            r#"<polygon class="obstacle" points="{}" fill="black"/>"#,
            canvas.points(o.vertices())
        );
    }
}

/// C-targets, for the largest sensing radius (the apex width scales with
/// it), clipped to S: the shaded cone as convex pieces in one path (one
/// fill, so no seams), and its two edges as lines.
pub(super) fn cones(canvas: &mut Canvas, scenario: &Scenario, area: &Area, cones: &[TrackCone]) {
    let world = &scenario.world;
    let stroke = canvas.stroke;
    let r_max = world.sensors.iter().map(|s| s.radius).fold(0.0, f32::max);
    // Far enough that the cone's far edge lies outside S.
    let reach = 2.0 * (canvas.max - canvas.min).length();
    let a = scenario
        .coverage
        .cone
        .apex_half_width
        .unwrap_or(scenario.coverage.epsilon * r_max);
    let tan = scenario.coverage.cone.half_angle.tan();
    for cone in cones {
        let x = cone.x_axis();
        let far = cone.origin + cone.axis * reach;
        let w = a + reach * tan;
        let quad = [
            cone.origin - x * a,
            cone.origin + x * a,
            far + x * w,
            far - x * w,
        ];
        let pieces = area.clip_convex(&quad);
        if !pieces.is_empty() {
            let _ = writeln!(
                canvas.out,
                r#"<path class="cone" d="{}" {CONE_FILL} stroke="none"/>"#,
                canvas.path(&pieces, true)
            );
        }
        let mut edges = area.clip_polyline(&[quad[3], quad[0], quad[1], quad[2]]);
        edges.retain(|e| e.len() > 1);
        if !edges.is_empty() {
            let _ = writeln!(
                canvas.out,
                r#"<path class="cone-edge" d="{}" fill="none" stroke="blue" stroke-opacity="0.45" stroke-width="{stroke:.2}"/>"#,
                canvas.path(&edges, false)
            );
        }
    }
}

/// The colour of an escaped target and its trail.
pub(super) const ESCAPED: &str = "dimgray";

/// Each target's trail, clipped to S (an escaped target's in gray).
pub(super) fn trails(canvas: &mut Canvas, area: &Area, targets: &[TargetView]) {
    let stroke = canvas.stroke;
    for t in targets.iter().filter(|t| t.trail.len() > 1) {
        let parts = area.clip_polyline(&t.trail);
        let colour = if t.mode == TargetMode::Escaped {
            ESCAPED
        } else {
            "blue"
        };
        if !parts.is_empty() {
            let _ = writeln!(
                canvas.out,
                r#"<path class="trail" d="{}" fill="none" stroke="{colour}" stroke-width="{stroke:.2}" stroke-opacity="0.7"/>"#,
                canvas.path(&parts, false)
            );
        }
    }
}

/// A cross at each detection's measured position.
pub(super) fn detections(canvas: &mut Canvas, detections: &[Vec2]) {
    for &d in detections {
        let (x, y) = canvas.map(d);
        cross(canvas, x, y);
    }
}

/// The detection mark at (x, y), px.
pub(super) fn cross(canvas: &mut Canvas, x: f32, y: f32) {
    let s = 0.7 * canvas.marker();
    let _ = writeln!(
        canvas.out,
        r#"<path class="detection" d="M{:.2},{:.2} L{:.2},{:.2} M{:.2},{:.2} L{:.2},{:.2}" stroke="darkblue" stroke-width="{:.2}"/>"#,
        x - s,
        y - s,
        x + s,
        y + s,
        x - s,
        y + s,
        x + s,
        y - s,
        canvas.stroke
    );
}

/// Targets at their last position: a filled diamond while in S, hollow
/// and ringed green once captured (where the capture happened), a gray
/// hollow diamond with a cross where an escaped one left S.
pub(super) fn targets(canvas: &mut Canvas, targets: &[TargetView]) {
    for t in targets {
        let (x, y) = canvas.map(t.state.position);
        match t.mode {
            TargetMode::Captured => {
                diamond(canvas, x, y, false);
                ring(canvas, x, y);
            }
            TargetMode::Escaped => escaped(canvas, x, y),
            _ => diamond(canvas, x, y, true),
        }
    }
}

/// The escaped-target mark at (x, y), px.
pub(super) fn escaped(canvas: &mut Canvas, x: f32, y: f32) {
    let s = canvas.marker();
    let _ = writeln!(
        canvas.out,
        r#"<polygon class="escaped" points="{x:.2},{:.2} {:.2},{y:.2} {x:.2},{:.2} {:.2},{y:.2}" fill="none" stroke="{ESCAPED}" stroke-width="{:.2}"/>"#,
        y - s,
        x + s,
        y + s,
        x - s,
        canvas.stroke
    );
}

/// The target mark at (x, y), px: filled or hollow.
pub(super) fn diamond(canvas: &mut Canvas, x: f32, y: f32, filled: bool) {
    let s = canvas.marker();
    let fill = if filled { "blue" } else { "none" };
    let _ = writeln!(
        canvas.out,
        r#"<polygon class="target" points="{x:.2},{:.2} {:.2},{y:.2} {x:.2},{:.2} {:.2},{y:.2}" fill="{fill}" stroke="blue" stroke-width="{:.2}"/>"#,
        y - s,
        x + s,
        y + s,
        x - s,
        canvas.stroke
    );
}

/// The capture mark around (x, y), px.
pub(super) fn ring(canvas: &mut Canvas, x: f32, y: f32) {
    let _ = writeln!(
        canvas.out,
        r#"<circle class="capture" cx="{x:.2}" cy="{y:.2}" r="{:.2}" fill="none" stroke="{PURSUER}" stroke-width="{:.2}"/>"#,
        1.8 * canvas.marker(),
        1.5 * canvas.stroke
    );
}

/// A sensor's square at (x, y), px.
pub(super) fn square(canvas: &mut Canvas, x: f32, y: f32, colour: &str) {
    let half = canvas.marker();
    let _ = writeln!(
        canvas.out,
        r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{colour}"/>"#,
        x - half,
        y - half,
        2.0 * half,
        2.0 * half
    );
}

/// Whether `s` pursues or was sent to pursue (it is drawn green).
pub(super) fn is_pursuer(s: &SensorView) -> bool {
    s.mode == SensorMode::Pursuing || matches!(s.task, Task::Pursue { .. })
}

/// Sensors: the sensing circle and a square, coloured by kind, green while
/// pursuing or sent to pursue, with the sensor's id beside it (the id
/// `plan --sensor` and the trace use).
pub(super) fn sensors(canvas: &mut Canvas, sensors: &[SensorView]) {
    let stroke = canvas.stroke;
    for (id, s) in sensors.iter().enumerate() {
        let (cx, cy) = canvas.map(s.position);
        let colour = if is_pursuer(s) {
            PURSUER
        } else {
            s.kind.spec().colour
        };
        let m = canvas.marker();
        let _ = writeln!(
            canvas.out,
            r#"<text class="sensor-id" x="{:.1}" y="{:.1}" font-size="12" fill="{colour}" stroke="white" stroke-width="3" paint-order="stroke">{id}</text>"#,
            cx + m + 2.0,
            cy - m - 1.0
        );
        let _ = writeln!(
            canvas.out,
            r#"<circle class="disc" cx="{cx:.2}" cy="{cy:.2}" r="{:.2}" fill="none" stroke="{colour}" stroke-width="{stroke:.2}"/>"#,
            s.radius * canvas.scale
        );
        square(canvas, cx, cy, colour);
    }
}
