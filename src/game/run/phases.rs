//! The phases of one step that the loop in `mod.rs` applies: each part's
//! result booked and recorded — target switches, the map refresh, sensor
//! motion, detections, deliveries, captures and deployments — and the one
//! way to put a question to the planner (`ask`).

use super::{Game, GameError};
use crate::fields::FieldSet;
use crate::game::capture::captures;
use crate::game::target::TargetMode;
use crate::game::trace::{AgentState, Record};
use crate::game::trace_fields::Snapshot;
use crate::plan::task::TaskKind;
use crate::plan::{PlanError, Planner, Situation};
use crate::tracking::{Association, Observation};
use crate::world::SensorStrategy;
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
        self.mode_record("target", id, from, to)?;
        match to {
            TargetMode::Active if from == TargetMode::Entering => {
                self.summary.targets_entered += 1;
                self.emit(&Record::Enter {
                    t: self.t,
                    target: id,
                    position: position.to_array(),
                })
            }
            TargetMode::Escaped => {
                self.summary.targets_escaped += 1;
                self.emit(&Record::Escape {
                    t: self.t,
                    target: id,
                })?;
                // Only a team that knows ids can tell its target left.
                if self.team.sensing.knows_ids() {
                    self.deployments.release(&mut self.team, id);
                }
                Ok(())
            }
            _ => Ok(()),
        }
    }

    pub(super) fn record_state(&mut self) -> Result<(), GameError> {
        let sensors = self
            .team
            .agents
            .iter()
            .enumerate()
            .map(|(id, s)| AgentState {
                id: id as u64,
                position: s.run.state.position.to_array(),
                mode: s.run.mode,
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
        self.emit(&Record::State {
            t: self.t,
            sensors,
            targets,
        })
    }

    fn mode_record(
        &mut self,
        agent: &'static str,
        id: u64,
        from: impl std::fmt::Debug,
        to: impl std::fmt::Debug,
    ) -> Result<(), GameError> {
        let name = |m: String| snake(&m);
        self.emit(&Record::Mode {
            t: self.t,
            agent,
            id,
            from: name(format!("{from:?}")),
            to: name(format!("{to:?}")),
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
        let (t, packed) = (self.t, self.trace_fields && self.trace.is_some());
        let (p, a, fields) = self.ask(|planner, s| {
            planner.fields(s).map(|f: &FieldSet| {
                (
                    f.p_track_k,
                    f.area_coverage,
                    packed.then(|| Snapshot::of(f)),
                )
            })
        })?;
        self.coverage_samples.push((p, a));
        self.emit(&Record::Coverage {
            t,
            p_track_k: p,
            area_coverage: a,
        })?;
        if let Some(snapshot) = fields {
            if self.last_fields.as_ref() != Some(&snapshot) {
                self.emit(&Record::Fields(snapshot.record(t)))?;
                self.last_fields = Some(snapshot);
            }
        }
        Ok(())
    }

    // ---- sensors ---------------------------------------------------------------

    /// Motion: every sensor's control, then the one-step look-ahead, then
    /// the move and its mode records.
    pub(super) fn move_sensors(&mut self, dt: f64) -> Result<(), GameError> {
        let mut controls: Vec<Vec2> = Vec::with_capacity(self.team.agents.len());
        for j in 0..self.team.agents.len() {
            let u = self.control(j, dt)?;
            controls.push(u);
        }
        let conflict = self
            .team
            .conflicts(&controls, dt, self.scenario.game.min_separation);
        for (j, from, to) in self.team.advance(&controls, &conflict, dt) {
            self.mode_record("sensor", j as u64, from, to)?;
        }
        Ok(())
    }

    /// The control u of sensor j: a route to its next goal when it has
    /// none, terminal homing, then full speed along the route.
    fn control(&mut self, j: usize, dt: f64) -> Result<Vec2, GameError> {
        if let Some(u) = self.outside_control(j, dt)? {
            return Ok(u);
        }
        let strategy = self.scenario.game.strategy;
        if strategy == SensorStrategy::Static {
            return Ok(Vec2::ZERO);
        }
        if self.team.agents[j].route.is_empty() {
            let goal = self.team.next_goal(j, strategy, &self.grid, &mut self.rng);
            if let Some(goal) = goal {
                if let Some(route) = self.ask(|planner, s| planner.route(s, j, goal))? {
                    self.team.agents[j].route = route.into_iter().collect();
                }
            }
        }
        self.team.home_in(j, &self.targets);
        Ok(self.team.velocity(j, dt, &self.scenario.world))
    }

    /// Detections this step: outboxes, the summary and the records.
    pub(super) fn detect(&mut self) -> Result<(), GameError> {
        let sightings = self
            .team
            .detect(self.scenario, &self.targets, self.t, &mut self.rng);
        let k = self.scenario.coverage.k;
        let knows_ids = self.team.sensing.knows_ids();
        for s in sightings {
            let Some(target) = s.target else {
                self.emit(&Record::FalseAlarm {
                    t: self.t,
                    sensor: s.sensor,
                    position: s.position.to_array(),
                })?;
                continue;
            };
            self.summary.detections += 1;
            // SPEC §6: an investigation succeeds when the investigating
            // sensor itself makes the k-th distinct detection in time (tasks
            // past their timeout were ended before this). Without ids, that
            // is known only on delivery (`deliver`).
            if knows_ids
                && self.deployments.investigator(target) == Some(s.sensor)
                && s.distinct == k as usize
            {
                self.summary.investigations_succeeded += 1;
            }
            self.emit(&Record::Detection {
                t: self.t,
                sensor: s.sensor,
                target,
                position: s.position.to_array(),
                distinct: s.distinct,
                observation: Observation::of(s.distinct, k),
            })?;
        }
        Ok(())
    }

    /// Captures this step: the target's books, the summary, the records,
    /// and the end of every task on it.
    pub(super) fn capture(&mut self) -> Result<(), GameError> {
        let made = captures(self.scenario, &self.targets, &self.team, &self.deployments);
        for c in made {
            let target = &mut self.targets[c.index];
            target.captured_by = Some(c.sensor);
            let (id, time_to_capture) = (target.id, self.t - target.run.state.entry_time);
            self.summary.targets_captured += 1;
            if c.by_pursuer {
                self.summary.captures_by_pursuer += 1;
            }
            self.summary.capture_times.push(time_to_capture);
            self.emit(&Record::Capture {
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
        if self.team.sensing.is_perfect() {
            return Ok(changed);
        }
        let k = self.scenario.coverage.k as usize;
        for d in deliveries {
            let track = d.filed.track();
            if !self.team.sensing.knows_ids()
                && self.deployments.investigator(track) == Some(d.sensor)
                && self.team.known[&track].distinct_sensors() == k
            {
                self.summary.investigations_succeeded += 1;
            }
            self.emit(&Record::Associate {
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
        match a.kind {
            TaskKind::Pursue => self.summary.pursuits += 1,
            TaskKind::Investigate => self.summary.investigations += 1,
        }
        self.team
            .sensing
            .count_deployment(target, a.kind == TaskKind::Pursue);
        let record = self
            .deployments
            .book(&mut self.team, self.scenario, target, &a, self.t);
        self.emit(&record)
    }
}

/// `AvoidingObstacles` → `avoiding_obstacles`.
fn snake(name: &str) -> String {
    let mut out = String::new();
    for (i, c) in name.chars().enumerate() {
        if c.is_uppercase() {
            if i > 0 {
                out.push('_');
            }
            out.extend(c.to_lowercase());
        } else {
            out.push(c);
        }
    }
    out
}
