//! The game under outside control (see [`crate::game::control`]): which
//! sensors a client controls, the actions it gave them, and the events of
//! the interval being played. A game nobody took control of has no such
//! state (`Game::control` is `None`), and its loop is the one `sim` runs.

use super::{Game, GameError};
use crate::game::control::observation::{
    ObservationOptions, Scene, SensorObservation, TeamObservation,
};
use crate::game::control::reward::RewardWeights;
use crate::game::control::{check_controlled, Action, ControlError};
use crate::game::sensor::Task;
use crate::game::Record;
use glam::Vec2;

/// The state of outside control.
pub(super) struct Controlled {
    /// `Some` for the sensors the client controls.
    actions: Vec<Option<Action>>,
    /// GOTOs whose route is still to plan (at the interval's first step).
    pending_goto: Vec<bool>,
    /// Whether the client's action also overrides a deployment.
    full_control: bool,
    /// Per sensor, the task whose route a MOVE or GOTO (under
    /// `full_control`) replaced, and where that route was going: the route
    /// is planned again from wherever the sensor is when AUTO returns.
    /// (`None` inside: it had no route left.)
    resume: Vec<Option<(Task, Option<Vec2>)>>,
}

impl Controlled {
    /// Whether the client steers sensor j with an action other than AUTO.
    pub(super) fn steers(&self, j: usize) -> bool {
        matches!(self.actions[j], Some(a) if !matches!(a, Action::Auto))
    }
}

/// What an interval played: its events in order, and the metres each
/// sensor moved.
#[derive(Debug, Clone, PartialEq)]
pub struct Interval {
    /// Detections, deployments, captures and escapes, as the trace writes them.
    pub events: Vec<Record>,
    /// Metres moved per sensor during the interval.
    pub moved: Vec<f64>,
    /// Steps of `dt` played.
    pub steps: u64,
}

/// One decision interval as a client plays it ([`Game::play`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Played {
    /// The observations of the controlled sensors after it.
    pub observation: TeamObservation,
    /// Each controlled sensor's reward for it, in the order given.
    pub rewards: Vec<f64>,
    /// What happened in it.
    pub interval: Interval,
}

/// Why [`Game::play`] failed: a refused action (the game is as it was) or
/// the game's loop.
#[derive(Debug, thiserror::Error)]
pub enum PlayError {
    /// An action was refused; nothing was played.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The loop failed.
    #[error(transparent)]
    Game(#[from] GameError),
}

impl Game<'_> {
    /// One decision interval, as the GameService plays a Step: the actions
    /// set (all checked first), `steps` steps of `dt` played, each of the
    /// `controlled` sensors' reward by `weights`, and their observations.
    pub fn play(
        &mut self,
        actions: &[(usize, Action)],
        steps: u64,
        controlled: &[usize],
        weights: &RewardWeights,
        options: &ObservationOptions,
    ) -> Result<Played, PlayError> {
        self.set_actions(actions)?;
        let interval = self.advance(steps)?;
        let all = weights.rewards(&interval.events, &interval.moved, self.scenario.coverage.k);
        Ok(Played {
            observation: self.observe(controlled, options),
            rewards: controlled.iter().map(|&j| all[j]).collect(),
            interval,
        })
    }

    /// Hands `controlled` sensors to the caller, each on [`Action::Auto`]
    /// until [`Game::set_actions`]. With `full_control` an action also
    /// overrides a sensor's investigation or pursuit; without, a deployed
    /// sensor follows its task and its action applies again once idle.
    pub fn take_control(
        &mut self,
        controlled: &[usize],
        full_control: bool,
    ) -> Result<(), ControlError> {
        let n = self.team.len();
        check_controlled(controlled, n)?;
        let mut actions = vec![None; n];
        for &sensor in controlled {
            actions[sensor] = Some(Action::Auto);
        }
        self.control = Some(Controlled {
            actions,
            pending_goto: vec![false; n],
            full_control,
            resume: vec![None; n],
        });
        self.sinks.keep_intervals();
        Ok(())
    }

    /// Sets the actions of the next interval: one per controlled sensor.
    /// Every action is checked before any applies, so a refused set leaves
    /// the game as it was.
    pub fn set_actions(&mut self, given: &[(usize, Action)]) -> Result<(), ControlError> {
        let n = self.team.len();
        let Some(control) = &self.control else {
            return match given.first() {
                Some(&(sensor, _)) => Err(ControlError::NotControlled { index: 0, sensor }),
                None => Ok(()),
            };
        };
        let mut seen = vec![false; n];
        for (index, &(sensor, action)) in given.iter().enumerate() {
            if sensor >= n {
                return Err(ControlError::UnknownSensor {
                    index,
                    sensor,
                    sensors: n,
                });
            }
            if control.actions[sensor].is_none() {
                return Err(ControlError::NotControlled { index, sensor });
            }
            if std::mem::replace(&mut seen[sensor], true) {
                return Err(ControlError::Duplicate { index, sensor });
            }
            if let Action::Goto(p) = action {
                for (axis, value) in [("x", p.x), ("y", p.y)] {
                    if !value.is_finite() {
                        return Err(ControlError::NotFinite { index, axis, value });
                    }
                }
                let kind = self.team.sensor(sensor).kind();
                let cell = self.grid.shape.cell_at(p);
                if !cell.is_some_and(|c| self.grid.is_free(kind, c)) {
                    return Err(ControlError::NotFree {
                        index,
                        sensor,
                        x: p.x,
                        y: p.y,
                    });
                }
            }
        }
        if let Some(sensor) = (0..n).find(|&j| control.actions[j].is_some() && !seen[j]) {
            return Err(ControlError::Missing { sensor });
        }
        let control = self.control.as_mut().expect("checked above");
        for &(sensor, action) in given {
            let before = control.actions[sensor].replace(action);
            // A route of another action is not this one's.
            if before != Some(action) && self.team.sensor(sensor).task() == Task::Idle {
                self.team.set_route(sensor, []);
            }
            control.pending_goto[sensor] = matches!(action, Action::Goto(_));
        }
        Ok(())
    }

    /// Whether the game has reached its duration (the end `run` stops at).
    pub fn is_over(&self) -> bool {
        self.t + 1e-9 >= self.scenario.game.duration
    }

    /// Plays up to `steps` steps of `dt` (fewer when the duration comes
    /// first) — the loop's own [`Game::step`] — and returns what happened.
    pub fn advance(&mut self, steps: u64) -> Result<Interval, GameError> {
        let before = self.team.odometers();
        self.sinks.take_interval();
        let mut played = 0;
        while played < steps && !self.is_over() {
            self.step()?;
            played += 1;
        }
        let moved = (self.team.odometers().iter().zip(&before))
            .map(|(a, b)| a - b)
            .collect();
        let events = self.sinks.take_interval();
        Ok(Interval {
            events,
            moved,
            steps: played,
        })
    }

    /// The observations of `sensors` now.
    pub fn observe(&self, sensors: &[usize], options: &ObservationOptions) -> TeamObservation {
        let discs: Vec<(Vec2, f32)> = (self.team.sensors().iter())
            .map(|s| (s.position(), s.radius()))
            .collect();
        let detections = (self.team.tracks()).flat_map(|t| t.detections.iter().map(|d| d.position));
        // Per track of the latest fields, whether it was partial then: the
        // `p_r` channel reads those only.
        let partial: Vec<bool> = self
            .planner
            .latest_problem()
            .map(|p| p.tracks.iter().map(|t| t.partial).collect())
            .unwrap_or_default();
        let scene = Scene::new(
            &self.grid,
            self.planner.latest_fields(),
            &partial,
            &discs,
            detections,
        );
        let (p_track_k, area_coverage) = self.sinks.summary().last_coverage().unwrap_or((0.0, 0.0));
        let sensors = sensors
            .iter()
            .map(|&j| {
                let s = self.team.sensor(j);
                SensorObservation {
                    sensor: j,
                    kind: s.kind(),
                    mode: s.mode(),
                    position: s.position(),
                    radius: s.radius(),
                    speed: s.speed(),
                    window: scene.window(j, s.kind(), options.window),
                }
            })
            .collect();
        TeamObservation {
            time: self.t,
            p_track_k,
            area_coverage,
            sensors,
        }
    }

    /// The control of sensor j under an action other than AUTO, or `None`
    /// where the loop decides (no outside control, AUTO, or a deployment
    /// keeping control).
    pub(super) fn outside_control(&mut self, j: usize, dt: f64) -> Result<Option<Vec2>, GameError> {
        let Some(control) = &mut self.control else {
            return Ok(None);
        };
        let task = self.team.sensor(j).task();
        let action = match control.actions[j] {
            None | Some(Action::Auto) => {
                // Back on AUTO with the task a MOVE or GOTO interrupted:
                // its route again, from here.
                if let Some((_, Some(goal))) = control.resume[j].take().filter(|&(t, _)| t == task)
                {
                    let route = self.ask(|planner, s| planner.route(s, j, goal))?;
                    self.team.set_route(j, route.unwrap_or_default());
                }
                return Ok(None);
            }
            Some(_) if task != Task::Idle && !control.full_control => return Ok(None),
            Some(action) => action,
        };
        let interrupts = matches!(action, Action::Move(_) | Action::Goto(_)) && task != Task::Idle;
        if interrupts && control.resume[j].is_none_or(|(t, _)| t != task) {
            // Only the first interruption's: later ones see the MOVE's own route.
            control.resume[j] = Some((task, self.team.sensor(j).route().back().copied()));
        }
        let pending = std::mem::take(&mut control.pending_goto[j]);
        match action {
            Action::Auto => unreachable!("decided above"),
            Action::Stay => return Ok(Some(Vec2::ZERO)),
            Action::Move(direction) => {
                let s = self.team.sensor(j);
                let step = s.position() + direction.unit() * (s.speed() * dt as f32);
                self.team.set_route(j, [step]);
            }
            Action::Goto(goal) if pending => {
                let route = self.ask(|planner, s| planner.route(s, j, goal))?;
                self.team.set_route(j, route.unwrap_or_default());
            }
            Action::Goto(_) => {}
        }
        // The game's own motion rule: full speed along the route, held
        // where the next point is not free for the sensor's kind.
        Ok(Some(self.team.velocity(j, 1.0, dt, &self.scenario.world)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fields::cpu::CpuBackend;
    use crate::game::control::Direction;
    use crate::world::Scenario;

    #[test]
    fn auto_after_a_move_under_full_control_plans_the_tasks_route_again() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/scenarios/figure2.toml");
        let scenario = Scenario::load(std::path::Path::new(path)).unwrap();
        let mut backend = CpuBackend::new();
        let mut game = Game::new(&scenario, &mut backend, 1, None).unwrap();
        let all: Vec<usize> = (0..scenario.world.sensors.len()).collect();
        game.take_control(&all, true).unwrap();
        let auto: Vec<(usize, Action)> = all.iter().map(|&j| (j, Action::Auto)).collect();
        // Until a sensor is sent to pursue (a pursuit's path leads to its
        // first waypoint, which is not among its goals: a lost route skips it).
        let j = loop {
            assert!(!game.is_over(), "no pursuit in the episode");
            game.set_actions(&auto).unwrap();
            game.advance(1).unwrap();
            let sent = (0..all.len()).find(|&j| {
                matches!(game.team.sensor(j).task(), Task::Pursue { .. })
                    && game.team.sensor(j).route().len() > 1
            });
            if let Some(j) = sent {
                break j;
            }
        };
        let task = game.team.sensor(j).task();
        let end = *game.team.sensor(j).route().back().unwrap();
        let mut moving = auto.clone();
        moving[j].1 = Action::Move(Direction::ALL[0]);
        game.set_actions(&moving).unwrap();
        game.advance(3).unwrap();
        assert_ne!(
            game.team.sensor(j).route().back(),
            Some(&end),
            "MOVE replaced the route"
        );
        assert_eq!(
            game.team.sensor(j).task(),
            task,
            "the task outlived the MOVE"
        );
        game.set_actions(&auto).unwrap();
        game.advance(1).unwrap();
        let route = &game.team.sensor(j).route();
        assert_eq!(
            route.back(),
            Some(&end),
            "AUTO goes on to where the task's route went"
        );
    }
}
