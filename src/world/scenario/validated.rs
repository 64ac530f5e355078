//! The validated scenario: the world and the parameters of its computations,
//! and the two ways to read one (a file, a string). Validation itself is
//! `assemble.rs`'s.

use super::error::ScenarioError;
use super::file::{GameFile, NoiseFile, ScenarioFile, SensingFile, TargetsFile};
use super::game_params;
use super::{
    CoverageParams, GameParams, GridParams, NoiseParams, PlanParams, SensingParams, TargetParams,
};
use crate::tracking::AssociationGate;
use crate::world::World;
use std::path::Path;

/// A validated scenario: the world and the parameters of its computations.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Area, obstacles, zones, sensors, tracks.
    pub world: World,
    /// Cell grid parameters.
    pub grid: GridParams,
    /// Track-coverage parameters.
    pub coverage: CoverageParams,
    /// Reward, pursuit and investigation parameters.
    pub plan: PlanParams,
    /// Target arrivals and motion (`[targets]`).
    pub targets: TargetParams,
    /// The game loop (`[game]`).
    pub game: GameParams,
    /// Noise levels (`[noise]`).
    pub noise: NoiseParams,
    /// The sensor model: detection probability, false alarms, association
    /// (`[sensing]`).
    pub sensing: SensingParams,
}

impl Scenario {
    /// The association gate of the scenario's targets, detection noise and
    /// `[sensing]`.
    pub fn association_gate(&self) -> AssociationGate {
        gate(&self.targets, &self.noise, &self.sensing)
    }

    /// Reads and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|source| ScenarioError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Scenario::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates scenario text; `origin` names it in
    /// [`ScenarioError::Syntax`] (the message itself leaves the name to the
    /// caller's context).
    pub fn from_toml_str(text: &str, origin: &str) -> Result<Scenario, ScenarioError> {
        let file: ScenarioFile =
            toml::from_str(text).map_err(|e| super::located::syntax(&e, text, origin))?;
        file.validate()
    }
}

/// The association gate of targets with `targets`' speeds, detections with
/// `noise`'s σ and `sensing`'s gate probability and coasting limit.
fn gate(targets: &TargetParams, noise: &NoiseParams, sensing: &SensingParams) -> AssociationGate {
    AssociationGate::new(targets.speed, noise.detection, sensing.gate_probability)
        .with_max_coast(sensing.max_coast)
}

/// The association gate of the parameters a scenario file would give in
/// `[targets] speed`, `[noise] detection`, `[sensing] gate_probability`
/// and `max_coast` (each key left out at its default), checked by the
/// file's own checks: what the `Associate` RPC's gate goes through.
pub(crate) fn association_gate(
    targets: &TargetsFile,
    noise: &NoiseFile,
    sensing: &SensingFile,
) -> Result<AssociationGate, ScenarioError> {
    let (targets, _, noise) = game_params::validate(targets, &GameFile::default(), noise)?;
    Ok(gate(&targets, &noise, &sensing.validate()?))
}
