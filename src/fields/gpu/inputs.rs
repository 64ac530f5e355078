//! Everything one call uploads: a [`FieldProblem`] packed into the `layout`
//! mirrors, on the host. Not the device buffers (`resources.rs`, which also
//! decides what changed since the last call) nor the struct layouts
//! (`layout.rs`).

use super::layout::{mask, LineRaw, ParamsRaw, SensorRaw, TrackRaw};
use crate::fields::FieldProblem;

/// The packed inputs of one call, one field per input buffer.
#[derive(Debug)]
pub(super) struct Inputs {
    pub params: ParamsRaw,
    pub lines: Vec<LineRaw>,
    /// w(a, b) row-major by angle; empty for unit weights.
    pub weights: Vec<f32>,
    pub sensors: Vec<SensorRaw>,
    /// One `mask` word per cell.
    pub masks: Vec<u32>,
    pub tracks: Vec<TrackRaw>,
    /// The unit hypothesis directions (-sin δ_m, cos δ_m) in the track frame.
    pub directions: Vec<[f32; 2]>,
}

impl Inputs {
    /// Packs `problem`.
    pub fn pack(problem: &FieldProblem) -> Inputs {
        let lines = &problem.lines;
        Inputs {
            params: ParamsRaw::from_problem(problem),
            lines: (0..lines.n_theta as usize)
                .map(|a| LineRaw::from_angle(lines, a))
                .collect(),
            weights: lines.weights.clone().unwrap_or_default(),
            sensors: problem.sensors.iter().map(SensorRaw::from_disc).collect(),
            masks: mask::pack(problem),
            tracks: problem.tracks.iter().map(TrackRaw::from_cone).collect(),
            directions: directions(problem),
        }
    }
}

/// The hypothesis directions, from the same f32 values the CPU evaluates
/// (`ConeShape::p_r`), so P_R agrees bit for bit.
fn directions(problem: &FieldProblem) -> Vec<[f32; 2]> {
    let shape = problem.cone_shape(1.0);
    (0..problem.cone.n_angles)
        .map(|m| {
            let (_, delta) = shape.hypothesis(0, m);
            [-delta.sin(), delta.cos()]
        })
        .collect()
}
