//! The CPU backend: the reference evaluation of every field, parallel with rayon.
//!
//! Steps: line depths (one difference array per θ), P_S^k, then per sensor the
//! excluded-depth tables of SPEC §4 (base_j and the prefix sums of E_j over ρ),
//! then the gain windows over cells, P_R per (track, distinct radius), and area
//! coverage. It is the backend every other one is tested against. It keeps
//! the P_R planes of its last evaluation for the next (see `track.rs`).

mod coverage;
mod track;
mod window;

use super::cancel::Cancel;
use super::{FieldBackend, FieldError, FieldProblem, FieldSet};

/// Rayon-parallel reference backend. Building one is free; it keeps the
/// last evaluation's P_R planes, which changes no result, only the time.
#[derive(Default)]
pub struct CpuBackend {
    cones: track::ConeCache,
}

impl CpuBackend {
    /// A new CPU backend (uses rayon's global pool).
    pub fn new() -> Self {
        CpuBackend::default()
    }
}

impl std::fmt::Debug for CpuBackend {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("CpuBackend").finish_non_exhaustive()
    }
}

impl FieldBackend for CpuBackend {
    fn name(&self) -> &str {
        "cpu"
    }

    fn compute_cancellable(
        &mut self,
        problem: &FieldProblem,
        cancel: &Cancel,
    ) -> Result<FieldSet, FieldError> {
        problem.check()?;
        cancel.check()?;
        let depth = coverage::line_depths(problem);
        let p_track_k = coverage::p_track_k(problem, &depth);
        cancel.check()?;
        // The gain fields are nearly all the work: they poll `cancel` per row band.
        let gain = coverage::gain_fields(problem, &depth, p_track_k, cancel);
        cancel.check()?;
        let area_coverage = coverage::area_coverage(problem);
        let tracks = track::track_fields(problem, cancel, &mut self.cones);
        cancel.check()?;
        Ok(FieldSet {
            nx: problem.shape.nx,
            ny: problem.shape.ny,
            n_sensors: problem.sensors.len(),
            n_tracks: problem.tracks.len(),
            p_track_k,
            area_coverage,
            gain,
            p_r: tracks.p_r,
            ctarget: tracks.ctarget,
            observation: tracks.observation,
        })
    }
}
