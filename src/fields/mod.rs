//! Fields over the cell grid, for all sensors at once: track coverage P_S^k,
//! every sensor's gain field, area coverage, and per track the C-target and
//! P_R fields with the observation cells (SPEC §4–§5).
//!
//! The math that decides what a line, a disc or a cone is lives in
//! [`linespace`] and [`ctarget`]; a [`FieldBackend`] evaluates it over the
//! grid. What a backend gives is a [`FieldSet`], whose fields are listed
//! once in [`FIELDS`] (`set.rs`): name, layout, dtype, kernel and how the
//! backends must agree on it, which the service, the remote planner and
//! the parity tests read instead of naming each field. Backends take a [`FieldProblem`] and give a [`FieldSet`], both plain
//! data (no references into the world), so the game and the service never
//! know which backend ran. [`cpu::CpuBackend`] is the reference.

pub mod cancel;
pub mod cpu;
pub mod ctarget;
pub mod gpu;
pub mod linespace;
pub mod select;
mod set;
pub mod undetected;

pub use set::{Dtype, FieldSet, FieldSpec, Layout, Parity, Values, FIELDS};

use crate::grid::GridShape;
use crate::world::{ConeParams, SensorKind};
use ctarget::{ConeShape, TrackCone};
use glam::Vec2;
use linespace::LineSpace;

/// One sensor's disc as the backends see it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SensorDisc {
    /// Disc centre.
    pub position: Vec2,
    /// Sensing radius.
    pub radius: f32,
    /// Platform kind, selecting the free mask.
    pub kind: SensorKind,
}

/// Everything a backend needs, as plain data. [`FieldProblem::new`] and
/// [`FieldProblem::for_world`] build it from a scenario or a world; they are
/// defined in `plan/problem.rs`, above this module, so that `fields` knows
/// nothing of the world.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldProblem {
    /// Grid geometry.
    pub shape: GridShape,
    /// Line space of S.
    pub lines: LineSpace,
    /// Detections needed, k ≥ 1.
    pub k: u32,
    /// Threshold ε for observation cells.
    pub epsilon: f32,
    /// The sensors' discs; the sensor id is the index.
    pub sensors: Vec<SensorDisc>,
    /// Free masks per kind ([`SensorKind::ALL`] order), one byte per cell.
    pub free: [Vec<u8>; SensorKind::COUNT],
    /// Cells whose centre lies in S.
    pub inside: Vec<u8>,
    /// Cells a target may occupy (area coverage is measured over them).
    pub target_free: Vec<u8>,
    /// One cone per track, in track order.
    pub tracks: Vec<TrackCone>,
    /// Cone and hypothesis parameters.
    pub cone: ConeParams,
}

impl FieldProblem {
    /// The cone shape a sensor of radius `radius` uses.
    pub fn cone_shape(&self, radius: f32) -> ConeShape {
        ConeShape::new(&self.cone, self.epsilon, radius)
    }

    /// Checks that the arrays agree with the shape, so backends may index freely.
    pub fn check(&self) -> Result<(), FieldError> {
        let cells = self.shape.len();
        let expect = |what: &str, got: usize, expected: usize| {
            if got == expected {
                Ok(())
            } else {
                Err(FieldError::ShapeMismatch {
                    what: what.to_string(),
                    expected,
                    got,
                })
            }
        };
        for kind in SensorKind::ALL {
            let mask = &self.free[kind.index()];
            expect(&format!("free[{}]", kind.name()), mask.len(), cells)?;
        }
        expect("inside", self.inside.len(), cells)?;
        expect("target_free", self.target_free.len(), cells)?;
        let lines = self.lines.n_theta as usize;
        expect("lines.cos", self.lines.cos.len(), lines)?;
        expect("lines.sin", self.lines.sin.len(), lines)?;
        expect("lines.meets", self.lines.meets.len(), lines)?;
        if let Some(w) = &self.lines.weights {
            expect("lines.weights", w.len(), lines * self.lines.n_rho as usize)?;
        }
        if self.k == 0 {
            return Err(FieldError::Invalid("k must be at least 1".into()));
        }
        if self.lines.total_weight <= 0.0 {
            return Err(FieldError::Invalid(
                "no line meets the area with positive weight (check heading_prior)".into(),
            ));
        }
        Ok(())
    }
}

/// Why a backend could not evaluate a problem.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FieldError {
    /// An input array does not match the grid or line space.
    #[error("field input {what} has {got} entries, expected {expected}")]
    ShapeMismatch {
        /// Which input.
        what: String,
        /// Expected length.
        expected: usize,
        /// Actual length.
        got: usize,
    },
    /// An input value makes the problem meaningless.
    #[error("invalid field problem: {0}")]
    Invalid(String),
    /// No (acceptable) GPU adapter.
    #[error("no GPU adapter: {0}")]
    NoAdapter(String),
    /// The device failed: shader error, validation error, lost device.
    #[error("GPU error: {0}")]
    Device(String),
    /// A wait on the device exceeded its timeout.
    #[error("GPU {what} did not finish within {seconds} s")]
    Timeout {
        /// What was being waited for.
        what: &'static str,
        /// The timeout.
        seconds: f64,
    },
    /// The owner of the work cancelled it (see [`cancel::Cancel`]).
    #[error("the evaluation was cancelled")]
    Cancelled,
    /// A buffer would exceed the device's limits even for a single tile.
    #[error("{what} needs {bytes} bytes, over the device's storage-binding limit of {limit}")]
    TooLarge {
        /// Which buffer.
        what: &'static str,
        /// Bytes needed.
        bytes: u64,
        /// The limit.
        limit: u64,
    },
}

/// A way to evaluate every field of a [`FieldProblem`].
pub trait FieldBackend {
    /// Short name for logs and JSON (`"cpu"`, `"gpu"`).
    fn name(&self) -> &str;

    /// Evaluates every field, returning [`FieldError::Cancelled`] once
    /// `cancel` is set. Each backend checks it between pieces of work (the
    /// CPU one per row band, the GPU one between tiles); a backend that has
    /// nothing to interrupt checks it before it starts.
    fn compute_cancellable(
        &mut self,
        problem: &FieldProblem,
        cancel: &cancel::Cancel,
    ) -> Result<FieldSet, FieldError>;

    /// Evaluates every field.
    fn compute(&mut self, problem: &FieldProblem) -> Result<FieldSet, FieldError> {
        self.compute_cancellable(problem, &cancel::Cancel::new())
    }
}

/// Boxed and borrowed backends are backends.
macro_rules! forward_backend {
    ($($ty:ty),*) => {$(
        impl<B: FieldBackend + ?Sized> FieldBackend for $ty {
            fn name(&self) -> &str {
                (**self).name()
            }
            fn compute_cancellable(
                &mut self,
                problem: &FieldProblem,
                cancel: &cancel::Cancel,
            ) -> Result<FieldSet, FieldError> {
                (**self).compute_cancellable(problem, cancel)
            }
        }
    )*};
}
forward_backend!(Box<B>, &mut B);
