//! Fields over the cell grid, for all sensors at once: track coverage P_S^k,
//! every sensor's gain field, area coverage, and per track the C-target and
//! P_R fields with the observation cells (SPEC §4–§5).
//!
//! The math that decides what a line, a disc or a cone is lives in
//! [`linespace`] and [`ctarget`]; a [`FieldBackend`] evaluates it over the
//! grid. Backends take a [`FieldProblem`] and give a [`FieldSet`], both plain
//! data (no references into the world), so the game and the service never
//! know which backend ran. [`cpu::CpuBackend`] is the reference.

pub mod cancel;
pub mod cpu;
pub mod ctarget;
pub mod gpu;
pub mod linespace;
pub mod select;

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

/// The outputs of one evaluation. Arrays are row-major, cells last.
#[derive(Debug, Clone, PartialEq)]
pub struct FieldSet {
    /// Grid columns.
    pub nx: usize,
    /// Grid rows.
    pub ny: usize,
    /// Number of sensors.
    pub n_sensors: usize,
    /// Number of tracks.
    pub n_tracks: usize,
    /// P_S^k of the current placement.
    pub p_track_k: f64,
    /// Share of target-free cells within some sensor's disc.
    pub area_coverage: f64,
    /// G_j(x), `[sensor][cell]`; NaN where the cell is not free for j's kind.
    pub gain: Vec<f32>,
    /// P_R, `[track][sensor][cell]`; NaN where not free for the sensor's kind.
    pub p_r: Vec<f32>,
    /// C-target membership (cell centre in S and in the cone), `[track][sensor][cell]`.
    pub ctarget: Vec<u8>,
    /// Observation cells, `[sensor][cell]`: free with P_R > ε for some partially
    /// observed track. The other free cells are void cells.
    pub observation: Vec<u8>,
}

impl FieldSet {
    /// Cells per field.
    pub fn cells(&self) -> usize {
        self.nx * self.ny
    }

    /// Sensor j's gain field.
    pub fn gain_of(&self, sensor: usize) -> &[f32] {
        let n = self.cells();
        &self.gain[sensor * n..(sensor + 1) * n]
    }

    /// P_R of track t for sensor j.
    pub fn p_r_of(&self, track: usize, sensor: usize) -> &[f32] {
        let n = self.cells();
        let at = (track * self.n_sensors + sensor) * n;
        &self.p_r[at..at + n]
    }

    /// Per cell, the largest gain over sensors (NaN where no sensor's kind
    /// may stand there): what the heat maps of gain show.
    pub fn best_gain(&self) -> Vec<f32> {
        (0..self.cells())
            .map(|c| best((0..self.n_sensors).map(|j| self.gain_of(j)[c])))
            .collect()
    }

    /// Per cell, the largest P_R over tracks and sensors (NaN where none has
    /// a value, every cell when no track is partially observed).
    pub fn best_p_r(&self) -> Vec<f32> {
        let n = self.cells();
        // `[track][sensor][cell]`: the (track, sensor) planes are n apart.
        (0..n)
            .map(|c| best((0..self.n_tracks * self.n_sensors).map(|tj| self.p_r[tj * n + c])))
            .collect()
    }

    /// C-target mask of track t for sensor j.
    pub fn ctarget_of(&self, track: usize, sensor: usize) -> &[u8] {
        let n = self.cells();
        let at = (track * self.n_sensors + sensor) * n;
        &self.ctarget[at..at + n]
    }

    /// Whether two field sets are identical bit for bit (NaN equal to NaN,
    /// unlike `==`): the check for determinism.
    pub fn same_bits(&self, other: &FieldSet) -> bool {
        let bits = |v: &[f32]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        (self.nx, self.ny, self.n_sensors, self.n_tracks)
            == (other.nx, other.ny, other.n_sensors, other.n_tracks)
            && self.p_track_k.to_bits() == other.p_track_k.to_bits()
            && self.area_coverage.to_bits() == other.area_coverage.to_bits()
            && bits(&self.gain) == bits(&other.gain)
            && bits(&self.p_r) == bits(&other.p_r)
            && self.ctarget == other.ctarget
            && self.observation == other.observation
    }

    /// Observation mask of sensor j.
    pub fn observation_of(&self, sensor: usize) -> &[u8] {
        let n = self.cells();
        &self.observation[sensor * n..(sensor + 1) * n]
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

/// The largest non-NaN value (NaN if none).
fn best(values: impl Iterator<Item = f32>) -> f32 {
    values.filter(|v| !v.is_nan()).fold(f32::NAN, f32::max)
}
