//! The validated scenario: the world and the parameters of its computations,
//! and the two ways to read one (a file, a string). Validation itself is
//! `assemble.rs`'s.

use super::error::ScenarioError;
use super::file::ScenarioFile;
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
        AssociationGate::new(
            self.targets.speed,
            self.noise.detection,
            self.sensing.gate_probability,
        )
        .with_max_coast(self.sensing.max_coast)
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
        let file: ScenarioFile = toml::from_str(text).map_err(|e| ScenarioError::Syntax {
            origin: origin.to_string(),
            message: e.to_string().trim_end().to_string(),
        })?;
        file.validate()
    }
}
