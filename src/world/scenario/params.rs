//! The grid and coverage sections' parameter types (`[grid]`,
//! `[coverage]`) and their validation from the file structs.
//!
//! Each `validate` checks its section alone, as the f32 it becomes; checks
//! that need other sections (memory budgets, geometry) are elsewhere
//! (`budget.rs`, `scenario/mod.rs`).

use super::error::ScenarioError;
use super::file::{CoverageFile, GridFile, HeadingPriorFile};
use super::validate::{angle_deg, finite, finite_f32, int_range, open_unit, positive};

/// Grid parameters (`[grid]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridParams {
    /// Side h of the square cells, m.
    pub cell: f32,
    /// Free cells keep at least this distance from any blocking polygon, m.
    pub inflation: f32,
    /// Memory budget for one field set, MiB.
    pub max_memory_mib: u64,
}

/// C-target cone parameters (SPEC §5), defaults from Proposition 1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConeParams {
    /// Absolute apex half-width a, m; `None` means a_j = ε·r_j per sensor.
    pub apex_half_width: Option<f32>,
    /// Half-angle β in radians (default π·ε/2).
    pub half_angle: f32,
    /// Hypothesis offsets N_s across the apex segment.
    pub n_offsets: u32,
    /// Hypothesis angles N_δ across the cone.
    pub n_angles: u32,
}

/// A prior on track headings: lines whose direction lies within `spread` of
/// `direction` (mod π) get weight 1, the others 0 (SPEC §4's w(a, b)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HeadingPrior {
    /// Expected track direction, radians.
    pub direction: f32,
    /// Half-width of the accepted range, radians.
    pub spread: f32,
}

/// Track-coverage parameters (`[coverage]`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoverageParams {
    /// Independent detections needed before pursuit.
    pub k: u32,
    /// Probability threshold ε.
    pub epsilon: f32,
    /// Line-space angles N_θ.
    pub n_theta: u32,
    /// Line-space offsets N_ρ.
    pub n_rho: u32,
    /// Area-coverage constraint A_min, a share of S in [0, 1].
    pub min_area_coverage: f32,
    /// C-target cone and hypotheses.
    pub cone: ConeParams,
    /// Optional heading prior for the line weights.
    pub heading_prior: Option<HeadingPrior>,
}

/// β = π·ε/2 (Proposition 1 read literally).
pub fn default_half_angle(epsilon: f32) -> f32 {
    (std::f64::consts::PI * epsilon as f64 / 2.0) as f32
}

impl GridFile {
    pub(super) fn validate(&self) -> Result<GridParams, ScenarioError> {
        let cell = positive("grid.cell", self.cell)?;
        let inflation = finite_f32("grid.inflation", self.inflation)?;
        if inflation < 0.0 {
            return Err(ScenarioError::OutOfRange {
                field: "grid.inflation".into(),
                value: self.inflation,
                expected: "a distance >= 0",
            });
        }
        if self.max_memory_mib == 0 {
            return Err(ScenarioError::NonPositive {
                field: "grid.max_memory_mib".into(),
                value: 0.0,
            });
        }
        Ok(GridParams {
            cell,
            inflation,
            max_memory_mib: self.max_memory_mib,
        })
    }
}

impl CoverageFile {
    pub(super) fn validate(&self) -> Result<CoverageParams, ScenarioError> {
        let k = int_range(
            "coverage.k",
            self.k,
            1,
            64,
            "an integer k >= 1 (at most 64)",
        )?;
        let epsilon = open_unit("coverage.epsilon", self.epsilon)?;
        let n_theta = int_range("coverage.n_theta", self.n_theta, 1, 65_536, "1..=65536")?;
        let n_rho = int_range("coverage.n_rho", self.n_rho, 1, 65_536, "1..=65536")?;
        let a_min = finite("coverage.min_area_coverage", self.min_area_coverage)?;
        if !(0.0..=1.0).contains(&a_min) {
            return Err(ScenarioError::OutOfRange {
                field: "coverage.min_area_coverage".into(),
                value: a_min,
                expected: "a share between 0 and 1",
            });
        }
        let cone = self.cone(epsilon)?;
        let heading_prior = match &self.heading_prior {
            Some(p) => Some(p.validate()?),
            None => None,
        };
        Ok(CoverageParams {
            k,
            epsilon,
            n_theta,
            n_rho,
            min_area_coverage: a_min as f32,
            cone,
            heading_prior,
        })
    }

    /// The C-target cone; `epsilon` is the validated f32 ε.
    fn cone(&self, epsilon: f32) -> Result<ConeParams, ScenarioError> {
        let apex_half_width = match self.ctarget_apex_half_width {
            Some(a) => Some(positive("coverage.ctarget_apex_half_width", a)?),
            None => None,
        };
        // β in (0, π/2) as the f32 the cone uses: at π/2 in f32, tan β < 0
        // and every cone would be empty.
        let half_angle = match self.ctarget_half_angle_deg {
            Some(deg) => angle_deg(
                "coverage.ctarget_half_angle_deg",
                deg,
                90.0,
                false,
                "an angle strictly between 0 and 90 degrees (also once in f32 radians)",
            )?,
            // From the f32 ε actually stored, so a snapshot (which carries ε as
            // f32) reproduces the very same β.
            None => {
                let beta = default_half_angle(epsilon);
                if !(beta > 0.0 && beta < std::f32::consts::FRAC_PI_2) {
                    return Err(ScenarioError::OutOfRange {
                        field: "coverage.epsilon".into(),
                        value: self.epsilon,
                        expected: "a probability whose default C-target half-angle π·ε/2 \
                                   lies strictly between 0 and π/2 in f32",
                    });
                }
                beta
            }
        };
        let hypotheses = |i: usize| {
            int_range(
                &format!("coverage.hypotheses[{i}]"),
                self.hypotheses[i],
                1,
                1024,
                "1..=1024",
            )
        };
        Ok(ConeParams {
            apex_half_width,
            half_angle,
            n_offsets: hypotheses(0)?,
            n_angles: hypotheses(1)?,
        })
    }
}

impl HeadingPriorFile {
    fn validate(&self) -> Result<HeadingPrior, ScenarioError> {
        let direction = finite("coverage.heading_prior.direction_deg", self.direction_deg)?;
        let spread = angle_deg(
            "coverage.heading_prior.spread_deg",
            self.spread_deg,
            90.0,
            true,
            "an angle in (0, 90] degrees",
        )?;
        Ok(HeadingPrior {
            direction: direction.to_radians() as f32,
            spread,
        })
    }
}
