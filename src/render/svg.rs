//! The SVG picture's frame: world coordinates to SVG coordinates, the line
//! width, and the order in which the layers are drawn (later ones on top).

use super::{heat, layers, FieldOverlay};
use crate::game::FinalState;
use crate::world::{Scenario, World};
use glam::Vec2;
use std::fmt::Write as _;

/// The picture being written: its text so far and the mapping from world
/// coordinates (y up) to SVG user units (y down), both in world units.
pub(super) struct Canvas {
    /// The area's bounding box, lower-left corner.
    pub(super) min: Vec2,
    /// The area's bounding box, upper-right corner.
    pub(super) max: Vec2,
    /// White space around the area, 3% of its larger side.
    margin: f32,
    /// Picture width, margins included.
    pub(super) w: f32,
    /// Picture height, margins included.
    pub(super) h: f32,
    /// Line width: 0.2% of the picture's larger side.
    pub(super) stroke: f32,
    /// The SVG text written so far.
    pub(super) out: String,
}

impl Canvas {
    fn new(world: &World) -> Canvas {
        let (min, max) = world.area.bounds();
        let margin = 0.03 * (max - min).max_element();
        let (w, h) = (max.x - min.x + 2.0 * margin, max.y - min.y + 2.0 * margin);
        Canvas {
            min,
            max,
            margin,
            w,
            h,
            stroke: 0.002 * w.max(h),
            out: String::new(),
        }
    }

    /// A world point in SVG coordinates.
    pub(super) fn map(&self, p: Vec2) -> (f32, f32) {
        (
            p.x - self.min.x + self.margin,
            self.max.y - p.y + self.margin,
        )
    }

    /// World points as an SVG `points` attribute.
    pub(super) fn points(&self, ps: &[Vec2]) -> String {
        ps.iter()
            .map(|&p| {
                let (x, y) = self.map(p);
                format!("{x:.2},{y:.2}")
            })
            .collect::<Vec<_>>()
            .join(" ")
    }

    /// Half the side of a sensor's or a target's marker.
    pub(super) fn marker(&self) -> f32 {
        0.012 * self.w.max(self.h)
    }

    /// The `<svg>` element, five pixels per world unit, on white.
    fn open(&mut self) {
        let (w, h) = (self.w, self.h);
        let _ = writeln!(
            self.out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w:.2} {h:.2}" width="{:.0}" height="{:.0}">"#,
            w * 5.0,
            h * 5.0
        );
        let _ = writeln!(
            self.out,
            r#"<rect x="0" y="0" width="{w:.2}" height="{h:.2}" fill="white"/>"#
        );
    }
}

/// The picture as SVG text. World y points up; SVG y points down.
pub fn svg(scenario: &Scenario, state: &FinalState, overlay: Option<FieldOverlay>) -> String {
    let world = &scenario.world;
    let mut canvas = Canvas::new(world);
    canvas.open();
    if let (Some(kind), Some(fields)) = (overlay, &state.fields) {
        heat::draw(&mut canvas, scenario, fields, kind);
    }
    layers::area(&mut canvas, world);
    layers::zones(&mut canvas, world);
    layers::obstacles(&mut canvas, world);
    layers::cones(&mut canvas, scenario, &state.cones);
    layers::targets(&mut canvas, &state.targets);
    layers::sensors(&mut canvas, &state.sensors);
    canvas.out.push_str("</svg>\n");
    canvas.out
}
