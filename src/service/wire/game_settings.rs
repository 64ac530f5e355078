//! A game's sections beside its world: the `GameSettings` message, or the
//! TOML text of the same tables, read into the scenario file's own structs
//! (`[targets]`, `[game]`, `[noise]`, `[sensing]`), which the scenario's one
//! validation then checks. Like the rest of the wire, this converts and
//! checks only what the file format could not express (unknown enum
//! values); an unset field is the key left out of a file.

use super::enums::ProtoEnum;
use super::snapshot_error::{invalid, SnapshotError};
use crate::service::proto;
use crate::world::scenario_file::{GameFile, NoiseFile, SensingFile, TargetsFile};
use crate::world::{AssociationMode, IdleMotion, SensorStrategy};

/// The game sections a snapshot lacks, as a scenario file writes them.
#[derive(Debug, Default, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct GameSections {
    #[serde(default)]
    pub(crate) targets: TargetsFile,
    #[serde(default)]
    pub(crate) game: GameFile,
    #[serde(default)]
    pub(crate) noise: NoiseFile,
    #[serde(default)]
    pub(crate) sensing: SensingFile,
}

impl GameSections {
    /// The sections from the TOML text of a scenario file's game tables
    /// (each key left out takes the file's default; any other table is
    /// refused, naming `settings_toml`).
    pub(crate) fn from_toml(text: &str) -> Result<GameSections, SnapshotError> {
        toml::from_str(text)
            .map_err(|e| invalid("settings_toml", e.to_string().trim_end().to_string()))
    }

    /// The sections from a `GameSettings` message; an unknown enum value is
    /// refused naming its field under `settings`.
    pub(crate) fn from_message(s: &proto::GameSettings) -> Result<GameSections, SnapshotError> {
        let range = |r: &Option<proto::Range>| r.as_ref().map(|r| [r.min, r.max]);
        let targets = s.targets.unwrap_or_default();
        let game = s.game.unwrap_or_default();
        let noise = s.noise.unwrap_or_default();
        let sensing = s.sensing.unwrap_or_default();
        let strategy = SensorStrategy::from_wire(game.strategy)
            .map_err(|m| invalid("settings.game.strategy", m))?;
        let idle =
            IdleMotion::from_wire(game.idle).map_err(|m| invalid("settings.game.idle", m))?;
        let association = AssociationMode::from_wire(sensing.association)
            .map_err(|m| invalid("settings.sensing.association", m))?;
        Ok(GameSections {
            targets: TargetsFile {
                count: targets.count,
                mean_interarrival: targets.mean_interarrival,
                speed: range(&targets.speed),
                heading_interval: range(&targets.heading_interval),
            },
            game: GameFile {
                seed: game.seed,
                dt: game.dt,
                duration: game.duration,
                map_refresh: game.map_refresh,
                comm_range: game.comm_range,
                state_interval: game.state_interval,
                initial_placement: game.initial_placement,
                // Unspecified is the key left out: the default, named.
                strategy: (game.strategy != 0).then_some(strategy),
                deploy: game.deploy,
                idle: (game.idle != 0).then_some(idle),
                idle_speed: game.idle_speed,
                min_separation: game.min_separation,
                pursuit_timeout: game.pursuit_timeout,
            },
            noise: NoiseFile {
                position: noise.position,
                velocity: noise.velocity,
                detection: noise.detection,
            },
            sensing: SensingFile {
                p_detect: sensing.p_detect,
                false_alarm_rate: sensing.false_alarm_rate,
                association: (sensing.association != 0).then_some(association),
                gate_probability: sensing.gate_probability,
                max_coast: sensing.max_coast,
            },
        })
    }
}
