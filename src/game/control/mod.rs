//! Control of a game from outside, one decision interval at a time: the
//! actions a client may give a sensor ([`Action`]), their checks
//! ([`ControlError`]), what a sensor observes ([`observation`]) and what it
//! is rewarded ([`reward`]).
//!
//! This module holds the plain data and the rules; the game applies them
//! (`run/control.rs`: `Game::take_control`, `Game::set_actions`,
//! `Game::advance`), where the loop's sensor-decision phase would
//! otherwise ask the planner. It is not a second game: a game nobody takes
//! control of never reads any of it, and [`Action::Auto`] is the loop's
//! own decision.

pub mod observation;
pub mod reward;

use glam::Vec2;

/// What a controlled sensor does during the next interval.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub enum Action {
    /// The paper's planner decides, as in `sim`.
    #[default]
    Auto,
    /// Holds where it is.
    Stay,
    /// Full speed in one of eight directions, each step held where the
    /// game's motion holds a sensor (the next point not free for its kind).
    Move(Direction),
    /// An A* route over its kind's free cells to the cell containing this
    /// point (world frame, m), planned once at the start of the interval.
    Goto(Vec2),
}

/// How many `dt` steps a decision interval of `interval` seconds plays:
/// `None` unless it is a positive whole multiple of `dt` (within 1e-6 of
/// one, so 0.1-s steps add up to a 1-s interval).
pub fn decision_steps(interval: f64, dt: f64) -> Option<u64> {
    let ratio = interval / dt;
    (interval.is_finite()
        && interval > 0.0
        && (ratio - ratio.round()).abs() <= 1e-6
        && ratio.round() >= 1.0)
        .then(|| ratio.round() as u64)
}

/// The eight directions of [`Action::Move`], counter-clockwise from +x.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Direction {
    /// +x.
    East,
    /// +x +y.
    NorthEast,
    /// +y.
    North,
    /// −x +y.
    NorthWest,
    /// −x.
    West,
    /// −x −y.
    SouthWest,
    /// −y.
    South,
    /// +x −y.
    SouthEast,
}

impl Direction {
    /// All eight, in the order of their proto values (1 to 8).
    pub const ALL: [Direction; 8] = [
        Direction::East,
        Direction::NorthEast,
        Direction::North,
        Direction::NorthWest,
        Direction::West,
        Direction::SouthWest,
        Direction::South,
        Direction::SouthEast,
    ];

    /// The unit vector of the direction.
    pub fn unit(self) -> Vec2 {
        let i = Direction::ALL
            .iter()
            .position(|&d| d == self)
            .expect("listed");
        let angle = i as f32 * std::f32::consts::FRAC_PI_4;
        // Exact axes: cos(π/2) in f32 is not 0.
        match i {
            0 => Vec2::X,
            2 => Vec2::Y,
            4 => -Vec2::X,
            6 => -Vec2::Y,
            _ => Vec2::new(angle.cos(), angle.sin()),
        }
    }
}

/// Why a set of actions was refused; the game is left as it was. `index`
/// is the action's place in the list given.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ControlError {
    /// A sensor to control that the game does not have.
    #[error("controlled[{index}]: no sensor {sensor} (the game has {sensors})")]
    UnknownControlled {
        /// Place in the list.
        index: usize,
        /// The id given.
        sensor: usize,
        /// Sensors in the game.
        sensors: usize,
    },
    /// A sensor listed twice among those to control.
    #[error("controlled[{index}]: sensor {sensor} is listed twice")]
    ControlledTwice {
        /// Place in the list (the second mention).
        index: usize,
        /// The id given.
        sensor: usize,
    },
    /// No sensor with that id.
    #[error("actions[{index}].sensor: no sensor {sensor} (the game has {sensors})")]
    UnknownSensor {
        /// Place in the list.
        index: usize,
        /// The id given.
        sensor: usize,
        /// Sensors in the game.
        sensors: usize,
    },
    /// A sensor the client did not take control of.
    #[error("actions[{index}].sensor: sensor {sensor} is not controlled by the client")]
    NotControlled {
        /// Place in the list.
        index: usize,
        /// The id given.
        sensor: usize,
    },
    /// A second action for one sensor.
    #[error("actions[{index}].sensor: a second action for sensor {sensor}")]
    Duplicate {
        /// Place in the list.
        index: usize,
        /// The id given.
        sensor: usize,
    },
    /// A controlled sensor without an action.
    #[error("actions: no action for controlled sensor {sensor}")]
    Missing {
        /// The sensor.
        sensor: usize,
    },
    /// A GOTO coordinate that is NaN or infinite.
    #[error("actions[{index}].goto.{axis}: {value} is not finite")]
    NotFinite {
        /// Place in the list.
        index: usize,
        /// `"x"` or `"y"`.
        axis: &'static str,
        /// The value given.
        value: f32,
    },
    /// A GOTO point outside the sensor's free cells.
    #[error("actions[{index}].goto: ({x}, {y}) is not on a free cell of sensor {sensor}'s kind")]
    NotFree {
        /// Place in the list.
        index: usize,
        /// The sensor.
        sensor: usize,
        /// The point given.
        x: f32,
        /// The point given.
        y: f32,
    },
}

/// Checks the sensors a client asks to control in a game of `sensors`
/// sensors: each exists and is listed once. The one check, made where a
/// request arrives and by [`Game::take_control`](crate::game::Game::take_control).
pub fn check_controlled(controlled: &[usize], sensors: usize) -> Result<(), ControlError> {
    let mut seen = vec![false; sensors];
    for (index, &sensor) in controlled.iter().enumerate() {
        if sensor >= sensors {
            return Err(ControlError::UnknownControlled {
                index,
                sensor,
                sensors,
            });
        }
        if std::mem::replace(&mut seen[sensor], true) {
            return Err(ControlError::ControlledTwice { index, sensor });
        }
    }
    Ok(())
}

impl ControlError {
    /// What is wrong, without the field's name (the message adds it).
    pub fn problem(&self) -> String {
        let text = self.to_string();
        let prefix = format!("{}: ", self.field());
        text.strip_prefix(&prefix)
            .map(str::to_string)
            .unwrap_or(text)
    }

    /// The field at fault, as a client wrote it (`actions[2].goto.x`).
    pub fn field(&self) -> String {
        match self {
            ControlError::UnknownControlled { index, .. }
            | ControlError::ControlledTwice { index, .. } => format!("controlled[{index}]"),
            ControlError::UnknownSensor { index, .. }
            | ControlError::NotControlled { index, .. }
            | ControlError::Duplicate { index, .. } => format!("actions[{index}].sensor"),
            ControlError::Missing { .. } => "actions".to_string(),
            ControlError::NotFinite { index, axis, .. } => format!("actions[{index}].goto.{axis}"),
            ControlError::NotFree { index, .. } => format!("actions[{index}].goto"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn directions_are_unit_and_counter_clockwise() {
        for (i, d) in Direction::ALL.iter().enumerate() {
            let u = d.unit();
            assert!((u.length() - 1.0).abs() < 1e-6, "{d:?}");
            let angle = u.y.atan2(u.x).rem_euclid(std::f32::consts::TAU);
            assert!((angle - i as f32 * std::f32::consts::FRAC_PI_4).abs() < 1e-5);
        }
    }
}
