//! Memory budgets: how many cells a grid has and how many bytes its field
//! set and the line-space tables take, checked against
//! `grid.max_memory_mib` before anyone allocates.
//!
//! The estimates are what the backends keep at once, per element; they are
//! not measurements, and nothing here allocates. [`grid_cells`] is the one
//! cell count of a bounding box: the service's request caps use it too.

use super::error::ScenarioError;
use super::params::{CoverageParams, GridParams};
use super::validated::Scenario;
use crate::world::{SensorKind, World};

const MIB: f64 = 1024.0 * 1024.0;

/// Bytes per cell and sensor: the gain (f32) and the observation bit (u8).
const BYTES_PER_CELL_SENSOR: f64 = 5.0;
/// Bytes per cell, track and sensor: P_R (f32) and the C-target bit (u8).
const BYTES_PER_CELL_TRACK_SENSOR: f64 = 5.0;
/// Bytes per cell of the masks: one free mask per sensor kind and the target
/// mask, u8 each.
const BYTES_PER_CELL_MASKS: f64 = (SensorKind::COUNT + 1) as f64;
/// Bytes per cell of the CPU backend's per-band accumulators, which are
/// bounded by one f32 per cell.
const BYTES_PER_CELL_SCRATCH: f64 = 4.0;
/// Bytes per line of the depth table (u16), kept once.
const BYTES_PER_LINE_DEPTH: f64 = 2.0;
/// Bytes per line and sensor of the prefix tables (f32): the GPU backend
/// keeps every sensor's at once.
const BYTES_PER_LINE_SENSOR: f64 = 4.0;
/// Cell indices are u32 on the device, hence a hard cap below 2³¹ cells
/// whatever the budget.
const MAX_CELLS: f64 = (1u64 << 31) as f64;

/// Columns, rows and cells (nx, ny, nx·ny) of a grid of square cells of
/// side `cell` over a bounding box `width` × `height` (all in m): at least
/// one of each, a partial cell counting whole.
pub(crate) fn grid_cells(width: f64, height: f64, cell: f64) -> (f64, f64, f64) {
    let nx = (width / cell).ceil().max(1.0);
    let ny = (height / cell).ceil().max(1.0);
    (nx, ny, nx * ny)
}

impl Scenario {
    /// Estimated bytes of the line-space tables: depths (u16) and each
    /// sensor's prefix table (f32), which the GPU backend keeps all at once.
    pub fn line_memory_bytes(n_theta: u32, n_rho: u32, n_sensors: usize) -> f64 {
        n_theta as f64
            * (n_rho as f64 + 1.0)
            * (BYTES_PER_LINE_DEPTH + BYTES_PER_LINE_SENSOR * n_sensors as f64)
    }

    /// Estimated bytes of one full field set on this scenario's grid.
    pub fn field_memory_bytes(cells: f64, n_sensors: usize, n_tracks: usize) -> f64 {
        let (n, t) = (n_sensors as f64, n_tracks as f64);
        cells
            * (BYTES_PER_CELL_SENSOR * n
                + BYTES_PER_CELL_TRACK_SENSOR * n * t
                + BYTES_PER_CELL_MASKS
                + BYTES_PER_CELL_SCRATCH)
    }
}

/// Refuses a grid whose field set would exceed the budget (or the cell
/// cap). `cell` is the file's own value: f32 rounding would misstate the size.
pub(super) fn check_grid_budget(
    world: &World,
    grid: &GridParams,
    cell: f64,
) -> Result<(), ScenarioError> {
    let (min, max) = world.area.bounds();
    let size = (max - min).as_dvec2();
    let (nx, ny, cells) = grid_cells(size.x, size.y, cell);
    let needed = Scenario::field_memory_bytes(cells, world.sensors.len(), world.tracks.len());
    let needed_mib = needed / MIB;
    if needed_mib > grid.max_memory_mib as f64 || cells >= MAX_CELLS {
        return Err(ScenarioError::GridTooLarge {
            cell,
            nx,
            ny,
            cells,
            needed_mib: needed_mib.ceil(),
            limit_mib: grid.max_memory_mib,
        });
    }
    Ok(())
}

/// Refuses a line space whose tables would exceed the budget.
pub(super) fn check_line_budget(
    coverage: &CoverageParams,
    n_sensors: usize,
    grid: &GridParams,
) -> Result<(), ScenarioError> {
    let needed = Scenario::line_memory_bytes(coverage.n_theta, coverage.n_rho, n_sensors);
    let needed_mib = needed / MIB;
    if needed_mib > grid.max_memory_mib as f64 {
        return Err(ScenarioError::LineSpaceTooLarge {
            n_theta: coverage.n_theta,
            n_rho: coverage.n_rho,
            needed_mib: needed_mib.ceil(),
            limit_mib: grid.max_memory_mib,
        });
    }
    Ok(())
}
