//! The target automaton (SPEC §2): entry, piecewise-straight stochastic
//! motion within the half-plane of its entry heading, one-step obstacle
//! look-ahead, capture and escape.
//!
//! Modes Entering → Active ⇄ AvoidingObstacles → Captured | Escaped. The game
//! draws every random number (turns, noise, the avoiding heading) and passes
//! them in as the step's [`TargetInput`], so the automaton itself is
//! deterministic.

use crate::hybrid::HybridAutomaton;
use glam::Vec2;
use serde::Serialize;

/// Target modes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum TargetMode {
    /// Before its entry time.
    Entering,
    /// Moving straight between heading changes.
    Active,
    /// The next step would enter an obstacle: steering around it.
    AvoidingObstacles,
    /// Caught by a UGV (absorbing).
    Captured,
    /// Left the area (absorbing).
    Escaped,
}

/// Continuous state of a target.
#[derive(Debug, Clone, PartialEq)]
pub struct TargetState {
    /// Position.
    pub position: Vec2,
    /// Velocity; always v·v₀ > 0.
    pub velocity: Vec2,
    /// Unit entry heading v₀.
    pub heading0: Vec2,
    /// Entry time.
    pub entry_time: f64,
    /// Time of the next heading change.
    pub next_turn: f64,
}

/// What the game decided for a target this step.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TargetInput {
    /// Current time.
    pub t: f64,
    /// The current velocity would enter an obstacle within this step.
    pub blocked_ahead: bool,
    /// A free velocity to steer to when blocked (`None`: hold position).
    pub steer: Option<Vec2>,
    /// A heading change due now: the new velocity and the next change time.
    pub turn: Option<(Vec2, f64)>,
    /// A UGV within capture radius (its id).
    pub captured_by: Option<usize>,
    /// The position is outside S.
    pub outside: bool,
    /// Process noise on position and velocity for this step.
    pub noise: (Vec2, Vec2),
    /// Whether the noisy position would be inside an obstacle (then the
    /// position noise is dropped for this step).
    pub noise_blocked: bool,
}

/// The target automaton (stateless: everything lives in the state and input).
#[derive(Debug, Clone, Copy, Default)]
pub struct TargetAutomaton;

use TargetMode::*;

const EDGES: [(TargetMode, TargetMode); 7] = [
    (Entering, Active),
    (Active, Captured),
    (Active, Escaped),
    (Active, AvoidingObstacles),
    (AvoidingObstacles, Captured),
    (AvoidingObstacles, Escaped),
    (AvoidingObstacles, Active),
];

impl HybridAutomaton for TargetAutomaton {
    type Mode = TargetMode;
    type State = TargetState;
    type Input = TargetInput;

    fn edges(&self) -> &[(TargetMode, TargetMode)] {
        &EDGES
    }

    fn guard(&self, from: TargetMode, to: TargetMode, s: &TargetState, i: &TargetInput) -> bool {
        match (from, to) {
            (Entering, Active) => i.t >= s.entry_time,
            (_, Captured) => i.captured_by.is_some(),
            (_, Escaped) => i.outside,
            (Active, AvoidingObstacles) => i.blocked_ahead,
            (AvoidingObstacles, Active) => !i.blocked_ahead,
            _ => false,
        }
    }

    fn flow(&self, mode: TargetMode, s: &mut TargetState, i: &TargetInput, dt: f64) {
        if !matches!(mode, Active | AvoidingObstacles) {
            return;
        }
        if let Some((v, next)) = i.turn {
            s.velocity = v;
            s.next_turn = next;
        }
        if i.blocked_ahead {
            match i.steer {
                Some(v) => s.velocity = v,
                None => return, // boxed in: wait for a step
            }
        }
        // Velocity noise may never turn the target back across its entry line.
        let noisy = s.velocity + i.noise.1;
        if noisy.dot(s.heading0) > 0.0 {
            s.velocity = noisy;
        }
        let step = s.velocity * dt as f32;
        s.position += if i.noise_blocked {
            step
        } else {
            step + i.noise.0
        };
    }

    fn domain(&self, mode: TargetMode, s: &TargetState) -> bool {
        !matches!(mode, Active | AvoidingObstacles) || s.velocity.dot(s.heading0) > 0.0
    }
}
