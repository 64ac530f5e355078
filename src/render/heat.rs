//! The optional heat map under the picture: per cell the best gain over
//! sensors or the best P_R over tracks and sensors. P_R, a probability,
//! in viridis (perceptual: equal steps look equal, and it reads in grey);
//! the gain, a signed difference of probabilities, in a diverging map
//! centred on 0 (brown below, teal above, white at 0), whose colours clash
//! neither with the red zones nor with the sensors' and targets' marks.
//! The cells are drawn translucent so that the marks stay readable, and P_R
//! only where it is positive. The
//! legend shows the colour bar with its ticks (`legend.rs`); the replay page
//! uses the same two maps. NaN cells are left blank.

use super::canvas::Canvas;
use super::FieldOverlay;
use crate::fields::FieldSet;
use crate::world::Scenario;
use glam::Vec2;
use std::fmt::Write as _;

/// viridis at nine evenly spaced points (matplotlib's table).
const VIRIDIS: [[u8; 3]; 9] = [
    [68, 1, 84],
    [71, 44, 122],
    [59, 81, 139],
    [44, 113, 142],
    [33, 144, 141],
    [39, 173, 129],
    [92, 200, 99],
    [170, 220, 50],
    [253, 231, 37],
];

/// A diverging map (ColorBrewer's BrBG) from its low end to its high end,
/// white in the middle.
const DIVERGING: [[u8; 3]; 9] = [
    [140, 81, 10],
    [191, 129, 45],
    [223, 194, 125],
    [246, 232, 195],
    [245, 245, 245],
    [199, 234, 229],
    [128, 205, 193],
    [53, 151, 143],
    [1, 102, 94],
];

/// Opacity of the heat map's cells.
pub(super) const OPACITY: f32 = 0.7;

/// The colour at `s` ∈ [0, 1] of a table, linearly between its points.
fn interpolate(table: &[[u8; 3]; 9], s: f32) -> String {
    let t = s.clamp(0.0, 1.0) * 8.0;
    let i = (t.floor() as usize).min(7);
    let f = t - i as f32;
    let c: Vec<String> = (0..3)
        .map(|k| {
            let (a, b) = (table[i][k] as f32, table[i + 1][k] as f32);
            format!("{:.0}", a + (b - a) * f)
        })
        .collect();
    format!("rgb({})", c.join(","))
}

/// How values map to colours: the field's range and its colour map.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Scale {
    /// The smallest value the colours span.
    pub(super) lo: f32,
    /// The largest.
    pub(super) hi: f32,
    /// Diverging about 0 (the gain), else viridis.
    pub(super) signed: bool,
}

impl Scale {
    /// The scale of `kind` over values in [lo, hi]: the gain's symmetric
    /// about 0, P_R's the values' own range.
    pub(super) fn of(kind: FieldOverlay, lo: f32, hi: f32) -> Scale {
        match kind {
            FieldOverlay::Gain => {
                let m = lo.abs().max(hi.abs()).max(f32::MIN_POSITIVE);
                Scale {
                    lo: -m,
                    hi: m,
                    signed: true,
                }
            }
            FieldOverlay::PR => Scale {
                lo,
                hi,
                signed: false,
            },
        }
    }

    /// Where `v` falls on the colour bar, in [0, 1].
    pub(super) fn position(&self, v: f32) -> f32 {
        if self.hi > self.lo {
            ((v - self.lo) / (self.hi - self.lo)).clamp(0.0, 1.0)
        } else {
            1.0
        }
    }

    /// The colour at position `s` of the bar.
    pub(super) fn colour_at(&self, s: f32) -> String {
        interpolate(if self.signed { &DIVERGING } else { &VIRIDIS }, s)
    }
}

/// The values `kind` shows per cell.
pub(super) fn values(fields: &FieldSet, kind: FieldOverlay) -> Vec<f32> {
    match kind {
        FieldOverlay::Gain => fields.best_gain(),
        FieldOverlay::PR => fields.best_p_r(),
    }
}

/// Draws the heat map of `kind` over the grid's cells; returns its scale,
/// or `None` where no cell has a value (P_R without partially observed
/// tracks).
pub(super) fn draw(
    canvas: &mut Canvas,
    scenario: &Scenario,
    fields: &FieldSet,
    kind: FieldOverlay,
) -> Option<Scale> {
    let values = values(fields, kind);
    let (lo, hi) = values
        .iter()
        .filter(|v| !v.is_nan())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    if lo > hi {
        return None;
    }
    let scale = Scale::of(kind, lo, hi);
    let cell = scenario.grid.cell;
    let side = cell * canvas.scale;
    let origin = scenario.world.area.bounds().0;
    let _ = writeln!(canvas.out, r#"<g class="heat" opacity="{OPACITY}">"#);
    for (c, v) in values.iter().enumerate() {
        // A P_R of 0 is no hypothesis there: left blank, as no value is, so
        // that the map is not a sheet of the scale's darkest colour.
        if v.is_nan() || (!scale.signed && *v <= 0.0) {
            continue;
        }
        let (ix, iy) = (c % fields.nx, c / fields.nx);
        let corner = origin + Vec2::new(ix as f32 * cell, (iy + 1) as f32 * cell);
        let (x, y) = canvas.map(corner);
        // A hair wider than the cell, so anti-aliasing leaves no seams.
        let _ = writeln!(
            canvas.out,
            r#"<rect x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{w:.2}" fill="{}"/>"#,
            scale.colour_at(scale.position(*v)),
            w = side + 0.3
        );
    }
    canvas.out.push_str("</g>\n");
    Some(scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_maps_run_from_end_to_end_and_the_gain_is_centred_on_zero() {
        let p = Scale::of(FieldOverlay::PR, 0.0, 1.0);
        assert_eq!(p.colour_at(0.0), "rgb(68,1,84)");
        assert_eq!(p.colour_at(1.0), "rgb(253,231,37)");
        let g = Scale::of(FieldOverlay::Gain, -0.01, 0.04);
        assert_eq!((g.lo, g.hi), (-0.04, 0.04));
        assert_eq!(g.position(0.0), 0.5);
        assert_eq!(g.colour_at(g.position(0.0)), "rgb(245,245,245)");
    }
}
