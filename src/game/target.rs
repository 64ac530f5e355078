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
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, strum::IntoStaticStr)]
#[serde(rename_all = "snake_case")]
#[strum(serialize_all = "snake_case")]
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
    /// Position (x, y), m.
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
    /// `[targets] speed` = [v_min, v_max]: velocity noise is reflected at
    /// these bounds so the speed stays in range (`None`: unbounded).
    pub speed_range: Option<[f32; 2]>,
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
        // Velocity noise may never turn the target back across its entry
        // line (such a step keeps the velocity as it was), and never takes
        // the speed out of [v_min, v_max]: it is reflected at the bounds.
        let mut noisy = s.velocity + i.noise.1;
        if let Some(range) = i.speed_range {
            noisy = reflect_speed(noisy, s.velocity, range);
        }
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

/// `v` with its speed reflected into `[lo, hi]`, direction kept: a speed
/// that overshoots a bound by d comes back d inside it (folded again if the
/// step is wider than the range), so a random walk of the speed stays in
/// range without piling up at the bounds as clamping would. A zero `v` takes
/// the direction of `previous`.
pub fn reflect_speed(v: Vec2, previous: Vec2, [lo, hi]: [f32; 2]) -> Vec2 {
    let speed = v.length();
    if speed >= lo && speed <= hi {
        return v;
    }
    let width = hi - lo;
    let folded = if width > 0.0 {
        let m = (speed - lo).rem_euclid(2.0 * width);
        lo + if m <= width { m } else { 2.0 * width - m }
    } else {
        lo
    };
    let dir = if speed > 0.0 {
        v / speed
    } else {
        previous.normalize_or_zero()
    };
    // Rounding may leave the product a hair outside: clamp that hair.
    dir * folded.clamp(lo, hi)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reflected_speeds_stay_in_range_and_keep_their_direction() {
        let range = [0.4, 0.8];
        let d = Vec2::new(0.6, 0.8);
        let r = reflect_speed(d * 0.9, d, range);
        assert!((r.length() - 0.7).abs() < 1e-6 && (r.normalize() - d).length() < 1e-6);
        let r = reflect_speed(d * 0.3, d, range);
        assert!((r.length() - 0.5).abs() < 1e-6);
        assert_eq!(reflect_speed(d * 0.5, d, range), d * 0.5);
        // A step wider than the range folds twice: 1.5 → 0.8 − 0.7 = 0.1 → 0.7.
        let r = reflect_speed(d * 1.5, d, range);
        assert!((r.length() - 0.7).abs() < 1e-6, "{}", r.length());
        // 0 reflects at 0.4 to 0.8, along the previous direction.
        let r = reflect_speed(Vec2::ZERO, d, range);
        assert!((r - d * 0.8).length() < 1e-6, "{r}");
        assert_eq!(reflect_speed(d * 2.0, d, [0.5, 0.5]).length(), 0.5);
    }

    #[test]
    fn velocity_noise_keeps_the_speed_in_range_over_a_long_walk() {
        use rand::SeedableRng;
        use rand_distr::{Distribution, Normal};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let noise = Normal::new(0.0f32, 0.05).unwrap();
        let heading0 = Vec2::Y;
        let mut s = TargetState {
            position: Vec2::ZERO,
            velocity: heading0 * 0.5,
            heading0,
            entry_time: 0.0,
            next_turn: f64::INFINITY,
        };
        let (mut low, mut high) = (f32::MAX, 0.0f32);
        for _ in 0..20_000 {
            let input = TargetInput {
                noise: (
                    Vec2::ZERO,
                    Vec2::new(noise.sample(&mut rng), noise.sample(&mut rng)),
                ),
                speed_range: Some([0.4, 0.8]),
                ..TargetInput::default()
            };
            TargetAutomaton.flow(Active, &mut s, &input, 0.5);
            let v = s.velocity.length();
            // In range up to f32 rounding of the product direction × speed.
            assert!(
                (0.4 - 1e-6..=0.8 + 1e-6).contains(&v),
                "speed {v} left [0.4, 0.8]"
            );
            assert!(s.velocity.dot(heading0) > 0.0);
            (low, high) = (low.min(v), high.max(v));
        }
        // The walk did reach both bounds' neighbourhoods.
        assert!(low < 0.42 && high > 0.78, "{low} {high}");
    }
}
