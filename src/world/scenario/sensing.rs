//! The sensor model of a scenario (`[sensing]`): how often a target entering
//! a disc is detected, how often a sensor reports something that is not
//! there, and how the team tells its detections apart (association).
//!
//! Every default keeps the paper's perfect sensors: each entry detected,
//! no false alarm, every detection carrying its target's id. This module
//! holds the parameters and their checks only; the association rule is in
//! `world::association`, its use in the game in `game::team`.

use super::error::ScenarioError;
use super::validate::{finite, positive};
use serde::Deserialize;

/// How detections become tracks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AssociationMode {
    /// Each detection carries the id of the target it came from (the
    /// paper's assumption); a false alarm carries an id of its own, so it
    /// starts a track nothing else joins.
    #[default]
    KnownIds,
    /// Detections carry no id: each joins the nearest consistent track or
    /// starts a new one ([`crate::tracking::association`]).
    GatedNearest,
}

/// `[sensing]`, validated.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensingParams {
    /// Probability that a target entering a sensor's disc is detected at
    /// that entry (a missed target can be detected at a later entry; a
    /// detected one never again by that sensor: the first-entry rule).
    pub p_detect: f64,
    /// False detections per sensor per hour: a Poisson process per sensor,
    /// each placed uniformly in its disc, with the detection noise σ_z.
    pub false_alarm_rate: f64,
    /// How detections become tracks.
    pub association: AssociationMode,
    /// Gated association: the probability that two noisy detections of one
    /// target pass the noise part of the gate (χ² with 2 degrees of freedom).
    pub gate_probability: f64,
    /// Gated association: a track not detected for longer than this (s) is
    /// not extended; a later detection starts a new track. Infinite (no
    /// limit) by default.
    pub max_coast: f64,
}

/// The most false alarms per sensor per hour accepted: one a second. Each
/// false alarm may start a track, and a track costs field work.
pub const MAX_FALSE_ALARM_RATE: f64 = 3600.0;

impl Default for SensingParams {
    fn default() -> Self {
        SensingParams {
            p_detect: 1.0,
            false_alarm_rate: 0.0,
            association: AssociationMode::KnownIds,
            gate_probability: 0.99,
            max_coast: f64::INFINITY,
        }
    }
}

impl SensingParams {
    /// Whether the sensors are the paper's perfect ones with known ids: the
    /// game then records nothing about false alarms or association.
    pub fn is_perfect(&self) -> bool {
        self.p_detect == 1.0
            && self.false_alarm_rate == 0.0
            && self.association == AssociationMode::KnownIds
    }
}

/// The most false alarms a whole game may expect (rate × duration × sensors):
/// each is a detection to file, and may be a track.
pub const MAX_EXPECTED_FALSE_ALARMS: f64 = 1.0e6;

impl SensingParams {
    /// Refuses a false-alarm rate that would flood a game of `duration`
    /// seconds with `sensors` sensors.
    pub(crate) fn check_false_alarm_budget(
        &self,
        duration: f64,
        sensors: usize,
    ) -> Result<(), ScenarioError> {
        let expected = self.false_alarm_rate / 3600.0 * duration * sensors as f64;
        if expected > MAX_EXPECTED_FALSE_ALARMS {
            return Err(ScenarioError::OutOfRange {
                field: "sensing.false_alarm_rate".into(),
                value: self.false_alarm_rate,
                expected: "a rate whose expected false alarms over the game (rate × game.duration \
                           × sensors) stay within 1e6",
            });
        }
        Ok(())
    }
}

/// `[sensing]` as written; a key left out (`None`) takes its default.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct SensingFile {
    pub(crate) p_detect: Option<f64>,
    pub(crate) false_alarm_rate: Option<f64>,
    pub(crate) association: Option<AssociationMode>,
    pub(crate) gate_probability: Option<f64>,
    pub(crate) max_coast: Option<f64>,
}

impl SensingFile {
    /// Checks every key and fills in the defaults.
    pub(crate) fn validate(&self) -> Result<SensingParams, ScenarioError> {
        let d = SensingParams::default();
        let in_range = |field: &str, v: Option<f64>, default, ok: fn(f64) -> bool, expected| {
            let Some(v) = v else { return Ok(default) };
            let v = finite(field, v)?;
            if ok(v) {
                Ok(v)
            } else {
                Err(ScenarioError::OutOfRange {
                    field: field.into(),
                    value: v,
                    expected,
                })
            }
        };
        Ok(SensingParams {
            p_detect: in_range(
                "sensing.p_detect",
                self.p_detect,
                d.p_detect,
                |v| (0.0..=1.0).contains(&v),
                "a probability in [0, 1]",
            )?,
            false_alarm_rate: in_range(
                "sensing.false_alarm_rate",
                self.false_alarm_rate,
                d.false_alarm_rate,
                |v| (0.0..=MAX_FALSE_ALARM_RATE).contains(&v),
                "false alarms per sensor per hour in [0, 3600]",
            )?,
            association: self.association.unwrap_or_default(),
            gate_probability: in_range(
                "sensing.gate_probability",
                self.gate_probability,
                d.gate_probability,
                |v| v > 0.0 && v < 1.0,
                "a probability in (0, 1)",
            )?,
            max_coast: match self.max_coast {
                Some(v) => positive("sensing.max_coast", v).map(|_| v)?,
                None => d.max_coast,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_the_papers_perfect_sensors() {
        let p = SensingFile::default().validate().unwrap();
        assert_eq!(p, SensingParams::default());
        assert!(p.is_perfect());
    }

    #[test]
    fn a_flood_of_false_alarms_is_refused() {
        let p = SensingParams {
            false_alarm_rate: 3600.0,
            ..SensingParams::default()
        };
        assert!(p.check_false_alarm_budget(1200.0, 10).is_ok());
        let e = p
            .check_false_alarm_budget(1.0e5, 20)
            .unwrap_err()
            .to_string();
        assert!(e.contains("sensing.false_alarm_rate"), "{e}");
    }

    #[test]
    fn each_bad_key_is_named() {
        let cases = [
            (
                SensingFile {
                    p_detect: Some(1.5),
                    ..Default::default()
                },
                "sensing.p_detect",
            ),
            (
                SensingFile {
                    false_alarm_rate: Some(-1.0),
                    ..Default::default()
                },
                "sensing.false_alarm_rate",
            ),
            (
                SensingFile {
                    false_alarm_rate: Some(f64::NAN),
                    ..Default::default()
                },
                "sensing.false_alarm_rate",
            ),
            (
                SensingFile {
                    gate_probability: Some(1.0),
                    ..Default::default()
                },
                "sensing.gate_probability",
            ),
            (
                SensingFile {
                    max_coast: Some(0.0),
                    ..Default::default()
                },
                "sensing.max_coast",
            ),
        ];
        for (file, field) in cases {
            let e = file.validate().unwrap_err().to_string();
            assert!(e.contains(field), "{e}");
        }
    }
}
