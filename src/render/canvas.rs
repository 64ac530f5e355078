//! The SVG picture's frame: its layout in pixels (a title line on top, the
//! map with its axes in metres, a legend on its right, the scale bar under
//! it), world coordinates to pixels, and the text written so far.

use crate::world::World;
use glam::Vec2;
use std::fmt::Write as _;

/// The map's larger side, px.
const MAP: f32 = 900.0;
/// White space around the map, px.
pub(super) const PAD: f32 = 18.0;
/// The title line's height, px.
const TITLE: f32 = 44.0;
/// The band under the map holding the x axis's labels and the scale bar, px.
const FOOT: f32 = 78.0;
/// The band left of the map holding the y axis's labels, px.
pub(super) const AXIS: f32 = 58.0;
/// The legend's width, px.
pub(super) const LEGEND: f32 = 270.0;

/// The picture being written: its text so far and the mapping from world
/// coordinates (m, y up) to pixels (y down).
pub(super) struct Canvas {
    /// The area's bounding box, lower-left corner.
    pub(super) min: Vec2,
    /// The area's bounding box, upper-right corner.
    pub(super) max: Vec2,
    /// Pixels per metre.
    pub(super) scale: f32,
    /// The map's top-left corner, px.
    pub(super) origin: (f32, f32),
    /// Picture width and height, px.
    pub(super) w: f32,
    /// See [`Canvas::w`].
    pub(super) h: f32,
    /// The width of most lines, px.
    pub(super) stroke: f32,
    /// The SVG text written so far.
    pub(super) out: String,
}

impl Canvas {
    pub(super) fn new(world: &World, legend_height: f32) -> Canvas {
        let (min, max) = world.area.bounds();
        let size = max - min;
        let scale = MAP / size.max_element().max(f32::MIN_POSITIVE);
        let (map_w, map_h) = (size.x * scale, size.y * scale);
        Canvas {
            min,
            max,
            scale,
            origin: (AXIS, TITLE),
            w: AXIS + map_w + 2.0 * PAD + LEGEND,
            h: TITLE + map_h.max(legend_height) + FOOT,
            stroke: 1.3,
            out: String::new(),
        }
    }

    /// The map's width and height, px.
    pub(super) fn map_size(&self) -> (f32, f32) {
        let size = (self.max - self.min) * self.scale;
        (size.x, size.y)
    }

    /// A world point in pixels.
    pub(super) fn map(&self, p: Vec2) -> (f32, f32) {
        (
            self.origin.0 + (p.x - self.min.x) * self.scale,
            self.origin.1 + (self.max.y - p.y) * self.scale,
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

    /// World polylines as SVG path data, `M x,y L x,y …` each, closed with
    /// `Z` if `closed`.
    pub(super) fn path(&self, lines: &[Vec<Vec2>], closed: bool) -> String {
        let mut d = String::new();
        for line in lines {
            for (i, &p) in line.iter().enumerate() {
                let (x, y) = self.map(p);
                let _ = write!(d, "{}{x:.2},{y:.2} ", if i == 0 { 'M' } else { 'L' });
            }
            if closed {
                d.push_str("Z ");
            }
        }
        d.trim_end().to_string()
    }

    /// Half the side of a sensor's or a target's marker, px.
    pub(super) fn marker(&self) -> f32 {
        6.0
    }

    /// The `<svg>` element on white, and the clip that keeps the map's
    /// layers (sensing circles reach past S) out of the legend and title.
    pub(super) fn open(&mut self) {
        let (w, h) = (self.w, self.h);
        let (mw, mh) = self.map_size();
        let _ = writeln!(
            self.out,
            r#"<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {w:.0} {h:.0}" width="{w:.0}" height="{h:.0}" font-family="{}, sans-serif">"#,
            super::font::FAMILY
        );
        let _ = writeln!(
            self.out,
            r#"<defs><clipPath id="map"><rect x="0" y="{:.2}" width="{:.2}" height="{:.2}"/></clipPath></defs>"#,
            self.origin.1 - PAD,
            self.origin.0 + mw + PAD,
            mh + 2.0 * PAD
        );
        let _ = writeln!(
            self.out,
            r#"<rect x="0" y="0" width="{w:.0}" height="{h:.0}" fill="white"/>"#
        );
    }
}
