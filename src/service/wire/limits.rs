//! The service's caps on one request, checked before anything is allocated
//! or validated: a snapshot over one is RESOURCE_EXHAUSTED, naming the
//! snapshot field to change and the cap.
//!
//! The caps protect the server, not the world's consistency (that is the
//! scenario's validation): so they run on the snapshot's numbers as sent,
//! with the scenario file's defaults for the fields left unset.

use super::snapshot_error::SnapshotError;
use crate::service::proto;
use crate::world::{grid_cells, DEFAULT_MAX_MEMORY_MIB};

/// Caps on what one request may ask for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Limits {
    /// Most grid cells (nx·ny over the area's bounding box).
    pub max_cells: u64,
    /// Most sensors in one snapshot.
    pub max_sensors: usize,
    /// Most tracks in one snapshot.
    pub max_tracks: usize,
    /// Most lines in the line space, N_θ·N_ρ (the default is 360·1024).
    pub max_lines: u64,
    /// Largest memory budget a snapshot may give itself
    /// (`grid.max_memory_mib`): without it a client could lift the budget
    /// that keeps a field set within the server's memory.
    pub max_memory_mib: u64,
}

impl Default for Limits {
    fn default() -> Self {
        Limits {
            max_cells: 1 << 20,
            max_sensors: 256,
            max_tracks: 64,
            max_lines: 1 << 22,
            max_memory_mib: DEFAULT_MAX_MEMORY_MIB,
        }
    }
}

/// What the caps read of a snapshot, defaults applied.
pub(crate) struct Sizes<'a> {
    pub(crate) area: &'a proto::Polygon,
    pub(crate) cell: f32,
    pub(crate) max_memory_mib: u64,
    pub(crate) n_theta: u64,
    pub(crate) n_rho: u64,
}

/// `Err` when `value` is over `limit`, naming `field`.
pub(crate) fn over(
    field: &'static str,
    value: u64,
    limit: u64,
    asked: impl FnOnce() -> String,
    unit: &'static str,
) -> Result<(), SnapshotError> {
    if value > limit {
        return Err(SnapshotError::TooLarge {
            field,
            asked: asked(),
            limit,
            unit,
        });
    }
    Ok(())
}

/// The area's bounding box as f64 (the snapshot's f32 vertices exactly);
/// `None` if a vertex is not finite (validation names it later).
fn bounding_size(area: &proto::Polygon) -> Option<(f64, f64)> {
    if !area
        .vertices
        .iter()
        .all(|v| v.x.is_finite() && v.y.is_finite())
    {
        return None;
    }
    let (mut lo, mut hi) = ((f64::MAX, f64::MAX), (f64::MIN, f64::MIN));
    for v in &area.vertices {
        lo = (lo.0.min(v.x as f64), lo.1.min(v.y as f64));
        hi = (hi.0.max(v.x as f64), hi.1.max(v.y as f64));
    }
    Some((hi.0 - lo.0, hi.1 - lo.1))
}

/// The caps on sensors, tracks, lines, memory budget and cells, in that order.
pub(crate) fn check_caps(
    s: &proto::WorldSnapshot,
    sizes: &Sizes<'_>,
    limits: &Limits,
) -> Result<(), SnapshotError> {
    let (sensors, tracks) = (s.sensors.len() as u64, s.tracks.len() as u64);
    let max_sensors = limits.max_sensors as u64;
    over(
        "sensors",
        sensors,
        max_sensors,
        || format!("{sensors} sensors"),
        "sensors",
    )?;
    let max_tracks = limits.max_tracks as u64;
    over(
        "tracks",
        tracks,
        max_tracks,
        || format!("{tracks} tracks"),
        "tracks",
    )?;
    let lines = sizes.n_theta * sizes.n_rho;
    over(
        "coverage.n_theta x coverage.n_rho",
        lines,
        limits.max_lines,
        || format!("{} x {} = {lines} lines", sizes.n_theta, sizes.n_rho),
        "lines",
    )?;
    let mib = sizes.max_memory_mib;
    over(
        "grid.max_memory_mib",
        mib,
        limits.max_memory_mib,
        || format!("a budget of {mib} MiB"),
        "MiB",
    )?;
    // A cell that is not a positive number has no count; validation names it.
    let cell = sizes.cell;
    let size = bounding_size(sizes.area).filter(|_| cell.is_finite() && cell > 0.0);
    if let Some((width, height)) = size {
        let (nx, ny, cells) = grid_cells(width, height, cell as f64);
        if cells.is_finite() && cells > limits.max_cells as f64 {
            return Err(SnapshotError::TooLarge {
                field: "grid.cell",
                asked: format!("a cell of {cell} m gives {nx} x {ny} = {cells} cells"),
                limit: limits.max_cells,
                unit: "cells",
            });
        }
    }
    Ok(())
}
