//! One evaluation on the device, phase by phase: upload the inputs, then per
//! submission one sensor tile (line tables and gains) and one plane tile (the
//! P_R hit counts and C-target bits of (track, distinct radius) planes), each
//! copied into its place in the staging buffer, and after the last one the
//! area counters and P_S^k.
//!
//! When nothing needs tiling (the usual case on a real GPU) a call is one
//! submission and one wait: the upload rides on it (queued writes are applied
//! before the next submission), the timestamp resolve and every read-back copy
//! are in the same command buffer, and the staging buffer is mapped once.
//! With timestamp queries each kernel has its own compute pass, timed at its
//! start and end; without, one pass holds every dispatch.
//! With tiles there is one submission and one wait per tile pair, and
//! cancellation is checked before each. Read-back lands in the output `Vec`s
//! in one copy; no phase allocates device memory (that is `resources.rs`) or
//! decides tile sizes (`tiling.rs`).

use super::cost::Kernel;
use super::device::{Gpu, RESOLVE_STRIDE, TICKS_BYTES};
use super::inputs::{Inputs, Radii};
use super::kernels::WORKGROUP_SIZE;
use super::layout::TileRaw;
use super::resources::{bytes, Resources, UploadReport, COUNTERS, SCALARS};
use super::timings::GpuTimings;
use crate::fields::cancel::Cancel;
use crate::fields::{FieldError, FieldProblem};
use std::time::{Duration, Instant};

/// Queues the inputs of `problem` that changed; the next submission applies them.
pub(super) fn upload(
    gpu: &Gpu,
    res: &mut Resources,
    problem: &FieldProblem,
    radii: &Radii,
) -> UploadReport {
    res.upload(&gpu.queue, Inputs::pack(problem, radii))
}

/// Everything a call reads back, compact: the host expands the planes.
pub(super) struct Readback {
    /// `[sensor][cell]` gains, NaN where not free.
    pub gain: Vec<f32>,
    /// Hit counts, `[plane][hit word]`, plane = track · n_radii + radius index.
    pub hits: Vec<u32>,
    /// C-target bits, `[plane][word]`.
    pub ctarget: Vec<u32>,
    /// P_S^k of the current placement.
    pub p_track_k: f64,
    /// Share of target-free cells inside some sensor's disc.
    pub area_coverage: f64,
}

/// The device work of one call after the upload, on buffers that exist.
pub(super) struct Call<'a> {
    pub gpu: &'a Gpu,
    pub res: &'a Resources,
    pub timings: &'a mut GpuTimings,
    pub cancel: &'a Cancel,
}

/// The part of one submission a tile covers, as (offset, len).
type Part = Option<(u32, u32)>;

impl Call<'_> {
    /// Every kernel for `n_sensors` sensors and `n_planes` (track, radius)
    /// planes, tile pair by tile pair, and the read-back. Returns the outputs
    /// and the tiles used for sensors and for planes.
    pub fn run(
        &mut self,
        n_sensors: u32,
        n_planes: u32,
    ) -> Result<(Readback, (u32, u32)), FieldError> {
        let key = self.res.key;
        let (cells, hit_words, words) = (
            key.cells as usize,
            key.hit_words() as usize,
            key.words() as usize,
        );
        let sensor_tiles = n_sensors.div_ceil(key.sensor_tile);
        let plane_tiles = n_planes.div_ceil(key.plane_tile);
        let mut out = Readback {
            gain: Vec::with_capacity(n_sensors as usize * cells),
            hits: Vec::with_capacity(n_planes as usize * hit_words),
            ctarget: Vec::with_capacity(n_planes as usize * words),
            p_track_k: 0.0,
            area_coverage: 0.0,
        };
        let submissions = sensor_tiles.max(plane_tiles).max(1);
        for g in 0..submissions {
            self.cancel.check()?;
            let part = |tile: u32, n: u32| {
                let offset = g * tile;
                (offset < n).then(|| (offset, tile.min(n - offset)))
            };
            let sensors = part(key.sensor_tile, n_sensors);
            let planes = part(key.plane_tile, n_planes);
            let last = g + 1 == submissions;
            let (encoder, ran) = self.encode(g == 0, sensors, planes, last);
            self.submit_and_read(encoder, &ran, sensors, planes, last, &mut out)?;
        }
        Ok((out, (sensor_tiles, plane_tiles)))
    }

    /// Encodes one submission: on the first, the line depths and area counters;
    /// the sensor tile's tables and gains; the plane tile's track kernel; the
    /// copies of their outputs (and, on the last, of the counters and
    /// scalars) into the staging buffer.
    /// Returns the encoder and the kernels it dispatches, in order.
    fn encode(
        &self,
        first: bool,
        sensors: Part,
        planes: Part,
        last: bool,
    ) -> (wgpu::CommandEncoder, Vec<Kernel>) {
        let (gpu, b) = (self.gpu, &self.res.buffers);
        for (part, tile_buffer) in [(sensors, &b.sensor_tile), (planes, &b.plane_tile)] {
            if let Some((offset, len)) = part {
                let tile = TileRaw::new(offset, len);
                gpu.queue
                    .write_buffer(tile_buffer, 0, bytemuck::bytes_of(&tile));
            }
        }
        let mut encoder = gpu.device.create_command_encoder(&Default::default());
        if first {
            encoder.clear_buffer(&b.counters, 0, None);
        }
        if planes.is_some() {
            encoder.clear_buffer(&b.hits, 0, None);
            encoder.clear_buffer(&b.ctarget, 0, None);
        }
        let dispatches = self.dispatches(first, sensors, planes);
        self.encode_passes(&mut encoder, &dispatches);
        self.encode_copies(&mut encoder, sensors, planes, last);
        let ran: Vec<Kernel> = dispatches.iter().map(|d| d.0).collect();
        self.encode_timestamps(&mut encoder, &ran);
        (encoder, ran)
    }

    /// The kernels one submission runs, in order, with their pipelines,
    /// bind groups and sizes (invocations along x, tile length along z).
    fn dispatches(&self, first: bool, sensors: Part, planes: Part) -> Vec<Dispatch<'_>> {
        let (key, k, g) = (self.res.key, &self.gpu.kernels, &self.res.groups);
        let mut out: Vec<Dispatch<'_>> = Vec::with_capacity(Kernel::ALL.len());
        if first {
            let lines = key.n_theta * key.n_rho;
            out.push((Kernel::Depth, &k.depth, &g.depth, lines, 1));
            out.push((Kernel::Area, &k.area, &g.area, key.cells, 1));
        }
        if let Some((_, len)) = sensors {
            let rows = len * key.n_theta;
            out.push((Kernel::Tables, &k.tables, &g.tables, rows, 1));
            out.push((Kernel::Finalize, &k.finalize, &g.finalize, len, 1));
            out.push((Kernel::Gain, &k.gain, &g.gain, key.cells, len));
        }
        if let Some((_, len)) = planes {
            out.push((Kernel::Track, &k.track, &g.track, key.cells, len));
        }
        out
    }

    /// With timestamps, one pass per kernel (timestamps at its start and
    /// end); without, all in one pass.
    fn encode_passes(&self, encoder: &mut wgpu::CommandEncoder, dispatches: &[Dispatch<'_>]) {
        let gpu = self.gpu;
        if gpu.timestamps.is_some() {
            for &(kernel, pipeline, group, invocations, z) in dispatches {
                let mut pass = encoder.begin_compute_pass(&gpu.pass_descriptor(Some(kernel)));
                dispatch(&mut pass, pipeline, group, invocations, z);
            }
        } else {
            let mut pass = encoder.begin_compute_pass(&gpu.pass_descriptor(None));
            for &(_, pipeline, group, invocations, z) in dispatches {
                dispatch(&mut pass, pipeline, group, invocations, z);
            }
        }
    }

    /// The copies of this submission's outputs into the staging buffer (and,
    /// on the last, of the counters and scalars).
    fn encode_copies(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        sensors: Part,
        planes: Part,
        last: bool,
    ) {
        let (key, b) = (self.res.key, &self.res.buffers);
        let (at, staging, cells) = (key.staging(), &b.staging, key.cells as u64);
        let mut copy = |from: &wgpu::Buffer, to: u64, size: u64| {
            encoder.copy_buffer_to_buffer(from, 0, staging, to, size);
        };
        if let Some((_, len)) = sensors {
            copy(&b.gain, 0, bytes::<f32>(len as u64 * cells));
        }
        if let Some((_, len)) = planes {
            let (hits, bits) = (key.hit_words() as u64, key.words() as u64);
            copy(&b.hits, at.hits_at, bytes::<u32>(len as u64 * hits));
            copy(&b.ctarget, at.ctarget_at, bytes::<u32>(len as u64 * bits));
        }
        if last {
            copy(&b.counters, at.counters_at, bytes::<u32>(COUNTERS));
            copy(&b.scalars, at.scalars_at, bytes::<f32>(SCALARS));
        }
    }

    /// Resolves only the queries this submission wrote: kernel i's pair
    /// lands at i · RESOLVE_STRIDE, then at i · TICKS_BYTES in the staging
    /// buffer.
    fn encode_timestamps(&self, encoder: &mut wgpu::CommandEncoder, ran: &[Kernel]) {
        let Some(t) = &self.gpu.timestamps else {
            return;
        };
        let at = self.res.key.staging();
        for kernel in ran {
            let i = kernel.index() as u64;
            let queries = 2 * i as u32..2 * i as u32 + 2;
            encoder.resolve_query_set(&t.set, queries, &t.resolve, i * RESOLVE_STRIDE);
            encoder.copy_buffer_to_buffer(
                &t.resolve,
                i * RESOLVE_STRIDE,
                &self.res.buffers.staging,
                at.timestamps_at + i * TICKS_BYTES,
                TICKS_BYTES,
            );
        }
    }

    /// Submits, waits once (the map of the staging buffer completes with the
    /// submission) and appends this submission's outputs to `out`, and the
    /// device times of the kernels it `ran` to the timings.
    fn submit_and_read(
        &mut self,
        encoder: wgpu::CommandEncoder,
        ran: &[Kernel],
        sensors: Part,
        planes: Part,
        last: bool,
        out: &mut Readback,
    ) -> Result<(), FieldError> {
        let (gpu, key) = (self.gpu, self.res.key);
        let at = key.staging();
        let staging = &self.res.buffers.staging;
        let started = Instant::now();
        let index = gpu.queue.submit([encoder.finish()]);
        let slice = staging.slice(..);
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        gpu.wait(index, "field kernels")?;
        self.timings.compute += started.elapsed();
        let started = Instant::now();
        rx.recv_timeout(gpu.timeout)
            .map_err(|_| gpu.timed_out("read-back map"))?
            .map_err(|e| FieldError::Device(format!("mapping the read-back buffer: {e}")))?;
        {
            let view = slice
                .get_mapped_range()
                .map_err(|e| FieldError::Device(format!("reading the mapped buffer: {e}")))?;
            let mut read = |from: u64, bytes: u64| {
                self.timings.readback_bytes += bytes;
                &view[from as usize..(from + bytes) as usize]
            };
            if let Some((_, len)) = sensors {
                extend_pod(
                    &mut out.gain,
                    read(0, bytes::<f32>(len as u64 * key.cells as u64)),
                );
            }
            if let Some((_, len)) = planes {
                let (hits, bits) = (key.hit_words() as u64, key.words() as u64);
                extend_pod(
                    &mut out.hits,
                    read(at.hits_at, bytes::<u32>(len as u64 * hits)),
                );
                extend_pod(
                    &mut out.ctarget,
                    read(at.ctarget_at, bytes::<u32>(len as u64 * bits)),
                );
            }
            if last {
                let mut counts = Vec::<u32>::new();
                extend_pod(&mut counts, read(at.counters_at, bytes::<u32>(COUNTERS)));
                let mut scalars = Vec::<f32>::new();
                extend_pod(&mut scalars, read(at.scalars_at, bytes::<f32>(SCALARS)));
                out.area_coverage = if counts[0] == 0 {
                    0.0
                } else {
                    counts[1] as f64 / counts[0] as f64
                };
                out.p_track_k = scalars[0] as f64;
            }
            if let Some(t) = &gpu.timestamps {
                let mut kernels = (self.timings.kernels)
                    .unwrap_or(Kernel::ALL.map(|kernel| (kernel, Duration::ZERO)));
                for kernel in ran {
                    let from = (at.timestamps_at + kernel.index() as u64 * TICKS_BYTES) as usize;
                    let mut ticks = Vec::<u64>::new();
                    extend_pod(&mut ticks, &view[from..from + TICKS_BYTES as usize]);
                    let nanos = ticks[1].saturating_sub(ticks[0]) as f64 * t.period as f64;
                    kernels[kernel.index()].1 += Duration::from_nanos(nanos as u64);
                }
                self.timings.kernels = Some(kernels);
                self.timings.device_compute = Some(kernels.iter().map(|(_, d)| *d).sum());
            }
        }
        staging.unmap();
        self.timings.readback += started.elapsed();
        Ok(())
    }
}

/// Appends the values in `bytes` to `out`: one copy, straight from the
/// mapping (a reinterpretation when aligned, as mapped ranges are).
fn extend_pod<T: bytemuck::Pod>(out: &mut Vec<T>, bytes: &[u8]) {
    match bytemuck::try_cast_slice::<u8, T>(bytes) {
        Ok(values) => out.extend_from_slice(values),
        Err(_) => {
            out.extend((bytes.chunks_exact(size_of::<T>())).map(bytemuck::pod_read_unaligned::<T>))
        }
    }
}

/// Dispatches enough workgroups for `invocations` in x (spread over y past
/// the 65 535 groups one dimension allows; `flat_index` in common.wgsl undoes
/// One kernel to dispatch: its pipeline, bind group, invocations along x and
/// the tile length along z.
type Dispatch<'a> = (
    Kernel,
    &'a wgpu::ComputePipeline,
    &'a wgpu::BindGroup,
    u32,
    u32,
);

/// it) and `z` slices.
fn dispatch(
    pass: &mut wgpu::ComputePass<'_>,
    pipeline: &wgpu::ComputePipeline,
    group: &wgpu::BindGroup,
    invocations: u32,
    z: u32,
) {
    let groups = invocations.div_ceil(WORKGROUP_SIZE).max(1);
    let x = groups.min(65_535);
    pass.set_pipeline(pipeline);
    pass.set_bind_group(0, group, &[]);
    pass.dispatch_workgroups(x, groups.div_ceil(x), z.max(1));
}
