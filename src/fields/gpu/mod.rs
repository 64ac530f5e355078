//! The GPU backend: every field in WGSL compute shaders through wgpu, giving
//! the CPU backend's numbers (within 1e-4, tested in `tests/parity.rs`).
//!
//! Which step runs where:
//! - host: building the [`FieldProblem`] (masks, line space, track cones, the
//!   hypothesis directions), packing it into the `layout` structs, and
//!   unpacking bit masks after read-back;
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

pub mod kernels;
pub mod layout;
mod resources;

pub use resources::UploadReport;

use super::cancel::Cancel;
use super::{FieldBackend, FieldError, FieldProblem, FieldSet};
use layout::{mask, LineRaw, ParamsRaw, SensorRaw, TileRaw, TrackRaw};
use resources::{Resources, SizeKey};
use std::sync::{Arc, Mutex};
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
    /// Writing inputs until the device has them.
    pub upload: Duration,
    /// Dispatches until they completed, as the host saw it.
    pub compute: Duration,
    /// Kernel time measured on the device with timestamp queries, when the
    /// adapter supports them.
    pub device_compute: Option<Duration>,
    /// Copies to the staging buffer, mapping and copying out.
    pub readback: Duration,
    /// Tiles used for sensors and for (track, sensor) pairs.
    pub tiles: (u32, u32),
}

/// wgpu compute backend. See the module docs.
pub struct GpuBackend {
    device: wgpu::Device,
    queue: wgpu::Queue,
    info: wgpu::AdapterInfo,
    kernels: kernels::Kernels,
    resources: Option<Resources>,
    errors: Arc<Mutex<Vec<String>>>,
    options: GpuOptions,
    timings: GpuTimings,
    last_upload: UploadReport,
    buffers_created: u64,
    timestamps: Option<Timestamps>,
}

/// Timestamp queries around each compute pass (adapter feature TIMESTAMP_QUERY).
struct Timestamps {
    set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    /// Nanoseconds per tick.
    period: f32,
}

/// Describes the adapters wgpu can see, best first (for `auto` and messages).
pub fn adapters() -> Vec<wgpu::AdapterInfo> {
    let instance = instance();
    let mut list: Vec<wgpu::AdapterInfo> =
        pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()))
            .iter()
            .map(|a| a.get_info())
            .collect();
    list.sort_by_key(is_software);
    list
}

/// Whether an adapter is a CPU implementation rather than a real GPU.
pub fn is_software(info: &wgpu::AdapterInfo) -> bool {
    info.device_type == wgpu::DeviceType::Cpu
}

fn instance() -> wgpu::Instance {
    wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env())
}

impl GpuBackend {
    /// Opens the best adapter (a real GPU before a software one) and builds
    /// the pipelines. Fails with [`FieldError::NoAdapter`] when there is none
    /// acceptable, or [`FieldError::Device`] when a shader does not compile.
    pub fn new(options: GpuOptions) -> Result<GpuBackend, FieldError> {
        let instance = instance();
        let mut candidates = pollster::block_on(instance.enumerate_adapters(wgpu::Backends::all()));
        candidates.sort_by_key(|a| is_software(&a.get_info()));
        let seen: Vec<String> = candidates
            .iter()
            .map(|a| describe(&a.get_info()))
            .collect::<Vec<_>>();
        let adapter = candidates
            .into_iter()
            .find(|a| options.allow_software || !is_software(&a.get_info()))
            .ok_or_else(|| {
                FieldError::NoAdapter(if seen.is_empty() {
                    "wgpu found no adapter (is a Vulkan driver installed? on Debian: \
                     apt-get install mesa-vulkan-drivers)"
                        .to_string()
                } else {
                    format!("only software adapters are present: {}", seen.join(", "))
                })
            })?;
        let info = adapter.get_info();
        let timestamp_feature = adapter.features() & wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("marcopolo"),
            required_features: timestamp_feature,
            required_limits: wgpu::Limits::default(),
            ..Default::default()
        }))
        .map_err(|e| FieldError::Device(format!("cannot open {}: {e}", describe(&info))))?;
        let errors = Arc::new(Mutex::new(Vec::new()));
        let sink = errors.clone();
        device.on_uncaptured_error(Arc::new(move |e: wgpu::Error| {
            sink.lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(e.to_string());
        }));
        let sink = errors.clone();
        device.set_device_lost_callback(move |reason, message| {
            sink.lock()
                .unwrap_or_else(|p| p.into_inner())
                .push(format!("device lost ({reason:?}): {message}"));
        });
        let scope = device.push_error_scope(wgpu::ErrorFilter::Validation);
        let kernels = kernels::Kernels::new(&device);
        if let Some(err) = pollster::block_on(scope.pop()) {
            return Err(FieldError::Device(format!(
                "shader compilation failed: {err}"
            )));
        }
        let timestamps = (!timestamp_feature.is_empty()).then(|| Timestamps {
            set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("pass timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            period: queue.get_timestamp_period(),
        });
        Ok(GpuBackend {
            timestamps,
            device,
            queue,
            info,
            kernels,
            resources: None,
            errors,
            options,
            timings: GpuTimings::default(),
            last_upload: UploadReport::default(),
            buffers_created: 0,
        })
    }

    /// The adapter in use.
    pub fn adapter_info(&self) -> &wgpu::AdapterInfo {
        &self.info
    }

    /// A one-line description of the adapter, e.g. `llvmpipe (Vulkan, cpu)`.
    pub fn adapter_name(&self) -> String {
        describe(&self.info)
    }

    /// Phase timings of the last call.
    pub fn last_timings(&self) -> GpuTimings {
        self.timings
    }

    /// Which inputs the last call uploaded.
    pub fn last_upload(&self) -> UploadReport {
        self.last_upload
    }

    /// Buffers created since this backend was built.
    pub fn buffers_created(&self) -> u64 {
        self.buffers_created
    }

    fn check_errors(&self) -> Result<(), FieldError> {
        let mut errors = self.errors.lock().unwrap_or_else(|p| p.into_inner());
        if errors.is_empty() {
            Ok(())
        } else {
            let message = errors.join("; ");
            errors.clear();
            Err(FieldError::Device(message))
        }
    }

    fn wait(&self, index: wgpu::SubmissionIndex, what: &'static str) -> Result<(), FieldError> {
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: Some(index),
                timeout: Some(self.options.timeout),
            })
            .map_err(|e| match e {
                wgpu::PollError::Timeout => FieldError::Timeout {
                    what,
                    seconds: self.options.timeout.as_secs_f64(),
                },
                other => FieldError::Device(format!("waiting for {what}: {other}")),
            })?;
        self.check_errors()
    }

    /// Copies `parts` (buffer, bytes) into the staging buffer, maps it and
    /// returns the bytes of each part.
    fn read(&mut self, parts: &[(&wgpu::Buffer, u64)]) -> Result<Vec<Vec<u8>>, FieldError> {
        let started = Instant::now();
        let res = self
            .resources
            .as_ref()
            .expect("resources exist during a call");
        let mut encoder = self.device.create_command_encoder(&Default::default());
        let mut offset = 0;
        for (buffer, bytes) in parts {
            encoder.copy_buffer_to_buffer(buffer, 0, &res.staging, offset, *bytes);
            offset += bytes;
        }
        let index = self.queue.submit([encoder.finish()]);
        self.wait(index, "read-back copy")?;
        let slice = res.staging.slice(0..offset.max(4));
        let (tx, rx) = std::sync::mpsc::channel();
        slice.map_async(wgpu::MapMode::Read, move |r| {
            let _ = tx.send(r);
        });
        self.device
            .poll(wgpu::PollType::Wait {
                submission_index: None,
                timeout: Some(self.options.timeout),
            })
            .map_err(|_| FieldError::Timeout {
                what: "read-back map",
                seconds: self.options.timeout.as_secs_f64(),
            })?;
        rx.recv_timeout(self.options.timeout)
            .map_err(|_| FieldError::Timeout {
                what: "read-back map",
                seconds: self.options.timeout.as_secs_f64(),
            })?
            .map_err(|e| FieldError::Device(format!("mapping the read-back buffer: {e}")))?;
        let out = {
            let view = slice
                .get_mapped_range()
                .map_err(|e| FieldError::Device(format!("reading the mapped buffer: {e}")))?;
            let mut out = Vec::with_capacity(parts.len());
            let mut at = 0usize;
            for (_, bytes) in parts {
                out.push(view[at..at + *bytes as usize].to_vec());
                at += *bytes as usize;
            }
            out
        };
        res.staging.unmap();
        self.timings.readback += started.elapsed();
        Ok(out)
    }

    fn dispatch(
        pass: &mut wgpu::ComputePass<'_>,
        pipeline: &wgpu::ComputePipeline,
        group: &wgpu::BindGroup,
        invocations: u32,
        z: u32,
    ) {
        let groups = invocations.div_ceil(256).max(1);
        let x = groups.min(65_535);
        pass.set_pipeline(pipeline);
        pass.set_bind_group(0, group, &[]);
        pass.dispatch_workgroups(x, groups.div_ceil(x), z.max(1));
    }

    /// Timestamp writes around a compute pass, when the adapter has them.
    fn pass_descriptor(&self) -> wgpu::ComputePassDescriptor<'_> {
        wgpu::ComputePassDescriptor {
            label: None,
            timestamp_writes: self
                .timestamps
                .as_ref()
                .map(|t| wgpu::ComputePassTimestampWrites {
                    query_set: &t.set,
                    beginning_of_pass_write_index: Some(0),
                    end_of_pass_write_index: Some(1),
                }),
        }
    }

    fn submit_compute(&mut self, mut encoder: wgpu::CommandEncoder) -> Result<(), FieldError> {
        if let Some(t) = &self.timestamps {
            encoder.resolve_query_set(&t.set, 0..2, &t.resolve, 0);
        }
        let started = Instant::now();
        let index = self.queue.submit([encoder.finish()]);
        self.wait(index, "field kernels")?;
        self.timings.compute += started.elapsed();
        if let Some(t) = &self.timestamps {
            let (resolve, period) = (t.resolve.clone(), t.period);
            let readback = self.timings.readback;
            let bytes = self.read(&[(&resolve, 16)])?;
            self.timings.readback = readback; // not part of the fields' read-back
            let ticks: &[u64] = bytemuck::cast_slice(&bytes[0]);
            let nanos = ticks[1].saturating_sub(ticks[0]) as f64 * period as f64;
            let total = self.timings.device_compute.unwrap_or_default()
                + Duration::from_nanos(nanos as u64);
            self.timings.device_compute = Some(total);
        }
        Ok(())
    }
}

fn describe(info: &wgpu::AdapterInfo) -> String {
    format!("{} ({:?}, {:?})", info.name, info.backend, info.device_type)
}

fn pack_masks(problem: &FieldProblem) -> Vec<u32> {
    let bit = |on: u8, bit: u32| if on != 0 { bit } else { 0 };
    (0..problem.shape.len())
        .map(|i| {
            bit(problem.free[0][i], mask::FREE_UGV)
                | bit(problem.free[1][i], mask::FREE_UAV)
                | bit(problem.inside[i], mask::INSIDE)
                | bit(problem.target_free[i], mask::TARGET)
        })
        .collect()
}

fn unpack_bits(words: &[u8], rows: usize, cells: usize) -> Vec<u8> {
    let words: &[u32] = bytemuck::cast_slice(words);
    let per_row = cells.div_ceil(32);
    let mut out = Vec::with_capacity(rows * cells);
    for r in 0..rows {
        let row = &words[r * per_row..(r + 1) * per_row];
        out.extend((0..cells).map(|c| ((row[c / 32] >> (c % 32)) & 1) as u8));
    }
    out
}

fn f32s(bytes: &[u8]) -> Vec<f32> {
    bytemuck::pod_collect_to_vec(bytes)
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
        self.check_errors()?;
        self.timings = GpuTimings::default();
        let started = Instant::now();
        let cells = problem.shape.len();
        let n_sensors = problem.sensors.len();
        let n_tracks = problem.tracks.len();
        let limits = self.device.limits();
        let max_binding = self
            .options
            .max_binding_bytes
            .unwrap_or(limits.max_storage_buffer_binding_size)
            .min(limits.max_storage_buffer_binding_size)
            .min(limits.max_buffer_size);
        let max_z = limits.max_compute_workgroups_per_dimension as u64;
        let (theta, rho) = (problem.lines.n_theta as u64, problem.lines.n_rho as u64);
        let per_sensor = (theta * (rho + 1) * 4).max(cells as u64 * 4);
        let per_pair = cells as u64 * 4;
        let too_large = |what: &'static str, bytes: u64| FieldError::TooLarge {
            what,
            bytes,
            limit: max_binding,
        };
        if per_sensor > max_binding {
            return Err(too_large(
                "one sensor's prefix table or gain field",
                per_sensor,
            ));
        }
        if theta * rho * 4 > max_binding {
            return Err(too_large("the line-depth table", theta * rho * 4));
        }
        let words = cells.div_ceil(32) as u64;
        if n_sensors as u64 * words * 4 > max_binding {
            return Err(too_large(
                "the observation bit masks",
                n_sensors as u64 * words * 4,
            ));
        }
        let sensor_tile = (max_binding / per_sensor)
            .min(n_sensors as u64)
            .min(max_z)
            .max(1) as u32;
        let pairs = (n_tracks * n_sensors) as u64;
        let pair_tile = (max_binding / (per_pair + words * 4))
            .min(pairs.max(1))
            .min(max_z)
            .max(1) as u32;
        let key = SizeKey {
            cells: cells as u32,
            n_theta: problem.lines.n_theta,
            n_rho: problem.lines.n_rho,
            n_sensors: n_sensors as u32,
            n_tracks: n_tracks as u32,
            n_angles: problem.cone.n_angles,
            has_weights: problem.lines.weights.is_some(),
            sensor_tile,
            pair_tile,
        };
        if self.resources.as_ref().map(|r| r.key) != Some(key) {
            let scope = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
            let res = Resources::new(&self.device, &self.kernels, key);
            if let Some(err) = pollster::block_on(scope.pop()) {
                return Err(FieldError::Device(format!(
                    "allocating field buffers: {err}"
                )));
            }
            self.buffers_created += res.buffers_created;
            self.resources = Some(res);
        }

        // ---- upload ----
        let shape = problem.cone_shape(1.0);
        let params = ParamsRaw {
            origin: problem.shape.origin.to_array(),
            centre: problem.lines.centre.to_array(),
            cell: problem.shape.cell,
            radius: problem.lines.radius,
            inv_step: problem.lines.inv_step,
            total_weight: problem.lines.total_weight as f32,
            nx: problem.shape.nx as u32,
            ny: problem.shape.ny as u32,
            n_theta: problem.lines.n_theta,
            n_rho: problem.lines.n_rho,
            k: problem.k,
            n_sensors: n_sensors as u32,
            n_tracks: n_tracks as u32,
            has_weights: problem.lines.weights.is_some() as u32,
            epsilon: problem.epsilon,
            tan_half_angle: problem.cone.half_angle.tan(),
            apex_half_width: problem.cone.apex_half_width.unwrap_or(0.0),
            n_offsets: problem.cone.n_offsets,
            n_angles: problem.cone.n_angles,
            cells: cells as u32,
            words: words as u32,
            _pad0: 0,
        };
        let lines: Vec<LineRaw> = (0..problem.lines.n_theta as usize)
            .map(|a| LineRaw {
                cos: problem.lines.cos[a],
                sin: problem.lines.sin[a],
                first: problem.lines.meets[a][0],
                end: problem.lines.meets[a][1],
            })
            .collect();
        let sensors: Vec<SensorRaw> = problem
            .sensors
            .iter()
            .map(|s| SensorRaw {
                position: s.position.to_array(),
                radius: s.radius,
                kind: s.kind.index() as u32,
            })
            .collect();
        let tracks: Vec<TrackRaw> = problem
            .tracks
            .iter()
            .map(|t| TrackRaw {
                origin: t.origin.to_array(),
                axis: t.axis.to_array(),
                partial: t.partial as u32,
                _pad0: 0,
                _pad1: 0,
                _pad2: 0,
            })
            .collect();
        // The CPU evaluates these same f32 values (ConeShape::p_r).
        let directions: Vec<[f32; 2]> = (0..problem.cone.n_angles)
            .map(|m| {
                let (_, delta) = shape.hypothesis(0, m);
                [-delta.sin(), delta.cos()]
            })
            .collect();
        let weights = problem.lines.weights.clone().unwrap_or_default();
        let masks = pack_masks(problem);
        let res = self.resources.as_mut().expect("just built");
        self.last_upload = res.upload(
            &self.queue,
            params,
            lines,
            weights,
            sensors,
            masks,
            tracks,
            directions,
        );
        let index = self.queue.submit([]);
        self.wait(index, "upload")?;
        self.timings.upload = started.elapsed();

        // ---- sensors: depth, area, then per tile tables, finalize and gain ----
        let mut gain = Vec::with_capacity(n_sensors * cells);
        let mut tiles = (0u32, 0u32);
        let mut offset = 0u32;
        while (offset as usize) < n_sensors {
            cancel.check()?;
            let len = sensor_tile.min(n_sensors as u32 - offset);
            let res = self.resources.as_ref().expect("built");
            self.queue.write_buffer(
                &res.sensor_tile,
                0,
                bytemuck::bytes_of(&TileRaw::new(offset, len)),
            );
            let mut encoder = self.device.create_command_encoder(&Default::default());
            if offset == 0 {
                encoder.clear_buffer(&res.observation, 0, None);
                encoder.clear_buffer(&res.counters, 0, None);
            }
            {
                let mut pass = encoder.begin_compute_pass(&self.pass_descriptor());
                let k = &self.kernels;
                let g = &res.groups;
                if offset == 0 {
                    Self::dispatch(&mut pass, &k.depth, &g.depth, (theta * rho) as u32, 1);
                    Self::dispatch(&mut pass, &k.area, &g.area, cells as u32, 1);
                }
                Self::dispatch(&mut pass, &k.tables, &g.tables, len * theta as u32, 1);
                Self::dispatch(&mut pass, &k.finalize, &g.finalize, len, 1);
                Self::dispatch(&mut pass, &k.gain, &g.gain, cells as u32, len);
            }
            self.submit_compute(encoder)?;
            let gain_buffer = self.resources.as_ref().expect("built").gain.clone();
            let bytes = self.read(&[(&gain_buffer, len as u64 * cells as u64 * 4)])?;
            gain.extend(f32s(&bytes[0]));
            offset += len;
            tiles.0 += 1;
        }

        // ---- (track, sensor) pairs: P_R, C-target and observation bits ----
        let mut p_r = Vec::with_capacity(n_tracks * n_sensors * cells);
        let mut ctarget = Vec::with_capacity(n_tracks * n_sensors * cells);
        let mut offset = 0u32;
        while (offset as u64) < pairs {
            cancel.check()?;
            let len = pair_tile.min(pairs as u32 - offset);
            let res = self.resources.as_ref().expect("built");
            self.queue.write_buffer(
                &res.pair_tile,
                0,
                bytemuck::bytes_of(&TileRaw::new(offset, len)),
            );
            let mut encoder = self.device.create_command_encoder(&Default::default());
            encoder.clear_buffer(&res.ctarget, 0, None);
            {
                let mut pass = encoder.begin_compute_pass(&self.pass_descriptor());
                Self::dispatch(
                    &mut pass,
                    &self.kernels.track,
                    &res.groups.track,
                    cells as u32,
                    len,
                );
            }
            let (p_r_buffer, ct_buffer) = (res.p_r.clone(), res.ctarget.clone());
            self.submit_compute(encoder)?;
            let bytes = self.read(&[
                (&p_r_buffer, len as u64 * cells as u64 * 4),
                (&ct_buffer, len as u64 * words * 4),
            ])?;
            p_r.extend(f32s(&bytes[0]));
            ctarget.extend(unpack_bits(&bytes[1], len as usize, cells));
            offset += len;
            tiles.1 += 1;
        }

        // ---- scalars and observation bits ----
        let res = self.resources.as_ref().expect("built");
        let (obs_buffer, counters, scalars) = (
            res.observation.clone(),
            res.counters.clone(),
            res.scalars.clone(),
        );
        let bytes = self.read(&[
            (&obs_buffer, n_sensors as u64 * words * 4),
            (&counters, 8),
            (&scalars, 16),
        ])?;
        let observation = unpack_bits(&bytes[0], n_sensors, cells);
        let counts: &[u32] = bytemuck::cast_slice(&bytes[1]);
        let p_track_k = f32s(&bytes[2])[0] as f64;
        let area_coverage = if counts[0] == 0 {
            0.0
        } else {
            counts[1] as f64 / counts[0] as f64
        };
        self.timings.tiles = tiles;
        self.check_errors()?;
        Ok(FieldSet {
            nx: problem.shape.nx,
            ny: problem.shape.ny,
            n_sensors,
            n_tracks,
            p_track_k,
            area_coverage,
            gain,
            p_r,
            ctarget,
            observation,
        })
    }
}
