//! Sensor platforms: their kind (UGV or UAV), position, sensing disc and speed.
//!
//! This is the static description of a sensor that a scenario or a snapshot
//! gives; the sensor's behaviour (modes, motion) belongs to the game.

use glam::Vec2;
use serde::{Deserialize, Serialize};

/// The platform kinds: the paper's two, described once in [`SensorKind::spec`].
///
/// A new kind is an enum value here plus its [`KindSpec`] entry (and, for
/// clients, its value in the proto's `SensorKind` enum); everything else —
/// free masks, the GPU's mask bits, pursuit, captures, file and proto names,
/// the pictures' colours and legends, the replay page, the CLI's text, the
/// Python client's names — reads the table. Tests add a third kind, `Mast`,
/// to prove it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SensorKind {
    /// Ground vehicle: small disc, slow, blocked by obstacles and zones, can capture.
    Ugv,
    /// Aerial vehicle: large disc, fast, flies over obstacles, blocked by zones only.
    Uav,
    /// Test builds only: a ground mast that watches but cannot capture.
    #[cfg(test)]
    Mast,
}

/// What a sensor kind is, as every layer needs it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct KindSpec {
    /// Lower-case name, as in scenario files, traces and JSON (`"ugv"`).
    pub name: &'static str,
    /// How people write it, in legends and text (`"UGV"`).
    pub label: &'static str,
    /// Its colour in the pictures and the replay page (an SVG / CSS colour).
    pub colour: &'static str,
    /// Its value in the proto's `SensorKind` enum.
    pub proto: i32,
    /// Whether obstacles block it (comm-poor zones block every kind).
    pub blocked_by_obstacles: bool,
    /// Whether it may pursue and capture targets.
    pub can_capture: bool,
}

/// The table, in enum order (a kind's index is its position here).
const SPECS: &[KindSpec] = &[
    KindSpec {
        name: "ugv",
        label: "UGV",
        colour: "red",
        proto: 1,
        blocked_by_obstacles: true,
        can_capture: true,
    },
    KindSpec {
        name: "uav",
        label: "UAV",
        colour: "purple",
        proto: 2,
        blocked_by_obstacles: false,
        can_capture: false,
    },
    #[cfg(test)]
    KindSpec {
        name: "mast",
        label: "mast",
        colour: "darkorange",
        proto: 3,
        blocked_by_obstacles: true,
        can_capture: false,
    },
];

impl SensorKind {
    /// Every kind, in index order (free masks, `free.npy`, GPU mask bits).
    #[cfg(not(test))]
    pub const ALL: [SensorKind; 2] = [SensorKind::Ugv, SensorKind::Uav];
    /// Every kind, in index order (free masks, `free.npy`, GPU mask bits).
    #[cfg(test)]
    pub const ALL: [SensorKind; 3] = [SensorKind::Ugv, SensorKind::Uav, SensorKind::Mast];

    /// How many kinds there are: the length of per-kind arrays.
    pub const COUNT: usize = SensorKind::ALL.len();

    /// This kind's description.
    pub fn spec(self) -> &'static KindSpec {
        &SPECS[self.index()]
    }

    /// Index of this kind in per-kind arrays.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Whether obstacles block this kind (zones block every kind).
    pub fn blocked_by_obstacles(self) -> bool {
        self.spec().blocked_by_obstacles
    }

    /// Whether this kind may pursue and capture a target.
    pub fn can_capture(self) -> bool {
        self.spec().can_capture
    }

    /// Lower-case name as used in scenario files.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// The kind with this proto `SensorKind` value, if any.
    pub fn from_proto(value: i32) -> Option<SensorKind> {
        SensorKind::ALL
            .into_iter()
            .find(|k| k.spec().proto == value)
    }
}

impl std::fmt::Display for SensorKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// One sensor as a scenario describes it. Its id is its index in the world.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensor {
    /// Platform kind.
    pub kind: SensorKind,
    /// Position of the disc centre.
    pub position: Vec2,
    /// Sensing radius r_j.
    pub radius: f32,
    /// Maximum speed v_max (holonomic: |u| ≤ v_max).
    pub speed: f32,
}

/// The sensor ids a world of `count` sensors has, in words for an error
/// message: "the valid ids are 0 to 4" (an inclusive range, so nobody has to
/// guess whether `0..5` includes 5).
pub fn valid_sensor_ids(count: usize) -> String {
    match count {
        0 => "there are no sensors".into(),
        1 => "the only valid id is 0".into(),
        n => format!("the valid ids are 0 to {}", n - 1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_follows_the_enum() {
        assert_eq!(SPECS.len(), SensorKind::COUNT);
        for (i, kind) in SensorKind::ALL.into_iter().enumerate() {
            assert_eq!(kind.index(), i);
            let json = serde_json::to_string(&kind).unwrap();
            assert_eq!(
                json,
                format!("\"{}\"", kind.name()),
                "serde and the table agree"
            );
            assert_eq!(SensorKind::from_proto(kind.spec().proto), Some(kind));
        }
        assert_eq!(SensorKind::from_proto(0), None, "unspecified is no kind");
    }

    #[test]
    fn sensor_ids_are_an_inclusive_range() {
        assert_eq!(valid_sensor_ids(5), "the valid ids are 0 to 4");
        assert_eq!(valid_sensor_ids(1), "the only valid id is 0");
        assert_eq!(valid_sensor_ids(0), "there are no sensors");
    }
}
