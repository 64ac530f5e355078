//! The GPU backend: every field in WGSL compute shaders through wgpu, giving
//! the CPU backend's numbers (gains and P_S^k within 1e-4, masks and P_R
//! exactly; tested in `tests/parity.rs`).
//!
//! Which step runs where:
//! - host: building the [`FieldProblem`] (masks, line space, track cones, the
//!   hypothesis directions and offsets, the distinct radii), packing it into
//!   the `layout` structs (`inputs.rs`), and expanding the per-(track, radius)
//!   planes into the per-(track, sensor) outputs (`expand.rs`: P_R from hit
//!   counts, NaN by kind, C-target bits, observation cells);
//! - device: line depth counts (`depth.wgsl`), the per-(sensor, θ)
//!   excluded-depth prefix sums and base sums (`tables.wgsl`, `finalize.wgsl`),
//!   every (sensor, cell) gain in one dispatch (`gain.wgsl`), P_R hit counts
//!   and C-target bits per (track, distinct radius, cell) (`track.wgsl`: they
//!   depend on a sensor only through its radius, as the CPU backend uses too)
//!   and area coverage (`area.wgsl`).
//!
//! Exact edges: a GPU compiler may fuse `a·b + c` into one FMA, which the CPU
//! never does. Every product that decides a window, cone or disc edge passes
//! through `rounded` (common.wgsl) first, so it is rounded as on the CPU.
//!
//! The device is opened with the adapter's limits (buffers capped at 1 GiB).
//! When the prefix tables or an output would exceed the storage-binding
//! limit, sensors and planes are processed in tiles; each submission carries
//! one sensor tile and one plane tile and ends in one wait and one map of the
//! staging buffer, so an untiled call is one submission and one wait, and
//! cancellation is checked between submissions. The device, pipelines and
//! buffers persist across calls; buffers are sized by capacities (powers of
//! two of the sensor, track and radius counts), so a call that fits them
//! re-uploads only the inputs that changed and allocates nothing.
//!
//! Modules: `device` (adapter, limits, device, kernels' lifetime), `kernels`
//! (the pipelines and the shared workgroup size), `layout` (the WGSL struct
//! mirrors), `inputs` (packing a problem), `tiling` (capacities and tile sizes
//! under the binding limit), `resources` (sized buffers, bind groups, the
//! staging layout), `call` (one evaluation, submission by submission),
//! `expand` (planes to outputs on the host), `cost` (a model of each
//! kernel's bytes and lookups, for `bench fields`), `options` (how the
//! backend chooses its device), `timings` (what a call measured). This file holds the backend type
//! and the order of the phases.

mod call;
pub mod cost;
mod device;
mod expand;
mod inputs;
#[doc(hidden)]
pub mod kernels;
#[doc(hidden)]
pub mod layout;
mod options;
mod resources;
mod tiling;
mod timings;

pub use cost::Kernel;
pub use device::{adapters, is_software};
pub use options::GpuOptions;
pub use resources::UploadReport;
pub use timings::GpuTimings;

use super::cancel::Cancel;
use super::{FieldBackend, FieldError, FieldProblem, FieldSet};
use call::Call;
use device::Gpu;
use inputs::Radii;
use std::time::Instant;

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

    /// The adapter this backend opened (name, vendor, driver, backend).
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.gpu.info
    }

    /// The limits the device was opened with (the adapter's, with buffers
    /// capped at 1 GiB), which size the tiles.
    pub fn device_limits(&self) -> wgpu::Limits {
        self.gpu.device.limits()
    }

    /// Whether kernel times come from device timestamps.
    pub fn has_timestamps(&self) -> bool {
        self.gpu.timestamps.is_some()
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

    /// Stops between submissions once `cancel` is set (a submitted one runs
    /// to its end; an untiled call is one submission).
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
        let radii = Radii::of(problem);
        let limits = self.gpu.device.limits();
        let max_binding = self.options.max_binding_bytes;
        let key = tiling::size_key(problem, radii.values.len(), &limits, max_binding)?;
        let res = (self.resources).get(&self.gpu.device, &self.gpu.kernels, key)?;
        let key = res.key;
        self.last_upload = call::upload(&self.gpu, res, problem, &radii);
        self.timings.upload = started.elapsed();
        let mut call = Call {
            gpu: &self.gpu,
            res,
            timings: &mut self.timings,
            cancel,
        };
        let n_planes = (problem.tracks.len() * radii.values.len()) as u32;
        let (out, tiles) = call.run(problem.sensors.len() as u32, n_planes)?;
        self.timings.tiles = tiles;
        self.gpu.check_errors()?;
        let started = Instant::now();
        let tracks = expand::track_fields(problem, &radii, key, &out.hits, &out.ctarget);
        self.timings.readback += started.elapsed();
        Ok(FieldSet {
            nx: problem.shape.nx,
            ny: problem.shape.ny,
            n_sensors: problem.sensors.len(),
            n_tracks: problem.tracks.len(),
            p_track_k: out.p_track_k,
            area_coverage: out.area_coverage,
            gain: out.gain,
            p_r: tracks.p_r,
            ctarget: tracks.ctarget,
            observation: tracks.observation,
        })
    }
}
