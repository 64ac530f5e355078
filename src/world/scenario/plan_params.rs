//! The planning sections of a scenario: `[reward]`, `[pursuit]` and
//! `[investigation]` (SPEC §6). All optional, with documented defaults.

use super::error::ScenarioError;
use super::validate::{finite, positive};
use serde::Deserialize;

/// Weights of R = w_R·P_R + w_S·ΔP_S^k − w_d·d (SPEC §6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// w_R: weight of the detection probability P_R.
    pub w_r: f32,
    /// w_S: weight of the track-coverage change ΔP_S^k.
    pub w_s: f32,
    /// w_d: cost per unit distance while detecting and investigating.
    pub w_d: f32,
    /// w_d during pursuit (larger: pursuit is about time).
    pub w_d_pursuit: f32,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            w_r: 1.0,
            w_s: 1.0,
            w_d: 0.05,
            w_d_pursuit: 0.5,
        }
    }
}

/// How a pursuer chases a fully-observed target.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PursuitStrategy {
    /// The paper's policy: to the last detection, then to where the LSQ line
    /// leaves S.
    #[default]
    Paper,
    /// Head for the earliest point on the predicted straight track the pursuer
    /// can reach before the target.
    Intercept,
}

/// Which targets a UGV captures when it comes within the capture radius.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CaptureRule {
    /// Any target, pursued or not (Figure 3, lines 22–26): the default.
    #[default]
    Any,
    /// Only a target the team has already seen with k distinct detections
    /// (the false-alarm guard of §II).
    Observed,
}

/// Pursuit parameters (`[pursuit]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PursuitParams {
    /// Strategy; the paper's by default.
    pub strategy: PursuitStrategy,
    /// A UGV within this distance of a target captures it, m.
    pub capture_radius: f32,
    /// Which targets may be captured.
    pub capture: CaptureRule,
}

/// Investigation parameters (`[investigation]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InvestigationParams {
    /// Give up sweeping a C-target after this long without the k-th detection (s).
    pub sweep_timeout: f32,
    /// Spacing of the sweep's legs along the cone's bisector, as a multiple
    /// of the sensor radius.
    pub sweep_spacing: f32,
}

/// All planning parameters: the `[reward]`, `[pursuit]` and
/// `[investigation]` sections, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanParams {
    /// Reward weights (`[reward]`).
    pub reward: RewardWeights,
    /// How pursuers chase and capture (`[pursuit]`).
    pub pursuit: PursuitParams,
    /// How investigations sweep a C-target (`[investigation]`).
    pub investigation: InvestigationParams,
}

impl Default for PlanParams {
    fn default() -> Self {
        PlanParams {
            reward: RewardWeights::default(),
            pursuit: PursuitParams {
                strategy: PursuitStrategy::Paper,
                capture_radius: 2.0,
                capture: CaptureRule::Any,
            },
            investigation: InvestigationParams {
                sweep_timeout: 60.0,
                sweep_spacing: 1.0,
            },
        }
    }
}

/// `[reward]` as written; a key left out (`None`) takes its default.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct RewardFile {
    pub(crate) w_r: Option<f64>,
    pub(crate) w_s: Option<f64>,
    pub(crate) w_d: Option<f64>,
    pub(crate) w_d_pursuit: Option<f64>,
}

/// `[pursuit]` as written; a key left out (`None`) takes its default.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct PursuitFile {
    pub(crate) strategy: Option<PursuitStrategy>,
    pub(crate) capture_radius: Option<f64>,
    pub(crate) capture: Option<CaptureRule>,
}

/// `[investigation]` as written; a key left out (`None`) takes its default.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct InvestigationFile {
    pub(crate) sweep_timeout: Option<f64>,
    pub(crate) sweep_spacing: Option<f64>,
}

/// The largest reward weight: edge costs are sums of weights times lengths
/// in f32, and beyond this a long path's cost could overflow to infinity.
pub const MAX_WEIGHT: f64 = 1e6;

fn non_negative(field: &str, value: Option<f64>, default: f32) -> Result<f32, ScenarioError> {
    let Some(v) = value else { return Ok(default) };
    let v = finite(field, v)?;
    if !(0.0..=MAX_WEIGHT).contains(&v) {
        return Err(ScenarioError::OutOfRange {
            field: field.into(),
            value: v,
            expected: "a weight in [0, 1e6]",
        });
    }
    Ok(v as f32)
}

pub(super) fn validate(
    reward: &RewardFile,
    pursuit: &PursuitFile,
    investigation: &InvestigationFile,
) -> Result<PlanParams, ScenarioError> {
    let d = PlanParams::default();
    let optional_positive = |field: &str, v: Option<f64>, default: f32| match v {
        Some(v) => positive(field, v),
        None => Ok(default),
    };
    let weights = RewardWeights {
        w_r: non_negative("reward.w_r", reward.w_r, d.reward.w_r)?,
        w_s: non_negative("reward.w_s", reward.w_s, d.reward.w_s)?,
        // Positive, at most 1e6 and a normal f32: w_d·distance is the A*
        // heuristic.
        w_d: optional_positive("reward.w_d", reward.w_d, d.reward.w_d)?,
        w_d_pursuit: optional_positive(
            "reward.w_d_pursuit",
            reward.w_d_pursuit,
            d.reward.w_d_pursuit,
        )?,
    };
    Ok(PlanParams {
        reward: weights,
        pursuit: PursuitParams {
            strategy: pursuit.strategy.unwrap_or_default(),
            capture_radius: optional_positive(
                "pursuit.capture_radius",
                pursuit.capture_radius,
                d.pursuit.capture_radius,
            )?,
            capture: pursuit.capture.unwrap_or_default(),
        },
        investigation: InvestigationParams {
            sweep_timeout: optional_positive(
                "investigation.sweep_timeout",
                investigation.sweep_timeout,
                d.investigation.sweep_timeout,
            )?,
            sweep_spacing: optional_positive(
                "investigation.sweep_spacing",
                investigation.sweep_spacing,
                d.investigation.sweep_spacing,
            )?,
        },
    })
}
