//! The device buffers and bind groups of one problem size, built once and
//! reused while the size stays the same; uploads skip data that did not change.

use super::kernels::Kernels;
use super::layout::{LineRaw, ParamsRaw, SensorRaw, TrackRaw};

/// What fixes the buffer sizes. A call with the same key reuses everything.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct SizeKey {
    pub cells: u32,
    pub n_theta: u32,
    pub n_rho: u32,
    pub n_sensors: u32,
    pub n_tracks: u32,
    pub n_angles: u32,
    pub has_weights: bool,
    pub sensor_tile: u32,
    pub pair_tile: u32,
}

impl SizeKey {
    pub fn words(&self) -> u32 {
        self.cells.div_ceil(32)
    }
}

/// Host copies of what was last uploaded, to skip unchanged data.
#[derive(Default)]
struct Uploaded {
    params: Option<ParamsRaw>,
    lines: Vec<LineRaw>,
    weights: Vec<f32>,
    sensors: Vec<SensorRaw>,
    masks: Vec<u32>,
    tracks: Vec<TrackRaw>,
    directions: Vec<[f32; 2]>,
}

/// Which inputs the last call actually uploaded.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UploadReport {
    /// Per-call constants.
    pub params: bool,
    /// Line space (angles, meets ranges).
    pub lines: bool,
    /// Line weights.
    pub weights: bool,
    /// Sensor discs.
    pub sensors: bool,
    /// Cell masks.
    pub masks: bool,
    /// Track cones.
    pub tracks: bool,
    /// Hypothesis directions.
    pub directions: bool,
}

pub(super) struct Resources {
    pub key: SizeKey,
    pub params: wgpu::Buffer,
    pub sensor_tile: wgpu::Buffer,
    pub pair_tile: wgpu::Buffer,
    lines: wgpu::Buffer,
    weights: wgpu::Buffer,
    sensors: wgpu::Buffer,
    masks: wgpu::Buffer,
    tracks: wgpu::Buffer,
    directions: wgpu::Buffer,
    pub scalars: wgpu::Buffer,
    pub gain: wgpu::Buffer,
    pub p_r: wgpu::Buffer,
    pub ctarget: wgpu::Buffer,
    pub observation: wgpu::Buffer,
    pub counters: wgpu::Buffer,
    pub staging: wgpu::Buffer,
    pub groups: BindGroups,
    uploaded: Uploaded,
    /// Buffers created for this set (for the no-reallocation test).
    pub buffers_created: u64,
}

pub(super) struct BindGroups {
    pub depth: wgpu::BindGroup,
    pub tables: wgpu::BindGroup,
    pub finalize: wgpu::BindGroup,
    pub gain: wgpu::BindGroup,
    pub track: wgpu::BindGroup,
    pub area: wgpu::BindGroup,
}

impl Resources {
    pub fn new(device: &wgpu::Device, kernels: &Kernels, key: SizeKey) -> Resources {
        use wgpu::BufferUsages as U;
        let mut created = 0u64;
        let mut buffer = |label: &str, size: u64, usage: U| {
            created += 1;
            device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                // Bindings may not be empty; keep sizes 4-byte aligned.
                size: size.max(16).next_multiple_of(4),
                usage,
                mapped_at_creation: false,
            })
        };
        let input = U::STORAGE | U::COPY_DST;
        let work = U::STORAGE;
        let output = U::STORAGE | U::COPY_SRC | U::COPY_DST;
        let (cells, theta, rho) = (key.cells as u64, key.n_theta as u64, key.n_rho as u64);
        let (st, pt) = (key.sensor_tile as u64, key.pair_tile as u64);
        let words = key.words() as u64;
        let params = buffer(
            "params",
            std::mem::size_of::<ParamsRaw>() as u64,
            U::UNIFORM | U::COPY_DST,
        );
        let sensor_tile = buffer("sensor tile", 16, U::UNIFORM | U::COPY_DST);
        let pair_tile = buffer("pair tile", 16, U::UNIFORM | U::COPY_DST);
        let lines = buffer("lines", theta * 16, input);
        let weights = buffer(
            "weights",
            if key.has_weights { theta * rho * 4 } else { 4 },
            input,
        );
        let sensors = buffer("sensors", key.n_sensors as u64 * 16, input);
        let masks = buffer("masks", cells * 4, input);
        let tracks = buffer("tracks", key.n_tracks.max(1) as u64 * 32, input);
        let directions = buffer("directions", key.n_angles.max(1) as u64 * 8, input);
        let depth = buffer("depth", theta * rho * 4, work);
        let prefix = buffer("prefix", st * theta * (rho + 1) * 4, work);
        let partial_base = buffer("partial base", st * theta * 4, work);
        let covered = buffer("covered", theta * 4, work);
        let base = buffer("base", st * 4, work);
        let scalars = buffer("scalars", 16, output);
        let gain = buffer("gain", st * cells * 4, output);
        let p_r = buffer("p_r", pt * cells * 4, output);
        let ctarget = buffer("ctarget", pt * words * 4, output);
        let observation = buffer("observation", key.n_sensors as u64 * words * 4, output);
        let counters = buffer("counters", 8, output);
        let staging_size = (st * cells * 4)
            .max(pt * cells * 4 + pt * words * 4)
            .max(key.n_sensors as u64 * words * 4 + 32)
            .next_multiple_of(4);
        let staging = buffer("staging", staging_size, U::MAP_READ | U::COPY_DST);
        let group = |kernel: &wgpu::ComputePipeline, label: &str, bufs: &[&wgpu::Buffer]| {
            let entries: Vec<wgpu::BindGroupEntry> = bufs
                .iter()
                .enumerate()
                .map(|(i, b)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource: b.as_entire_binding(),
                })
                .collect();
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &kernel.get_bind_group_layout(0),
                entries: &entries,
            })
        };
        let groups = BindGroups {
            depth: group(
                &kernels.depth,
                "depth",
                &[&params, &lines, &sensors, &depth],
            ),
            tables: group(
                &kernels.tables,
                "tables",
                &[
                    &params,
                    &sensor_tile,
                    &lines,
                    &weights,
                    &sensors,
                    &depth,
                    &prefix,
                    &partial_base,
                    &covered,
                ],
            ),
            finalize: group(
                &kernels.finalize,
                "finalize",
                &[
                    &params,
                    &sensor_tile,
                    &partial_base,
                    &covered,
                    &base,
                    &scalars,
                ],
            ),
            gain: group(
                &kernels.gain,
                "gain",
                &[
                    &params,
                    &sensor_tile,
                    &lines,
                    &sensors,
                    &masks,
                    &prefix,
                    &base,
                    &scalars,
                    &gain,
                ],
            ),
            track: group(
                &kernels.track,
                "track",
                &[
                    &params,
                    &pair_tile,
                    &sensors,
                    &masks,
                    &tracks,
                    &directions,
                    &p_r,
                    &ctarget,
                    &observation,
                ],
            ),
            area: group(
                &kernels.area,
                "area",
                &[&params, &sensors, &masks, &counters],
            ),
        };
        Resources {
            key,
            params,
            sensor_tile,
            pair_tile,
            lines,
            weights,
            sensors,
            masks,
            tracks,
            directions,
            scalars,
            gain,
            p_r,
            ctarget,
            observation,
            counters,
            staging,
            groups,
            uploaded: Uploaded::default(),
            buffers_created: created,
        }
    }

    /// Writes every input that differs from what the device already holds.
    #[allow(clippy::too_many_arguments)]
    pub fn upload(
        &mut self,
        queue: &wgpu::Queue,
        params: ParamsRaw,
        lines: Vec<LineRaw>,
        weights: Vec<f32>,
        sensors: Vec<SensorRaw>,
        masks: Vec<u32>,
        tracks: Vec<TrackRaw>,
        directions: Vec<[f32; 2]>,
    ) -> UploadReport {
        let mut report = UploadReport::default();
        let up = &mut self.uploaded;
        if up.params != Some(params) {
            queue.write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
            up.params = Some(params);
            report.params = true;
        }
        fn sync<T: bytemuck::Pod + PartialEq>(
            queue: &wgpu::Queue,
            buffer: &wgpu::Buffer,
            held: &mut Vec<T>,
            new: Vec<T>,
        ) -> bool {
            if *held == new || new.is_empty() {
                return false;
            }
            queue.write_buffer(buffer, 0, bytemuck::cast_slice(&new));
            *held = new;
            true
        }
        report.lines = sync(queue, &self.lines, &mut up.lines, lines);
        report.weights = sync(queue, &self.weights, &mut up.weights, weights);
        report.sensors = sync(queue, &self.sensors, &mut up.sensors, sensors);
        report.masks = sync(queue, &self.masks, &mut up.masks, masks);
        report.tracks = sync(queue, &self.tracks, &mut up.tracks, tracks);
        report.directions = sync(queue, &self.directions, &mut up.directions, directions);
        report
    }
}
