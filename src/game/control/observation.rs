//! What a controlled game shows a sensor: its own state, a W × W window of
//! cells around it in five channels, and the team's scalars. Computed from
//! the game's state on request (`Game::observe`); nothing here is kept
//! between calls, and nothing here decides anything in the game.
//!
//! The window is centred on the sensor's cell (for even W the extra
//! column and row lie on the −x, −y side), laid out `[channel][row][col]`
//! with row 0 the lowest y, like the fields. Cells outside the grid read 0
//! in every channel. The field channels are those of the last map refresh
//! (0 before the first step, which refreshes).

use crate::fields::FieldSet;
use crate::game::sensor::SensorMode;
use crate::grid::CellGrid;
use crate::world::SensorKind;
use glam::Vec2;

/// The window's channels, in order.
pub const CHANNELS: [&str; 5] = ["free", "gain", "p_r", "others", "detections"];

/// The largest window side accepted: 255² × 5 floats is 1.3 MB per sensor.
pub const MAX_WINDOW: usize = 255;

/// How observations are made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservationOptions {
    /// W, the window's side in cells (1 to [`MAX_WINDOW`]).
    pub window: usize,
}

impl Default for ObservationOptions {
    fn default() -> Self {
        ObservationOptions { window: 11 }
    }
}

/// One sensor's observation.
#[derive(Debug, Clone, PartialEq)]
pub struct SensorObservation {
    /// The sensor's id.
    pub sensor: usize,
    /// Its kind.
    pub kind: SensorKind,
    /// Its mode.
    pub mode: SensorMode,
    /// Where it is, m.
    pub position: Vec2,
    /// Sensing radius, m.
    pub radius: f32,
    /// Maximum speed, m/s.
    pub speed: f32,
    /// W × W × [`CHANNELS`] values, `[channel][row][col]`: `free` 1 where a
    /// sensor of its kind may be; `gain` its gain G_j (0 where not free);
    /// `p_r` the best P_R for it over the tracks of the last map refresh;
    /// `others` 1 where the cell centre is inside another sensor's disc;
    /// `detections` how many of the team's delivered detections lie in the
    /// cell.
    pub window: Vec<f32>,
}

/// What the whole team observes at one time.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamObservation {
    /// Game time, s.
    pub time: f64,
    /// P_S^k at the last map refresh (0 before the first).
    pub p_track_k: f64,
    /// Area coverage at the last map refresh (0 before the first).
    pub area_coverage: f64,
    /// One per sensor asked for, in the order asked.
    pub sensors: Vec<SensorObservation>,
}

/// What the windows are cut from.
pub(crate) struct Scene<'a> {
    pub(crate) grid: &'a CellGrid,
    pub(crate) fields: Option<&'a FieldSet>,
    /// Every sensor's disc (centre, radius), by id.
    pub(crate) discs: &'a [(Vec2, f32)],
    /// Delivered detections per cell.
    pub(crate) detections: Vec<f32>,
}

impl<'a> Scene<'a> {
    pub(crate) fn new(
        grid: &'a CellGrid,
        fields: Option<&'a FieldSet>,
        discs: &'a [(Vec2, f32)],
        detections: impl Iterator<Item = Vec2>,
    ) -> Scene<'a> {
        let mut counts = vec![0.0f32; grid.shape.len()];
        for p in detections {
            if let Some(c) = grid.shape.cell_at(p) {
                counts[c] += 1.0;
            }
        }
        // A field set of another grid (it cannot happen in one game, but a
        // misfit would index out of bounds) is left out, not read.
        let fields = fields.filter(|f| f.cells() == grid.shape.len());
        Scene {
            grid,
            fields,
            discs,
            detections: counts,
        }
    }

    /// Sensor j's window of side `w`.
    pub(crate) fn window(&self, j: usize, kind: SensorKind, w: usize) -> Vec<f32> {
        let shape = &self.grid.shape;
        let plane = w * w;
        let mut out = vec![0.0f32; plane * CHANNELS.len()];
        let (centre, _) = self.discs[j];
        let ix0 = ((centre.x - shape.origin.x) / shape.cell).floor() as i64 - (w / 2) as i64;
        let iy0 = ((centre.y - shape.origin.y) / shape.cell).floor() as i64 - (w / 2) as i64;
        let free = self.grid.free_mask(kind);
        for row in 0..w {
            for col in 0..w {
                let (ix, iy) = (ix0 + col as i64, iy0 + row as i64);
                if ix < 0 || iy < 0 || ix >= shape.nx as i64 || iy >= shape.ny as i64 {
                    continue;
                }
                let cell = iy as usize * shape.nx + ix as usize;
                let at = row * w + col;
                out[at] = free[cell] as f32;
                if let Some(f) = self.fields {
                    let gain = f.gain_of(j)[cell];
                    out[plane + at] = if gain.is_finite() { gain } else { 0.0 };
                    let best = (0..f.n_tracks)
                        .map(|t| f.p_r_of(t, j)[cell])
                        .filter(|v| v.is_finite())
                        .fold(0.0f32, f32::max);
                    out[2 * plane + at] = best;
                }
                let p = shape.centre_of(cell);
                let others = self
                    .discs
                    .iter()
                    .enumerate()
                    .any(|(i, &(c, r))| i != j && c.distance(p) <= r);
                out[3 * plane + at] = others as u8 as f32;
                out[4 * plane + at] = self.detections[cell];
            }
        }
        out
    }
}
