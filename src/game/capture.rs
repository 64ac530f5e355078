//! Captures, Figure 3 lines 22–26: a sensor of a kind that captures, within
//! the capture radius of a target, removes it — pursued or not (`[pursuit]
//! capture = "any"`), or only once the team knows it from k distinct sensors
//! (`"observed"`). The capture is the target's own pursuer's when it is
//! within reach, otherwise the lowest id's within reach.
//!
//! Without target ids (`[sensing] association = "gated_nearest"`) the team
//! cannot tell whose pursuer a UGV is: a UGV pursuing any track is preferred,
//! its capture counts as a pursuer's and ends that pursuit, and
//! `"observed"` lets only pursuers capture (a pursuit is only ever launched
//! on a track known from k distinct sensors).
//!
//! This decides who captures; the loop books it (modes, tasks, records).

use super::deploy::Deployments;
use super::targets::TargetAgent;
use super::team::{SensorAgent, Team};
use crate::tracking::Observation;
use crate::world::{CaptureRule, Scenario};

/// One capture this step.
pub(super) struct Capture {
    /// Index of the target in the game's list.
    pub(super) index: usize,
    /// The capturing sensor.
    pub(super) sensor: usize,
    /// Whether it was the target's own pursuer (without ids: a pursuer).
    pub(super) by_pursuer: bool,
    /// The track whose tasks the capture ends: the target's own with ids,
    /// the capturing pursuer's without.
    pub(super) track: Option<u64>,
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
    if !team.sensing().knows_ids() {
        return captures_without_ids(scenario, targets, team);
    }
    let mut out = Vec::new();
    for (index, target) in targets.iter().enumerate() {
        if !target.is_moving() || target.captured_by.is_some() {
            continue;
        }
        let (id, p) = (target.id, target.run.state.position);
        if rule == CaptureRule::Observed
            && team
                .track(id)
                .is_none_or(|track| track.observation(k) < Observation::Full)
        {
            continue;
        }
        let can_capture = |s: &SensorAgent| s.can_capture(p, radius);
        let pursuer = deployments
            .pursuer(id)
            .filter(|&j| can_capture(team.sensor(j)));
        let capturer = pursuer.or_else(|| team.sensors().iter().position(can_capture));
        if let Some(sensor) = capturer {
            out.push(Capture {
                index,
                sensor,
                by_pursuer: pursuer.is_some(),
                track: Some(id),
            });
        }
    }
    out
}

/// Captures when the team has no target ids.
fn captures_without_ids(scenario: &Scenario, targets: &[TargetAgent], team: &Team) -> Vec<Capture> {
    let radius = scenario.plan.pursuit.capture_radius;
    let only_pursuers = scenario.plan.pursuit.capture == CaptureRule::Observed;
    let mut out = Vec::new();
    for (index, target) in targets.iter().enumerate() {
        if !target.is_moving() || target.captured_by.is_some() {
            continue;
        }
        let p = target.run.state.position;
        let can_capture = |s: &SensorAgent| s.can_capture(p, radius);
        let pursuer = (team.sensors().iter()).position(|s| can_capture(s) && s.pursued().is_some());
        let capturer = match pursuer {
            Some(j) => Some(j),
            None if only_pursuers => None,
            None => team.sensors().iter().position(can_capture),
        };
        if let Some(sensor) = capturer {
            out.push(Capture {
                index,
                sensor,
                by_pursuer: pursuer.is_some(),
                track: pursuer.and_then(|j| team.sensor(j).pursued()),
            });
        }
    }
    out
}
