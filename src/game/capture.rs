//! Captures, Figure 3 lines 22–26: a sensor of a kind that captures, within
//! the capture radius of a target, removes it — pursued or not (`[pursuit]
//! capture = "any"`), or only once the team knows it from k distinct sensors
//! (`"observed"`). The capture is the target's own pursuer's when it is
//! within reach, otherwise the lowest id's within reach.
//!
//! This decides who captures; the loop books it (modes, tasks, records).

use super::deploy::Deployments;
use super::targets::TargetAgent;
use super::team::{SensorAgent, Team};
use crate::world::{CaptureRule, Observation, Scenario};

/// One capture this step.
pub(super) struct Capture {
    /// Index of the target in the game's list.
    pub(super) index: usize,
    /// The capturing sensor.
    pub(super) sensor: usize,
    /// Whether it was the target's own pursuer.
    pub(super) by_pursuer: bool,
}

/// The captures the current positions make.
pub(super) fn captures(
    scenario: &Scenario,
    targets: &[TargetAgent],
    team: &Team,
    deployments: &Deployments,
) -> Vec<Capture> {
    let radius = scenario.plan.pursuit.capture_radius;
    let rule = scenario.plan.pursuit.capture;
    let k = scenario.coverage.k;
    let mut out = Vec::new();
    for (index, target) in targets.iter().enumerate() {
        if !target.is_moving() || target.captured_by.is_some() {
            continue;
        }
        let (id, p) = (target.id, target.run.state.position);
        if rule == CaptureRule::Observed
            && team
                .known
                .get(&id)
                .is_none_or(|track| track.observation(k) < Observation::Full)
        {
            continue;
        }
        let can_capture = |s: &SensorAgent| {
            s.automaton.kind.can_capture() && s.run.state.position.distance(p) <= radius
        };
        let pursuer = deployments
            .pursuer(id)
            .filter(|&j| can_capture(&team.agents[j]));
        let capturer = pursuer.or_else(|| team.agents.iter().position(can_capture));
        if let Some(sensor) = capturer {
            out.push(Capture {
                index,
                sensor,
                by_pursuer: pursuer.is_some(),
            });
        }
    }
    out
}
