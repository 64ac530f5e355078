//! Scenarios: the TOML format read into a validated [`Scenario`].
//!
//! Parsing (`file.rs`) rejects unknown keys (toml reports key, line and
//! column); validation (`assemble.rs`) then checks every number and polygon and
//! names the offending field, into the [`Scenario`] of `validated.rs`. Numbers are checked as the f32 they become
//! (`validate.rs`): 1e-50 is not a positive radius, 0.99999999 not an ε
//! below 1. Validation also computes where targets may enter ∂S
//! (`entry.rs`) and refuses a scenario with targets and no such place
//! (`targets`). Nothing here allocates a grid: the grid's size is checked
//! against a memory budget (`budget.rs`) before anyone builds it. The
//! sections' parameter types live next to their checks (`params.rs`, and
//! `game_params.rs`, `plan_params.rs`, `sensing.rs`), the number checks in
//! `validate.rs` and the errors in `error.rs`.

mod assemble;
mod budget;
mod error;
pub(crate) mod file;
mod game_params;
mod located;
mod params;
mod plan_params;
mod sensing;
mod validate;
mod validated;

pub(crate) use assemble::detections;
pub(crate) use budget::grid_cells;
pub use error::ScenarioError;
pub use file::DEFAULT_MAX_MEMORY_MIB;
pub use game_params::{GameParams, IdleMotion, NoiseParams, SensorStrategy, TargetParams};
pub use located::{locate, reword};
pub use params::{default_half_angle, ConeParams, CoverageParams, GridParams, HeadingPrior};
pub use plan_params::{
    CaptureRule, InvestigationParams, PlanParams, PursuitParams, PursuitStrategy, RewardWeights,
};
pub use sensing::{AssociationMode, SensingParams, MAX_FALSE_ALARM_RATE};
pub use validate::MAX_COORDINATE;
pub(crate) use validated::association_gate;
pub use validated::Scenario;
