//! Everything one call uploads: a [`FieldProblem`] packed into the `layout`
//! mirrors, on the host. Not the device buffers (`resources.rs`, which also
//! decides what changed since the last call) nor the struct layouts
//! (`layout.rs`).

use super::layout::{mask, LineRaw, ParamsRaw, RadiusRaw, SensorRaw, TrackRaw};
use crate::fields::FieldProblem;

/// The distinct sensor radii of a problem, in the CPU backend's order
/// (ascending by `total_cmp`), and each sensor's index into them.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Radii {
    pub values: Vec<f32>,
    /// Per sensor, the index of its radius in `values`.
    pub of_sensor: Vec<u32>,
}

impl Radii {
    /// The radii of `problem`'s sensors.
    pub fn of(problem: &FieldProblem) -> Radii {
        let mut values: Vec<f32> = problem.sensors.iter().map(|s| s.radius).collect();
        values.sort_by(f32::total_cmp);
        values.dedup();
        let of_sensor = (problem.sensors.iter())
            .map(|s| values.partition_point(|&r| r.total_cmp(&s.radius).is_lt()) as u32)
            .collect();
        Radii { values, of_sensor }
    }
}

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
    /// The distinct radii with their apex half-widths.
    pub radii: Vec<RadiusRaw>,
    /// Hypothesis offsets s_i across the apex, `[radius][i]`.
    pub offsets: Vec<f32>,
}

impl Inputs {
    /// Packs `problem`, whose distinct radii are `radii`.
    pub fn pack(problem: &FieldProblem, radii: &Radii) -> Inputs {
        let lines = &problem.lines;
        let shapes: Vec<_> = (radii.values.iter())
            .map(|&r| problem.cone_shape(r))
            .collect();
        Inputs {
            params: ParamsRaw::from_problem(problem, radii.values.len() as u32),
            lines: (0..lines.n_theta as usize)
                .map(|a| LineRaw::from_angle(lines, a))
                .collect(),
            weights: lines.weights.clone().unwrap_or_default(),
            sensors: problem.sensors.iter().map(SensorRaw::from_disc).collect(),
            masks: mask::pack(problem),
            tracks: problem.tracks.iter().map(TrackRaw::from_cone).collect(),
            directions: directions(problem),
            radii: shapes.iter().map(RadiusRaw::from_shape).collect(),
            // ConeShape::hypothesis's s values, so P_R agrees bit for bit and
            // the device divides nothing.
            offsets: (shapes.iter())
                .flat_map(|shape| (0..shape.n_offsets).map(|i| shape.hypothesis(i, 0).0))
                .collect(),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::grid::CellGrid;
    use crate::world::{Scenario, SensorKind};

    fn problem() -> FieldProblem {
        let scenario = Scenario::from_toml_str(
            r#"
            [area]
            polygon = [[0.0, 0.0], [40.0, 0.0], [40.0, 40.0], [0.0, 40.0]]
            [[obstacles]]
            polygon = [[10.0, 10.0], [20.0, 10.0], [20.0, 20.0], [10.0, 20.0]]
            [grid]
            cell = 2.0
            [coverage]
            k = 1
            n_theta = 8
            n_rho = 16
            [[sensors]]
            kind = "uav"
            position = [30.0, 30.0]
            radius = 5.0
            speed = 3.0
            "#,
            "inputs test",
        )
        .unwrap();
        FieldProblem::new(&scenario, &CellGrid::new(&scenario))
    }

    #[test]
    fn mask_words_carry_each_kinds_free_bit_and_the_flags() {
        let problem = problem();
        let masks = Inputs::pack(&problem, &Radii::of(&problem)).masks;
        assert_eq!(masks.len(), problem.shape.len());
        for (i, word) in masks.iter().enumerate() {
            for kind in SensorKind::ALL {
                let k = kind.index();
                assert_eq!((word >> k) & 1, (problem.free[k][i] != 0) as u32);
            }
            assert_eq!(word & mask::INSIDE != 0, problem.inside[i] != 0);
            assert_eq!(word & mask::TARGET != 0, problem.target_free[i] != 0);
        }
        // The obstacle frees some cells for UAVs only, so the kinds differ.
        assert!(masks
            .iter()
            .any(|w| w & 3 == mask::free(SensorKind::Uav.index())));
    }
}
