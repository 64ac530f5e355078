//! The picture's layers drawn from the world and the game's final state, in
//! Figure 2's colours: the area outlined, comm-poor zones shaded red,
//! obstacles black, C-targets shaded blue, targets blue with their trails,
//! sensors as sensing circles and squares coloured by kind (pursuers green).

use super::svg::Canvas;
use crate::fields::ctarget::TrackCone;
use crate::game::sensor::{SensorMode, Task};
use crate::game::target::TargetMode;
use crate::game::{SensorView, TargetView};
use crate::world::{Scenario, World};
use glam::Vec2;
use std::fmt::Write as _;

/// Sensor colours by kind index: UGV red, UAV purple (Figure 2), then others.
const KIND_COLOURS: [&str; 4] = ["red", "purple", "darkorange", "teal"];

/// The area S, outlined twice as thick as the other lines.
pub(super) fn area(canvas: &mut Canvas, world: &World) {
    let _ = writeln!(
        canvas.out,
        r#"<polygon points="{}" fill="none" stroke="black" stroke-width="{:.3}"/>"#,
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
            r#"<polygon points="{}" fill="red" fill-opacity="0.25" stroke="red" stroke-width="{stroke:.3}"/>"#,
            canvas.points(z.vertices())
        );
    }
}

/// Obstacles, filled black.
pub(super) fn obstacles(canvas: &mut Canvas, world: &World) {
    for o in &world.obstacles {
        let _ = writeln!(
            canvas.out,
            r#"<polygon points="{}" fill="black"/>"#,
            canvas.points(o.vertices())
        );
    }
}

/// C-targets: each cone clipped to the picture, for the largest sensing
/// radius (its apex width scales with it).
pub(super) fn cones(canvas: &mut Canvas, scenario: &Scenario, cones: &[TrackCone]) {
    let world = &scenario.world;
    let stroke = canvas.stroke;
    let r_max = world.sensors.iter().map(|s| s.radius).fold(0.0, f32::max);
    let reach = (canvas.max - canvas.min).length();
    for cone in cones {
        let a = scenario
            .coverage
            .cone
            .apex_half_width
            .unwrap_or(scenario.coverage.epsilon * r_max);
        let tan = scenario.coverage.cone.half_angle.tan();
        let x = cone.x_axis();
        let far = cone.origin + cone.axis * reach;
        let quad = [
            cone.origin - x * a,
            cone.origin + x * a,
            far + x * (a + reach * tan),
            far - x * (a + reach * tan),
        ];
        let _ = writeln!(
            canvas.out,
            r#"<polygon points="{}" fill="blue" fill-opacity="0.15" stroke="blue" stroke-opacity="0.4" stroke-width="{stroke:.3}"/>"#,
            canvas.points(&quad)
        );
    }
}

/// Targets: each trail, then a diamond at the last position (hollow once the
/// target is captured).
pub(super) fn targets(canvas: &mut Canvas, targets: &[TargetView]) {
    let stroke = canvas.stroke;
    for t in targets {
        if t.trail.len() > 1 {
            let _ = writeln!(
                canvas.out,
                r#"<polyline points="{}" fill="none" stroke="blue" stroke-width="{stroke:.3}" stroke-opacity="0.7"/>"#,
                canvas.points(&t.trail)
            );
        }
        let p = t.state.position;
        let size = canvas.marker();
        let diamond = [
            p + Vec2::new(0.0, size),
            p + Vec2::new(size, 0.0),
            p - Vec2::new(0.0, size),
            p - Vec2::new(size, 0.0),
        ];
        let fill = match t.mode {
            TargetMode::Captured => "none",
            _ => "blue",
        };
        let _ = writeln!(
            canvas.out,
            r#"<polygon points="{}" fill="{fill}" stroke="blue" stroke-width="{stroke:.3}"/>"#,
            canvas.points(&diamond)
        );
    }
}

/// Sensors: the sensing circle and a square, coloured by kind, green while
/// pursuing or sent to pursue.
pub(super) fn sensors(canvas: &mut Canvas, sensors: &[SensorView]) {
    let stroke = canvas.stroke;
    for s in sensors {
        let (cx, cy) = canvas.map(s.position);
        let pursuing = s.mode == SensorMode::Pursuing || matches!(s.task, Task::Pursue { .. });
        let colour = if pursuing {
            "green"
        } else {
            KIND_COLOURS[s.kind.index() % KIND_COLOURS.len()]
        };
        let _ = writeln!(
            canvas.out,
            r#"<circle cx="{cx:.2}" cy="{cy:.2}" r="{:.2}" fill="none" stroke="{colour}" stroke-width="{stroke:.3}"/>"#,
            s.radius
        );
        let half = canvas.marker();
        let _ = writeln!(
            canvas.out,
            r#"<rect x="{:.2}" y="{:.2}" width="{:.2}" height="{:.2}" fill="{colour}"/>"#,
            cx - half,
            cy - half,
            2.0 * half,
            2.0 * half
        );
    }
}
