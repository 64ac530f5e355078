//! The rewards of a controlled game, per sensor and interval, from the
//! events of the interval and the distance each sensor moved:
//!
//! r_j = w_detection · (distinct detections j made)
//!     + w_kth · (k-th distinct detections j made)
//!     + w_capture · (captures j made)
//!     − w_d · (metres j moved),
//!
//! with w_d the scenario's `[reward] w_d` and the other weights 1 unless
//! the game was created with others. With `team_reward` every sensor gets
//! Σ_j r_j. A detection is the game's first-entry detection (one per
//! sensor and target at most), so "distinct" is the game's own count; false
//! alarms earn nothing. Rewards are scored here and read by nobody in the
//! game.

use crate::game::Record;
use crate::tracking::Observation;

/// The weights of the reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardWeights {
    /// Per detection made.
    pub detection: f64,
    /// Per detection that was its target's k-th distinct one.
    pub kth: f64,
    /// Per capture made.
    pub capture: f64,
    /// Per metre moved (the scenario's `[reward] w_d` by default).
    pub w_d: f64,
    /// Every sensor gets the team's sum.
    pub team_reward: bool,
}

impl RewardWeights {
    /// Unit event weights and the scenario's w_d.
    pub fn with_w_d(w_d: f64) -> RewardWeights {
        RewardWeights {
            detection: 1.0,
            kth: 1.0,
            capture: 1.0,
            w_d,
            team_reward: false,
        }
    }

    /// The rewards of one interval: `moved[j]` metres moved by sensor j,
    /// `events` the interval's records, k the coverage k.
    pub fn rewards(&self, events: &[Record], moved: &[f64], k: u32) -> Vec<f64> {
        let mut r: Vec<f64> = moved.iter().map(|m| -self.w_d * m).collect();
        for e in events {
            match *e {
                Record::Detection {
                    sensor, distinct, ..
                } if sensor < r.len() => {
                    r[sensor] += self.detection;
                    if Observation::is_kth(distinct, k) {
                        r[sensor] += self.kth;
                    }
                }
                Record::Capture { sensor, .. } if sensor < r.len() => r[sensor] += self.capture,
                _ => {}
            }
        }
        if self.team_reward {
            let sum: f64 = r.iter().sum();
            r.iter_mut().for_each(|v| *v = sum);
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn detection(sensor: usize, distinct: usize) -> Record {
        Record::Detection {
            t: 0.0,
            sensor,
            target: 7,
            position: [0.0, 0.0],
            distinct,
            observation: Observation::of(distinct, 3),
        }
    }

    #[test]
    fn detections_kth_captures_and_distance_are_scored() {
        let events = vec![
            detection(0, 1),
            detection(1, 3),
            Record::Capture {
                t: 0.0,
                sensor: 1,
                target: 7,
                time_to_capture: 1.0,
                by_pursuer: true,
            },
        ];
        let mut w = RewardWeights::with_w_d(0.5);
        w.capture = 10.0;
        let r = w.rewards(&events, &[2.0, 0.0, 4.0], 3);
        assert_eq!(r, vec![1.0 - 1.0, 1.0 + 1.0 + 10.0, -2.0]);
        w.team_reward = true;
        assert_eq!(w.rewards(&events, &[2.0, 0.0, 4.0], 3), vec![10.0; 3]);
    }
}
