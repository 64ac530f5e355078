//! Deployments in the game: which sensor investigates or pursues which
//! target. A track asks for a task when [`TaskKind::needed`] says so and
//! nobody is on it yet; the planner's [`Assignment`] is then booked onto the
//! sensor (task, route, waypoints, timeout), and tasks end on timeout,
//! capture or escape.
//!
//! Nothing here searches or evaluates a field: that is the planner's job.

use super::sensor::Task;
use super::targets::TargetAgent;
use super::team::Team;
use super::trace::Record;
use crate::plan::task::{Assignment, TaskKind};
use crate::world::Scenario;
use std::collections::BTreeMap;

/// Who is on which track (a track's id is its target's when ids are
/// known).
#[derive(Default)]
pub(super) struct Deployments {
    investigator: BTreeMap<u64, usize>,
    pursuer: BTreeMap<u64, usize>,
}

impl Deployments {
    /// The sensor investigating `target`, if any.
    pub(super) fn investigator(&self, target: u64) -> Option<usize> {
        self.investigator.get(&target).copied()
    }

    /// The sensor pursuing `target`, if any.
    pub(super) fn pursuer(&self, target: u64) -> Option<usize> {
        self.pursuer.get(&target).copied()
    }

    /// Ends the tasks whose target has left the game or whose time ran out.
    /// Without ids the team cannot see a target leave: only time ends them.
    pub(super) fn expire(&mut self, team: &mut Team, targets: &[TargetAgent], now: f64) {
        let knows_ids = team.sensing().knows_ids();
        for j in 0..team.len() {
            let target = match team.sensor(j).task() {
                Task::Idle => continue,
                Task::Investigate { target } | Task::Pursue { target } => target,
            };
            let gone = knows_ids && targets.iter().any(|t| t.id == target && t.is_gone());
            if gone || now > team.sensor(j).task_until() {
                team.set_idle(j);
                self.investigator.retain(|_, s| *s != j);
                self.pursuer.retain(|_, s| *s != j);
            }
        }
    }

    /// Ends every task on `target` (it was captured or escaped). Without
    /// ids only a capture by its pursuer releases a track, and the team then
    /// takes its target for caught.
    pub(super) fn release(&mut self, team: &mut Team, target: u64) {
        if !team.sensing().knows_ids() {
            team.close_track(target);
        }
        for j in [
            self.investigator.remove(&target),
            self.pursuer.remove(&target),
        ]
        .into_iter()
        .flatten()
        {
            team.set_idle(j);
        }
    }

    /// Whether `target` needs a deployment now: its track needs a task
    /// ([`TaskKind::needed`]) that nobody holds yet, and it is still in play.
    /// Returns the sensors that may not take the task.
    pub(super) fn request(
        &self,
        team: &Team,
        targets: &[TargetAgent],
        target: u64,
        k: u32,
    ) -> Option<Vec<bool>> {
        let knows_ids = team.sensing().knows_ids();
        let in_play = if knows_ids {
            targets
                .iter()
                .any(|t| t.id == target && t.is_moving() && t.captured_by.is_none())
        } else {
            !team.sensing().is_closed(target)
        };
        let track = team.track(target)?;
        if !in_play || track.line().is_none() {
            return None;
        }
        let pursued = self.pursuer.contains_key(&target);
        match TaskKind::needed(track.observation(k), k)? {
            TaskKind::Pursue if !pursued => Some(
                (team.sensors().iter())
                    .map(|s| s.pursued().is_some())
                    .collect(),
            ),
            TaskKind::Investigate if !pursued && !self.investigator.contains_key(&target) => {
                // A sensor holding an undelivered detection of this target
                // detected it too, even if the team does not know yet: it
                // may not investigate it. (Without ids nobody can tell.)
                Some(
                    (team.sensors().iter())
                        .map(|s| {
                            s.task() != Task::Idle || (knows_ids && s.holds_detection_of(target))
                        })
                        .collect(),
                )
            }
            _ => None,
        }
    }

    /// Books `a` onto its sensor at time `now` and returns the trace record.
    pub(super) fn book(
        &mut self,
        team: &mut Team,
        scenario: &Scenario,
        target: u64,
        a: &Assignment,
        now: f64,
    ) -> Record {
        let j = a.sensor;
        match a.kind {
            TaskKind::Pursue => {
                // The investigation is over (its success, if it was one, was
                // counted at the k-th detection).
                if let Some(inv) = self.investigator.remove(&target) {
                    team.set_idle(inv);
                }
                team.set_idle(j);
                self.investigator.retain(|_, s| *s != j);
                // The path leads to the first waypoint.
                team.assign(
                    j,
                    Task::Pursue { target },
                    now + scenario.game.pursuit_timeout,
                    a.path.iter().copied(),
                    a.waypoints.iter().skip(1).copied(),
                );
                self.pursuer.insert(target, j);
            }
            TaskKind::Investigate => {
                let sweep_timeout = scenario.plan.investigation.sweep_timeout;
                let travel = (a.length / team.sensor(j).speed()) as f64;
                team.assign(
                    j,
                    Task::Investigate { target },
                    now + travel + sweep_timeout as f64,
                    a.path.iter().copied(),
                    a.waypoints.iter().copied(),
                );
                self.investigator.insert(target, j);
            }
        }
        Record::Deploy {
            t: now,
            task: a.kind.name(),
            sensor: j,
            target,
            reward: a.reward,
            candidates: a.candidates,
            waypoints: a.waypoints.iter().map(|p| p.to_array()).collect(),
            until: team.sensor(j).task_until(),
        }
    }
}
