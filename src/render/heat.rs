//! The optional heat map under the picture: per cell the best gain over
//! sensors or the best P_R over tracks and sensors, scaled between the
//! smallest and largest value shown, white to red (the legend shows the
//! scale, `legend.rs`). NaN cells are left blank.

use super::canvas::Canvas;
use super::FieldOverlay;
use crate::fields::FieldSet;
use crate::world::Scenario;
use glam::Vec2;
use std::fmt::Write as _;

/// The colour of a value at `s` ∈ [0, 1] of the scale: white to salmon red,
/// light enough that the red UGVs stay visible on it (the replay page uses
/// the same ramp).
pub(super) fn colour(s: f32) -> String {
    let s = s.clamp(0.0, 1.0);
    format!(
        "rgb(255,{:.0},{:.0})",
        255.0 * (1.0 - 0.48 * s),
        255.0 * (1.0 - 0.6 * s)
    )
}

/// The values `kind` shows per cell.
pub(super) fn values(fields: &FieldSet, kind: FieldOverlay) -> Vec<f32> {
    match kind {
        FieldOverlay::Gain => fields.best_gain(),
        FieldOverlay::PR => fields.best_p_r(),
    }
}

/// Draws the heat map of `kind` over the grid's cells; returns its range,
/// or `None` where no cell has a value (P_R without partially observed
/// tracks).
pub(super) fn draw(
    canvas: &mut Canvas,
    scenario: &Scenario,
    fields: &FieldSet,
    kind: FieldOverlay,
) -> Option<(f32, f32)> {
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
    let cell = scenario.grid.cell;
    let side = cell * canvas.scale;
    let origin = scenario.world.area.bounds().0;
    for (c, v) in values.iter().enumerate() {
        if v.is_nan() {
            continue;
        }
        let s = if hi > lo { (v - lo) / (hi - lo) } else { 1.0 };
        let (ix, iy) = (c % fields.nx, c / fields.nx);
        let corner = origin + Vec2::new(ix as f32 * cell, (iy + 1) as f32 * cell);
        let (x, y) = canvas.map(corner);
        // A hair wider than the cell, so anti-aliasing leaves no seams.
        let _ = writeln!(
            canvas.out,
            r#"<rect x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{w:.2}" fill="{}"/>"#,
            colour(s),
            w = side + 0.3
        );
    }
    Some((lo, hi))
}
