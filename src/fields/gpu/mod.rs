//! The GPU backend: every field in WGSL compute shaders through wgpu, giving
//! the CPU backend's numbers (within 1e-4, tested in `tests/parity.rs`).
//!
//! Which step runs where:
//! - host: building the [`FieldProblem`] (masks, line space, track cones, the
//!   hypothesis directions), packing it into the `layout` structs
//!   (`inputs.rs`), and unpacking bit masks after read-back (`call.rs`);
//! - device: line depth counts (`depth.wgsl`), the per-(sensor, θ)
//!   excluded-depth prefix sums and base sums (`tables.wgsl`, `finalize.wgsl`),
//!   every (sensor, cell) gain in one dispatch (`gain.wgsl`), P_R, C-target and
//!   observation bits for every (track, sensor, cell) (`track.wgsl`) and area
//!   coverage (`area.wgsl`).
//!
//! Buffers respect wgpu's default limits: when the prefix tables or an output
//! would exceed the storage-binding limit (128 MiB by default), sensors and
//! (track, sensor) pairs are processed in tiles, one submission per tile. The
//! device, pipelines and buffers persist across calls; a call with the same
//! sizes re-uploads only the inputs that changed and allocates nothing.
//!
//! Modules: `device` (adapter, device, kernels' lifetime), `kernels` (the
//! pipelines and the shared workgroup size), `layout` (the WGSL struct
//! mirrors), `inputs` (packing a problem), `tiling` (tile sizes under the
//! binding limit), `resources` (sized buffers and bind groups), `call` (one
//! evaluation, phase by phase). This file holds the backend type and the
//! order of the phases.

mod call;
mod device;
mod inputs;
#[doc(hidden)]
pub mod kernels;
#[doc(hidden)]
pub mod layout;
mod resources;
mod tiling;

pub use device::{adapters, is_software};
pub use resources::UploadReport;

use super::cancel::Cancel;
use super::{FieldBackend, FieldError, FieldProblem, FieldSet};
use call::Call;
use device::Gpu;
use std::time::{Duration, Instant};

/// How the backend chooses and uses its device.
#[derive(Debug, Clone)]
pub struct GpuOptions {
    /// Accept a software adapter (llvmpipe/lavapipe). `--backend gpu` does;
    /// `auto` does not.
    pub allow_software: bool,
    /// Longest wait for any one submission or read-back.
    pub timeout: Duration,
    /// Override of the storage-binding limit used for tiling (tests use a
    /// small one to force several tiles); `None` uses the device's limit.
    pub max_binding_bytes: Option<u64>,
}

impl Default for GpuOptions {
    fn default() -> Self {
        GpuOptions {
            allow_software: true,
            timeout: Duration::from_secs(120),
            max_binding_bytes: None,
        }
    }
}

/// Wall time of the last call's phases, measured on the host around waits.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct GpuTimings {
    /// Sizing, allocating if the size changed, and writing inputs until the
    /// device has them.
    pub upload: Duration,
    /// Dispatches until they completed, as the host saw it.
    pub compute: Duration,
    /// Kernel time measured on the device with timestamp queries, when the
    /// adapter supports them.
    pub device_compute: Option<Duration>,
    /// Copies to the staging buffer, mapping and copying out.
    pub readback: Duration,
    /// Bytes of field data copied back from the device (timestamps excluded).
    pub readback_bytes: u64,
    /// Tiles used for sensors and for (track, sensor) pairs.
    pub tiles: (u32, u32),
}

/// wgpu compute backend. See the module docs.
pub struct GpuBackend {
    gpu: Gpu,
    resources: resources::Cache,
    options: GpuOptions,
    timings: GpuTimings,
    last_upload: UploadReport,
}

impl GpuBackend {
    /// Opens the best adapter (a real GPU before a software one) and builds
    /// the pipelines. Fails with [`FieldError::NoAdapter`] when there is none
    /// acceptable, or [`FieldError::Device`] when a shader does not compile.
    pub fn new(options: GpuOptions) -> Result<GpuBackend, FieldError> {
        Ok(GpuBackend {
            gpu: Gpu::open(&options)?,
            resources: resources::Cache::default(),
            options,
            timings: GpuTimings::default(),
            last_upload: UploadReport::default(),
        })
    }

    /// A one-line description of the adapter, e.g. `llvmpipe (Vulkan, Cpu)`.
    pub fn adapter_name(&self) -> String {
        device::describe(&self.gpu.info)
    }

    /// Phase timings of the last call.
    pub fn last_timings(&self) -> GpuTimings {
        self.timings
    }

    /// Which inputs the last call uploaded (for the upload-if-changed test).
    #[doc(hidden)]
    pub fn last_upload(&self) -> UploadReport {
        self.last_upload
    }

    /// Buffers created since this backend was built (for the
    /// no-reallocation test).
    #[doc(hidden)]
    pub fn buffers_created(&self) -> u64 {
        self.resources.buffers_created
    }
}

impl FieldBackend for GpuBackend {
    fn name(&self) -> &str {
        "gpu"
    }

    /// Stops between tiles once `cancel` is set (a submitted tile runs to its end).
    fn compute_cancellable(
        &mut self,
        problem: &FieldProblem,
        cancel: &Cancel,
    ) -> Result<FieldSet, FieldError> {
        problem.check()?;
        cancel.check()?;
        self.gpu.check_errors()?;
        self.timings = GpuTimings::default();
        let started = Instant::now();
        let limits = self.gpu.device.limits();
        let key = tiling::size_key(problem, &limits, self.options.max_binding_bytes)?;
        let res = (self.resources).get(&self.gpu.device, &self.gpu.kernels, key)?;
        self.last_upload = call::upload(&self.gpu, res, problem)?;
        self.timings.upload = started.elapsed();
        let mut call = Call {
            gpu: &self.gpu,
            res,
            timings: &mut self.timings,
            cancel,
        };
        let (gain, sensor_tiles) = call.sensor_tiles()?;
        let (p_r, ctarget, pair_tiles) = call.tracks()?;
        let totals = call.totals()?;
        self.timings.tiles = (sensor_tiles, pair_tiles);
        self.gpu.check_errors()?;
        Ok(FieldSet {
            nx: problem.shape.nx,
            ny: problem.shape.ny,
            n_sensors: problem.sensors.len(),
            n_tracks: problem.tracks.len(),
            p_track_k: totals.p_track_k,
            area_coverage: totals.area_coverage,
            gain,
            p_r,
            ctarget,
            observation: totals.observation,
        })
    }
}
