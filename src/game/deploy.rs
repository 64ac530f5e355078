//! The game's side of planning: the world as the team knows it, map
//! refreshes, routes and deployments, each asked of the game's
//! [`Planner`](crate::plan::Planner) and then booked onto the sensors
//! (tasks, routes, timeouts, trace records).
//!
//! Nothing here searches or evaluates a field: that is the planner's job.

use super::run::{Game, GameError};
use super::sensor::Task;
use super::target::TargetMode;
use super::trace::Record;
use crate::fields::ctarget::TrackCone;
use crate::fields::FieldSet;
use crate::plan::task::TaskKind;
use crate::plan::{PlanError, Planner, Situation, Stamp};
use crate::world::World;
use glam::Vec2;

impl Game<'_> {
    pub(super) fn known_cones(&self) -> Vec<TrackCone> {
        let k = self.scenario.coverage.k;
        self.known
            .values()
            .filter_map(|t| TrackCone::from_track(t, k))
            .collect()
    }

    /// The world as the team knows it now.
    fn snapshot(&self) -> World {
        let mut world = self.scenario.world.clone();
        for (s, agent) in world.sensors.iter_mut().zip(&self.sensors) {
            s.position = agent.run.state.position;
        }
        world.tracks = self
            .known
            .values()
            .filter(|t| t.line().is_some())
            .cloned()
            .collect();
        world
    }

    /// What the current knowledge is: sensor positions and knowledge version.
    fn stamp(&self) -> Stamp {
        (
            self.sensors
                .iter()
                .map(|s| s.run.state.position.to_array().map(f32::to_bits))
                .collect(),
            self.knowledge_version,
        )
    }

    /// The fields for the current positions and knowledge (cached by the planner).
    pub(super) fn fresh_fields(&mut self) -> Result<&FieldSet, GameError> {
        self.ask(|planner, s| planner.fields(s).map(|_| ()))?;
        Ok(self.planner.latest_fields().expect("just computed"))
    }

    /// Puts `question` to the planner, about the situation now.
    fn ask<T>(
        &mut self,
        question: impl FnOnce(&mut dyn Planner, &Situation<'_>) -> Result<T, PlanError>,
    ) -> Result<T, GameError> {
        let (world, stamp) = (self.snapshot(), self.stamp());
        let situation = Situation {
            scenario: self.scenario,
            grid: &self.grid,
            world: &world,
            time: self.t,
            stamp: Some(&stamp),
        };
        Ok(question(self.planner.as_mut(), &situation)?)
    }

    /// Routes sensor j to the free cell nearest `goal` (shortest path).
    pub(super) fn route_to(&mut self, j: usize, goal: Vec2) -> Result<(), GameError> {
        if let Some(route) = self.ask(|planner, s| planner.route(s, j, goal))? {
            self.sensors[j].route = route.into_iter().collect();
        }
        Ok(())
    }

    /// Deploys a sensor for `target` if its track now needs investigation
    /// or pursuit and nobody is on it yet.
    pub(super) fn deploy(&mut self, target: u64) -> Result<(), GameError> {
        let active = self.targets.iter().any(|t| {
            t.id == target
                && matches!(
                    t.run.mode,
                    TargetMode::Active | TargetMode::AvoidingObstacles
                )
                && t.captured_by.is_none()
        });
        let Some(track) = self.known.get(&target) else {
            return Ok(());
        };
        if !active || track.line().is_none() {
            return Ok(());
        }
        let k = self.scenario.coverage.k;
        let needed = TaskKind::needed(track.observation(k), k);
        let pursued = self.pursuer.contains_key(&target);
        let wants_pursuit = needed == Some(TaskKind::Pursue) && !pursued;
        let wants_investigation = needed == Some(TaskKind::Investigate)
            && !self.investigator.contains_key(&target)
            && !pursued;
        if !wants_pursuit && !wants_investigation {
            return Ok(());
        }
        let busy: Vec<bool> = if wants_pursuit {
            self.sensors
                .iter()
                .map(|s| matches!(s.task, Task::Pursue { .. }))
                .collect()
        } else {
            // A sensor holding an undelivered detection of this target
            // detected it too, even if the team does not know yet: it may not
            // investigate it.
            self.sensors
                .iter()
                .map(|s| s.task != Task::Idle || s.outbox.iter().any(|(t, _)| *t == target))
                .collect()
        };
        let Some(a) = self.ask(|planner, s| planner.deploy(s, target, &busy))? else {
            return Ok(());
        };
        let now = self.t;
        let j = a.sensor;
        match a.kind {
            TaskKind::Pursue => {
                // The investigation is over (its success, if it was one, was
                // counted at the k-th detection).
                if let Some(inv) = self.investigator.remove(&target) {
                    self.set_idle(inv);
                }
                self.set_idle(j);
                self.investigator.retain(|_, s| *s != j);
                let s = &mut self.sensors[j];
                s.task = Task::Pursue { target };
                s.task_until = now + self.scenario.game.pursuit_timeout;
                s.route = a.path.iter().copied().collect();
                // The path leads to the first waypoint.
                s.goals = a.waypoints.iter().skip(1).copied().collect();
                self.pursuer.insert(target, j);
                self.summary.pursuits += 1;
            }
            TaskKind::Investigate => {
                let sweep_timeout = self.scenario.plan.investigation.sweep_timeout;
                let s = &mut self.sensors[j];
                s.task = Task::Investigate { target };
                s.task_until = now + (a.length / s.speed) as f64 + sweep_timeout as f64;
                s.route = a.path.iter().copied().collect();
                s.goals = a.waypoints.iter().copied().collect();
                self.investigator.insert(target, j);
                self.summary.investigations += 1;
            }
        }
        self.emit(&Record::Deploy {
            t: now,
            task: a.kind.name(),
            sensor: j,
            target,
            reward: a.reward,
            candidates: a.candidates,
            waypoints: a.waypoints.iter().map(|p| p.to_array()).collect(),
            until: self.sensors[j].task_until,
        })
    }
}
