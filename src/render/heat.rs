//! The optional heat map under the picture: per cell the best gain over
//! sensors or the best P_R over tracks and sensors, scaled between the
//! smallest and largest value shown, white to red. NaN cells are left blank.

use super::svg::Canvas;
use super::FieldOverlay;
use crate::fields::FieldSet;
use crate::world::Scenario;
use glam::Vec2;
use std::fmt::Write as _;

/// Draws the heat map of `kind` over the grid's cells.
pub(super) fn draw(
    canvas: &mut Canvas,
    scenario: &Scenario,
    fields: &FieldSet,
    kind: FieldOverlay,
) {
    let values = best_per_cell(fields, kind);
    let (lo, hi) = values
        .iter()
        .filter(|v| !v.is_nan())
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let cell = scenario.grid.cell;
    let origin = scenario.world.area.bounds().0;
    let (min, max) = (canvas.min, canvas.max);
    for (c, v) in values.iter().enumerate() {
        if v.is_nan() || hi <= lo {
            continue;
        }
        let s = (v - lo) / (hi - lo);
        let nx = ((max.x - min.x) / cell).ceil().max(1.0) as usize;
        let (ix, iy) = (c % nx, c / nx);
        let corner = origin + Vec2::new(ix as f32 * cell, (iy + 1) as f32 * cell);
        let (x, y) = canvas.map(corner);
        let _ = writeln!(
            canvas.out,
            r#"<rect x="{x:.2}" y="{y:.2}" width="{cell:.2}" height="{cell:.2}" fill="rgb(255,{g},{b})" fill-opacity="0.6"/>"#,
            g = (255.0 * (1.0 - 0.8 * s)) as u8,
            b = (255.0 * (1.0 - s)) as u8
        );
    }
}

/// Per cell, the largest non-NaN value of the overlay's fields (NaN if none).
fn best_per_cell(fields: &FieldSet, kind: FieldOverlay) -> Vec<f32> {
    let best =
        |it: &mut dyn Iterator<Item = f32>| it.filter(|v| !v.is_nan()).fold(f32::NAN, f32::max);
    (0..fields.cells())
        .map(|c| match kind {
            FieldOverlay::Gain => best(&mut (0..fields.n_sensors).map(|j| fields.gain_of(j)[c])),
            FieldOverlay::PR => best(
                &mut (0..fields.n_tracks)
                    .flat_map(|t| (0..fields.n_sensors).map(move |j| (t, j)))
                    .map(|(t, j)| fields.p_r_of(t, j)[c]),
            ),
        })
        .collect()
}
