//! The phases of one step that the loop in `mod.rs` applies: each part's
//! result applied and told to the sinks as events — target switches, the
//! map refresh, sensor motion, detections, deliveries, captures and
//! deployments — and the one way to put a question to the planner (`ask`).

use super::{Game, GameError};
use crate::fields::FieldSet;
use crate::game::capture::captures;
use crate::game::events::Event;
use crate::game::sensor::Task;
use crate::game::target::TargetMode;
use crate::game::trace::{AgentState, Record};
use crate::game::trace_fields::Snapshot;
use crate::plan::{PlanError, Planner, Situation};
use crate::tracking::{Association, Observation};
use crate::world::IdleMotion;
use glam::Vec2;
use std::collections::BTreeSet;

impl Game<'_> {
    pub(super) fn record_target_switch(
        &mut self,
        id: u64,
        from: TargetMode,
        to: TargetMode,
        position: Vec2,
    ) -> Result<(), GameError> {
        self.mode_record("target", id, from.into(), to.into())?;
        match to {
            TargetMode::Active if from == TargetMode::Entering => self.record(Record::Enter {
                t: self.t,
                target: id,
                position: position.to_array(),
            }),
            TargetMode::Escaped => {
                self.record(Record::Escape {
                    t: self.t,
                    target: id,
                })?;
                // Only a team that knows ids can tell its target left.
                if self.team.sensing().knows_ids() {
                    self.deployments.release(&mut self.team, id);
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    pub(super) fn record_state(&mut self) -> Result<(), GameError> {
        let sensors = (self.team.sensors().iter().enumerate())
            .map(|(id, s)| AgentState {
                id: id as u64,
                position: s.position().to_array(),
                mode: s.mode(),
            })
            .collect();
        let targets = self
            .targets
            .iter()
            .filter(|t| t.is_moving())
            .map(|t| AgentState {
                id: t.id,
                position: t.run.state.position.to_array(),
                mode: t.run.mode,
            })
            .collect();
        self.record(Record::State {
            t: self.t,
            sensors,
            targets,
        })
    }

    /// A mode switch of `agent` `id`, its modes by their snake-case names.
    fn mode_record(
        &mut self,
        agent: &'static str,
        id: u64,
        from: &'static str,
        to: &'static str,
    ) -> Result<(), GameError> {
        self.record(Record::Mode {
            t: self.t,
            agent,
            id,
            from,
            to,
        })
    }

    // ---- asking the planner --------------------------------------------------

    /// Puts `question` to the planner, about the situation now.
    pub(super) fn ask<T>(
        &mut self,
        question: impl FnOnce(&mut dyn Planner, &Situation<'_>) -> Result<T, PlanError>,
    ) -> Result<T, GameError> {
        let (world, stamp) = (self.team.snapshot(self.scenario), self.team.stamp());
        let situation = Situation {
            scenario: self.scenario,
            grid: &self.grid,
            world: &world,
            time: self.t,
            stamp: Some(&stamp),
        };
        Ok(question(self.planner.as_mut(), &situation)?)
    }

    /// A map refresh: the fields for the current positions and knowledge
    /// (cached by the planner), sampled and recorded.
    pub(super) fn refresh_map(&mut self) -> Result<(), GameError> {
        let (t, packed) = (self.t, self.trace_fields && self.sinks.traces());
        let (p, a, fields) = self.ask(|planner, s| {
            planner.fields(s).map(|f: &FieldSet| {
                (
                    f.p_track_k,
                    f.area_coverage,
                    packed.then(|| Snapshot::of(f)),
                )
            })
        })?;
        self.record(Record::Coverage {
            t,
            p_track_k: p,
            area_coverage: a,
        })?;
        if let Some(snapshot) = fields {
            if self.last_fields.as_ref() != Some(&snapshot) {
                self.record(Record::Fields(snapshot.record(t)))?;
                self.last_fields = Some(snapshot);
            }
        }
        Ok(())
    }

    /// The paper's mobile sensing at a map refresh (`idle = "climb"`): every
    /// idle sensor on AUTO is given its move, each within what it can travel
    /// at its idle speed before the next refresh.
    pub(super) fn climb(&mut self) -> Result<(), GameError> {
        let game = &self.scenario.game;
        if game.idle != IdleMotion::Climb {
            return Ok(());
        }
        let horizon = game.map_refresh as f32 * game.idle_speed;
        let steered = |j: usize| self.control.as_ref().is_some_and(|c| c.steers(j));
        let idle: Vec<usize> = (0..self.team.len())
            .filter(|&j| self.team.sensor(j).task() == Task::Idle && !steered(j))
            .collect();
        let reach: Vec<f32> = idle
            .iter()
            .map(|&j| self.team.sensor(j).speed() * horizon)
            .collect();
        let moves = self.ask(|planner, s| planner.idle_moves(s, &idle, &reach))?;
        // A climber with no move stays: what is left of its last route ends.
        for &j in &idle {
            self.team.set_route(j, []);
        }
        for m in moves {
            self.team.set_route(m.sensor, m.path.points);
        }
        Ok(())
    }

    // ---- sensors ---------------------------------------------------------------

    /// Motion: every sensor's control, then the one-step look-ahead, then
    /// the move and its mode records.
    pub(super) fn move_sensors(&mut self, dt: f64) -> Result<(), GameError> {
        let mut controls: Vec<Vec2> = Vec::with_capacity(self.team.len());
        for j in 0..self.team.len() {
            let u = self.control(j, dt)?;
            controls.push(u);
        }
        let avoid = self.team.look_ahead(
            &controls,
            dt,
            self.scenario.game.min_separation,
            &self.scenario.world,
        );
        for (j, from, to) in self.team.advance(&controls, &avoid, dt) {
            self.mode_record("sensor", j as u64, from.into(), to.into())?;
        }
        Ok(())
    }

    /// The control u of sensor j: a route to its next goal when it has
    /// none, terminal homing, then full speed along the route.
    fn control(&mut self, j: usize, dt: f64) -> Result<Vec2, GameError> {
        if let Some(u) = self.outside_control(j, dt)? {
            return Ok(u);
        }
        let game = &self.scenario.game;
        let (idle, idle_speed) = (game.idle, game.idle_speed);
        if self.team.sensor(j).route().is_empty() {
            let goal = self.team.next_goal(j, idle, &self.grid, &mut self.rng);
            if let Some(goal) = goal {
                if let Some(route) = self.ask(|planner, s| planner.route(s, j, goal))? {
                    self.team.set_route(j, route);
                }
            }
        }
        // Homing first: a homing pursuer held by another sensor detours
        // round it too (its route is the measured target).
        let sigma_z = self.scenario.noise.detection;
        self.team.home_in(j, &self.targets, sigma_z, &mut self.rng);
        self.team
            .detour_if_held(j, &self.grid, self.scenario.game.min_separation);
        let fraction = if self.team.sensor(j).task() == Task::Idle {
            idle_speed
        } else {
            1.0
        };
        Ok(self.team.velocity(j, fraction, dt, &self.scenario.world))
    }

    /// Detections this step: their records, and investigations that
    /// succeed by one.
    pub(super) fn detect(&mut self) -> Result<(), GameError> {
        let sightings = self
            .team
            .detect(self.scenario, &self.targets, self.t, &mut self.rng);
        let k = self.scenario.coverage.k;
        let knows_ids = self.team.sensing().knows_ids();
        for s in sightings {
            let Some(target) = s.target else {
                self.record(Record::FalseAlarm {
                    t: self.t,
                    sensor: s.sensor,
                    position: s.position.to_array(),
                })?;
                continue;
            };
            // SPEC §6: an investigation succeeds when the investigating
            // sensor itself makes the k-th distinct detection in time (tasks
            // past their timeout were ended before this). Without ids, that
            // is known only on delivery (`deliver`).
            if knows_ids
                && self.deployments.investigator(target) == Some(s.sensor)
                && Observation::is_kth(s.detectors, k)
            {
                self.emit(Event::InvestigationSucceeded)?;
            }
            self.record(Record::Detection {
                t: self.t,
                sensor: s.sensor,
                target,
                position: s.position.to_array(),
                distinct: s.detectors,
                observation: Observation::of(s.detectors, k),
            })?;
        }
        Ok(())
    }

    /// Captures this step: the target's books, the records, and the end of
    /// every task on it.
    pub(super) fn capture(&mut self) -> Result<(), GameError> {
        let made = captures(self.scenario, &self.targets, &self.team, &self.deployments);
        for c in made {
            let target = &mut self.targets[c.index];
            target.captured_by = Some(c.sensor);
            let (id, time_to_capture) = (target.id, self.t - target.run.state.entry_time);
            self.record(Record::Capture {
                t: self.t,
                sensor: c.sensor,
                target: id,
                time_to_capture,
                by_pursuer: c.by_pursuer,
            })?;
            if let Some(track) = c.track {
                self.deployments.release(&mut self.team, track);
            }
        }
        Ok(())
    }

    /// Communication: detections delivered and filed into tracks, their
    /// records with imperfect sensors, and (without ids) investigations that
    /// succeed by a delivery. Returns the tracks that changed.
    pub(super) fn deliver(&mut self) -> Result<BTreeSet<u64>, GameError> {
        let (changed, deliveries) = self.team.communicate(self.scenario);
        if self.team.sensing().is_perfect() {
            return Ok(changed);
        }
        let k = self.scenario.coverage.k;
        for d in deliveries {
            let track = d.filed.track();
            let sensors = self.team.track(track).map_or(0, |t| t.distinct_sensors());
            if !self.team.sensing().knows_ids()
                && self.deployments.investigator(track) == Some(d.sensor)
                && Observation::is_kth(sensors, k)
            {
                self.emit(Event::InvestigationSucceeded)?;
            }
            self.record(Record::Associate {
                t: self.t,
                sensor: d.sensor,
                detected_at: d.detected_at,
                track,
                started: matches!(d.filed, Association::Started(_)),
                source: d.source,
            })?;
        }
        Ok(changed)
    }

    /// Deploys a sensor for `target` if its track now needs a task nobody
    /// holds: the planner chooses, the deployments book it.
    pub(super) fn deploy(&mut self, target: u64) -> Result<(), GameError> {
        let k = self.scenario.coverage.k;
        let Some(busy) = self
            .deployments
            .request(&self.team, &self.targets, target, k)
        else {
            return Ok(());
        };
        let Some(a) = self.ask(|planner, s| planner.deploy(s, target, &busy))? else {
            return Ok(());
        };
        let record = self
            .deployments
            .book(&mut self.team, self.scenario, target, &a, self.t);
        self.record(record)
    }
}
