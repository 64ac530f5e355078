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
    /// `p_r` the best P_R for it over the tracks partially observed at the
    /// last map refresh (the C-targets);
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
    /// Per track of `fields`, whether it is partially observed.
    pub(crate) partial: &'a [bool],
    /// Every sensor's disc (centre, radius), by id.
    pub(crate) discs: &'a [(Vec2, f32)],
    /// Delivered detections per cell.
    pub(crate) detections: Vec<f32>,
}

impl<'a> Scene<'a> {
    pub(crate) fn new(
        grid: &'a CellGrid,
        fields: Option<&'a FieldSet>,
        partial: &'a [bool],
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
            partial,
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
        // The P_R planes of j's partially observed tracks, found once.
        let planes: Vec<&[f32]> = self.fields.map_or(Vec::new(), |f| {
            (0..f.n_tracks)
                .filter(|&t| self.partial.get(t) == Some(&true))
                .map(|t| f.p_r_of(t, j))
                .collect()
        });
        let gain = self.fields.map(|f| f.gain_of(j));
        // The other discs that can hold a centre of the window: those that
        // meet its box (a cell wider, against rounding).
        let low = shape.origin + Vec2::new(ix0 as f32 - 1.0, iy0 as f32 - 1.0) * shape.cell;
        let high = low + Vec2::splat((w + 2) as f32 * shape.cell);
        let others: Vec<(Vec2, f32)> = (self.discs.iter().enumerate())
            .filter(|&(i, &(c, r))| {
                i != j
                    && c.x + r >= low.x
                    && c.x - r <= high.x
                    && c.y + r >= low.y
                    && c.y - r <= high.y
            })
            .map(|(_, &d)| d)
            .collect();
        for row in 0..w {
            for col in 0..w {
                let (ix, iy) = (ix0 + col as i64, iy0 + row as i64);
                if ix < 0 || iy < 0 || ix >= shape.nx as i64 || iy >= shape.ny as i64 {
                    continue;
                }
                let cell = iy as usize * shape.nx + ix as usize;
                let at = row * w + col;
                out[at] = free[cell] as f32;
                if let Some(gain) = gain {
                    let gain = gain[cell];
                    out[plane + at] = if gain.is_finite() { gain } else { 0.0 };
                    let best = (planes.iter())
                        .map(|p_r| p_r[cell])
                        .filter(|v| v.is_finite())
                        .fold(0.0f32, f32::max);
                    out[2 * plane + at] = best;
                }
                let p = shape.centre(ix as usize, iy as usize);
                let covered = others.iter().any(|&(c, r)| c.distance(p) <= r);
                out[3 * plane + at] = covered as u8 as f32;
                out[4 * plane + at] = self.detections[cell];
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Scenario;

    /// A field set over `grid` for one sensor and two tracks whose P_R are
    /// 0.25 and 0.75 everywhere.
    fn two_tracks(grid: &CellGrid) -> FieldSet {
        let n = grid.shape.len();
        FieldSet {
            nx: grid.shape.nx,
            ny: grid.shape.ny,
            n_sensors: 1,
            n_tracks: 2,
            p_track_k: 0.0,
            area_coverage: 0.0,
            gain: vec![1.0; n],
            p_r: [vec![0.25; n], vec![0.75; n]].concat(),
            ctarget: vec![0; 2 * n],
            observation: vec![0; n],
        }
    }

    #[test]
    fn the_p_r_channel_reads_the_partially_observed_tracks_only() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/open_field.toml");
        let scenario = Scenario::load(std::path::Path::new(path)).unwrap();
        let grid = CellGrid::new(&scenario);
        let fields = two_tracks(&grid);
        let kind = scenario.world.sensors[0].kind;
        let centre = grid
            .shape
            .centre_of(grid.shape.len() / 2 + grid.shape.nx / 2);
        let discs = [(centre, 1.0)];
        let w = 3;
        let p_r = |partial: &[bool]| {
            let scene = Scene::new(&grid, Some(&fields), partial, &discs, std::iter::empty());
            let window = scene.window(0, kind, w);
            window[2 * w * w..3 * w * w].to_vec()
        };
        // The centre cell, free in the open field.
        let at = w * w / 2;
        assert_eq!(p_r(&[true, true])[at], 0.75);
        assert_eq!(p_r(&[true, false])[at], 0.25);
        assert_eq!(p_r(&[false, true])[at], 0.75);
        // A fully observed track is no C-target: no P_R to show.
        assert_eq!(p_r(&[false, false])[at], 0.0);
        assert_eq!(p_r(&[])[at], 0.0);
    }

    #[test]
    fn the_others_channel_marks_the_centres_inside_another_disc() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/open_field.toml");
        let scenario = Scenario::load(std::path::Path::new(path)).unwrap();
        let grid = CellGrid::new(&scenario);
        let shape = &grid.shape;
        let kind = scenario.world.sensors[0].kind;
        let me = shape.centre(10, 10);
        // A disc reaching into the window from outside it, one far away,
        // one over the sensor itself.
        let discs = [
            (me, 3.0),
            (me + Vec2::new(16.0, 3.0), 7.5),
            (me + Vec2::new(60.0, 60.0), 20.0),
            (me + Vec2::new(-1.0, 0.5), 2.0),
        ];
        let w = 13;
        let scene = Scene::new(&grid, None, &[], &discs, std::iter::empty());
        let window = scene.window(0, kind, w);
        let others = &window[3 * w * w..4 * w * w];
        let mut marked = 0;
        for row in 0..w {
            for col in 0..w {
                let p = shape.centre(10 - w / 2 + col, 10 - w / 2 + row);
                let inside = discs[1..].iter().any(|&(c, r)| c.distance(p) <= r);
                assert_eq!(others[row * w + col], inside as u8 as f32, "({row}, {col})");
                marked += inside as usize;
            }
        }
        assert!(marked > 5, "{marked}");
    }
}
