//! The device buffers and bind groups of one problem size, built once and
//! reused while the size stays the same; uploads skip data that did not change.
//!
//! Not the packing of inputs (`inputs.rs`) nor when each buffer is written or
//! read during a call (`call.rs`).

use super::device::TIMESTAMP_BYTES;
use super::inputs::Inputs;
use super::kernels::Kernels;
use super::layout::{hit_words, LineRaw, ParamsRaw, RadiusRaw, SensorRaw, TileRaw, TrackRaw};
use crate::fields::FieldError;
use std::mem::size_of;

/// f32s in the `scalars` buffer: `[0]` is P_S^k of the current placement,
/// `[1]` the weight of the lines it covers; the rest keep the binding at 16 bytes.
pub(super) const SCALARS: u64 = 4;
/// u32s in the `counters` buffer: target-free cells, and those some sensor covers.
pub(super) const COUNTERS: u64 = 2;

/// Bytes of `n` values of `T`.
pub(super) fn bytes<T>(n: u64) -> u64 {
    n * size_of::<T>() as u64
}

/// What fixes the buffer sizes. A call with the same key reuses everything;
/// counts enter only as capacities (`tiling::capacity`), so a call with a few
/// more sensors, tracks or radii than the last usually has the same key.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct SizeKey {
    pub cells: u32,
    pub n_theta: u32,
    pub n_rho: u32,
    /// Room for sensors, tracks and distinct radii.
    pub sensor_cap: u32,
    pub track_cap: u32,
    pub radius_cap: u32,
    pub n_angles: u32,
    pub n_offsets: u32,
    /// Hit counts two to a word.
    pub hits_packed: bool,
    pub has_weights: bool,
    /// Sensors per submission.
    pub sensor_tile: u32,
    /// (track, radius) planes per submission.
    pub plane_tile: u32,
}

impl SizeKey {
    /// Whether buffers sized by `self` serve a call that needs `need`: the
    /// same sizes, and at least its capacities (tiles follow from those).
    pub fn holds(&self, need: &SizeKey) -> bool {
        let fixed = |k: &SizeKey| {
            (k.cells, k.n_theta, k.n_rho, k.n_angles, k.n_offsets)
                == (
                    need.cells,
                    need.n_theta,
                    need.n_rho,
                    need.n_angles,
                    need.n_offsets,
                )
                && (k.hits_packed, k.has_weights) == (need.hits_packed, need.has_weights)
        };
        fixed(self)
            && self.sensor_cap >= need.sensor_cap
            && self.track_cap >= need.track_cap
            && self.radius_cap >= need.radius_cap
    }

    /// u32 words per bit-packed row of `cells` bits.
    pub fn words(&self) -> u32 {
        self.cells.div_ceil(32)
    }

    /// u32 words per plane of hit counts.
    pub fn hit_words(&self) -> u32 {
        hit_words(self.cells, self.hits_packed)
    }

    /// Where each output lands in the staging buffer.
    pub fn staging(&self) -> Staging {
        let gain = bytes::<f32>(self.sensor_tile as u64 * self.cells as u64);
        let hits = bytes::<u32>(self.plane_tile as u64 * self.hit_words() as u64);
        let ctarget = bytes::<u32>(self.plane_tile as u64 * self.words() as u64);
        let hits_at = gain;
        let ctarget_at = hits_at + hits;
        let counters_at = ctarget_at + ctarget;
        let scalars_at = counters_at + bytes::<u32>(COUNTERS);
        let timestamps_at = (scalars_at + bytes::<f32>(SCALARS)).next_multiple_of(8);
        Staging {
            hits_at,
            ctarget_at,
            counters_at,
            scalars_at,
            timestamps_at,
            size: timestamps_at + TIMESTAMP_BYTES,
        }
    }
}

/// Byte offsets in the staging buffer of one submission's outputs: a sensor
/// tile's gains at 0, a plane tile's hit counts and C-target bits, the area
/// counters, the scalars and the pass timestamps.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) struct Staging {
    pub hits_at: u64,
    pub ctarget_at: u64,
    pub counters_at: u64,
    pub scalars_at: u64,
    pub timestamps_at: u64,
    pub size: u64,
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
    radii: Vec<RadiusRaw>,
    offsets: Vec<f32>,
}

/// Which inputs the last call actually uploaded.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct UploadReport {
    /// Per-call constants (`ParamsRaw`).
    pub params: bool,
    /// Line space: angles and the offsets meeting S.
    pub lines: bool,
    /// Line weights w(a, b).
    pub weights: bool,
    /// Sensor discs.
    pub sensors: bool,
    /// Per-cell mask words.
    pub masks: bool,
    /// Track cones.
    pub tracks: bool,
    /// Hypothesis directions.
    pub directions: bool,
    /// Distinct sensor radii.
    pub radii: bool,
    /// Hypothesis offsets per radius.
    pub offsets: bool,
}

/// Every buffer of one size. Inputs are written by [`Resources::upload`],
/// tiles by the call; work buffers live on the device only; outputs are
/// copied into `staging` (laid out by [`SizeKey::staging`]) for read-back.
pub(super) struct Buffers {
    pub params: wgpu::Buffer,
    pub sensor_tile: wgpu::Buffer,
    pub plane_tile: wgpu::Buffer,
    pub lines: wgpu::Buffer,
    pub weights: wgpu::Buffer,
    pub sensors: wgpu::Buffer,
    pub masks: wgpu::Buffer,
    pub tracks: wgpu::Buffer,
    pub directions: wgpu::Buffer,
    pub radii: wgpu::Buffer,
    pub offsets: wgpu::Buffer,
    pub depth: wgpu::Buffer,
    pub prefix: wgpu::Buffer,
    pub partial_base: wgpu::Buffer,
    pub covered: wgpu::Buffer,
    pub base: wgpu::Buffer,
    pub scalars: wgpu::Buffer,
    pub gain: wgpu::Buffer,
    pub hits: wgpu::Buffer,
    pub ctarget: wgpu::Buffer,
    pub counters: wgpu::Buffer,
    pub staging: wgpu::Buffer,
}

/// One bind group per kernel, binding i being the i-th buffer of its list.
pub(super) struct BindGroups {
    pub depth: wgpu::BindGroup,
    pub tables: wgpu::BindGroup,
    pub finalize: wgpu::BindGroup,
    pub gain: wgpu::BindGroup,
    pub track: wgpu::BindGroup,
    pub area: wgpu::BindGroup,
}

/// The buffers and bind groups of one [`SizeKey`].
pub(super) struct Resources {
    pub key: SizeKey,
    pub buffers: Buffers,
    pub groups: BindGroups,
    uploaded: Uploaded,
    /// Buffers created for this set (for the no-reallocation test).
    pub buffers_created: u64,
}

/// The resources of the last size used, rebuilt when the size changes.
#[derive(Default)]
pub(super) struct Cache {
    current: Option<Resources>,
    /// Buffers created since the cache was made.
    pub buffers_created: u64,
}

impl Cache {
    /// The resources for `key`: the held ones when they hold it (same sizes,
    /// capacities at least `key`'s; their own key then sizes the call), else
    /// new ones (which replace them).
    pub fn get(
        &mut self,
        device: &wgpu::Device,
        kernels: &Kernels,
        key: SizeKey,
    ) -> Result<&mut Resources, FieldError> {
        let res = match self.current.take() {
            Some(held) if held.key.holds(&key) => held,
            held => match Resources::try_new(device, kernels, key) {
                Ok(res) => {
                    self.buffers_created += res.buffers_created;
                    res
                }
                Err(e) => {
                    // Keep the last size's resources, as if nothing happened.
                    self.current = held;
                    return Err(e);
                }
            },
        };
        Ok(self.current.insert(res))
    }
}

/// Creates buffers and counts them.
struct Allocator<'a> {
    device: &'a wgpu::Device,
    created: u64,
}

impl Allocator<'_> {
    fn buffer(&mut self, label: &str, size: u64, usage: wgpu::BufferUsages) -> wgpu::Buffer {
        self.created += 1;
        self.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some(label),
            // Bindings may not be empty; keep sizes 4-byte aligned.
            size: size.max(16).next_multiple_of(4),
            usage,
            mapped_at_creation: false,
        })
    }
}

impl Buffers {
    /// Allocates every buffer for `key`.
    fn new(alloc: &mut Allocator<'_>, key: SizeKey) -> Buffers {
        use wgpu::BufferUsages as U;
        let uniform = U::UNIFORM | U::COPY_DST;
        let input = U::STORAGE | U::COPY_DST;
        let work = U::STORAGE;
        let output = U::STORAGE | U::COPY_SRC | U::COPY_DST;
        let (cells, theta, rho) = (key.cells as u64, key.n_theta as u64, key.n_rho as u64);
        let (st, pt) = (key.sensor_tile as u64, key.plane_tile as u64);
        let (sensors, words) = (key.sensor_cap as u64, key.words() as u64);
        let (tracks, radii) = (key.track_cap as u64, key.radius_cap as u64);
        let weights = if key.has_weights { theta * rho } else { 1 };
        let mut b = |label, size, usage| alloc.buffer(label, size, usage);
        Buffers {
            params: b("params", bytes::<ParamsRaw>(1), uniform),
            sensor_tile: b("sensor tile", bytes::<TileRaw>(1), uniform),
            plane_tile: b("plane tile", bytes::<TileRaw>(1), uniform),
            lines: b("lines", bytes::<LineRaw>(theta), input),
            weights: b("weights", bytes::<f32>(weights), input),
            sensors: b("sensors", bytes::<SensorRaw>(sensors), input),
            masks: b("masks", bytes::<u32>(cells), input),
            tracks: b("tracks", bytes::<TrackRaw>(tracks), input),
            directions: b(
                "directions",
                bytes::<[f32; 2]>(key.n_angles.max(1) as u64),
                input,
            ),
            radii: b("radii", bytes::<RadiusRaw>(radii), input),
            offsets: b(
                "offsets",
                bytes::<f32>(radii * key.n_offsets.max(1) as u64),
                input,
            ),
            depth: b("depth", bytes::<u32>(theta * rho), work),
            prefix: b("prefix", bytes::<f32>(st * theta * (rho + 1)), work),
            partial_base: b("partial base", bytes::<f32>(st * theta), work),
            covered: b("covered", bytes::<f32>(theta), work),
            base: b("base", bytes::<f32>(st), work),
            scalars: b("scalars", bytes::<f32>(SCALARS), output),
            gain: b("gain", bytes::<f32>(st * cells), output),
            hits: b("hits", bytes::<u32>(pt * key.hit_words() as u64), output),
            ctarget: b("ctarget", bytes::<u32>(pt * words), output),
            counters: b("counters", bytes::<u32>(COUNTERS), output),
            staging: b("staging", key.staging().size, U::MAP_READ | U::COPY_DST),
        }
    }
}

impl BindGroups {
    /// The bind groups of `kernels` over `b`. Each list is the kernel's
    /// `@binding` order in its WGSL file.
    fn new(device: &wgpu::Device, kernels: &Kernels, b: &Buffers) -> BindGroups {
        let group = |kernel: &wgpu::ComputePipeline, label: &str, bufs: &[&wgpu::Buffer]| {
            let entries: Vec<wgpu::BindGroupEntry> = (bufs.iter().enumerate())
                .map(|(i, buffer)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource: buffer.as_entire_binding(),
                })
                .collect();
            device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(label),
                layout: &kernel.get_bind_group_layout(0),
                entries: &entries,
            })
        };
        let tile = &b.sensor_tile;
        BindGroups {
            depth: group(
                &kernels.depth,
                "depth",
                &[&b.params, &b.lines, &b.sensors, &b.depth],
            ),
            #[rustfmt::skip]
            tables: group(&kernels.tables, "tables", &[
                &b.params, tile, &b.lines, &b.weights, &b.sensors, &b.depth,
                &b.prefix, &b.partial_base, &b.covered,
            ]),
            #[rustfmt::skip]
            finalize: group(&kernels.finalize, "finalize", &[
                &b.params, tile, &b.partial_base, &b.covered, &b.base, &b.scalars,
            ]),
            #[rustfmt::skip]
            gain: group(&kernels.gain, "gain", &[
                &b.params, tile, &b.lines, &b.sensors, &b.masks, &b.prefix, &b.base,
                &b.scalars, &b.gain,
            ]),
            #[rustfmt::skip]
            track: group(&kernels.track, "track", &[
                &b.params, &b.plane_tile, &b.radii, &b.masks, &b.tracks, &b.directions,
                &b.offsets, &b.hits, &b.ctarget,
            ]),
            area: group(
                &kernels.area,
                "area",
                &[&b.params, &b.sensors, &b.masks, &b.counters],
            ),
        }
    }
}

impl Resources {
    /// [`Resources::new`], failing when the device is out of memory.
    fn try_new(
        device: &wgpu::Device,
        kernels: &Kernels,
        key: SizeKey,
    ) -> Result<Resources, FieldError> {
        let scope = device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let res = Resources::new(device, kernels, key);
        match pollster::block_on(scope.pop()) {
            Some(err) => Err(FieldError::Device(format!(
                "allocating field buffers: {err}"
            ))),
            None => Ok(res),
        }
    }

    /// Allocates the buffers and bind groups for `key`. Allocation failures
    /// surface through the caller's error scope.
    fn new(device: &wgpu::Device, kernels: &Kernels, key: SizeKey) -> Resources {
        let mut alloc = Allocator { device, created: 0 };
        let buffers = Buffers::new(&mut alloc, key);
        Resources {
            key,
            groups: BindGroups::new(device, kernels, &buffers),
            buffers,
            uploaded: Uploaded::default(),
            buffers_created: alloc.created,
        }
    }

    /// Writes every input that differs from what the device already holds.
    /// An empty input (no weights, no tracks) is never written: its buffer
    /// keeps whatever it held and the kernels do not read it.
    pub fn upload(&mut self, queue: &wgpu::Queue, inputs: Inputs) -> UploadReport {
        let (up, b) = (&mut self.uploaded, &self.buffers);
        let params = up.params != Some(inputs.params);
        if params {
            queue.write_buffer(&b.params, 0, bytemuck::bytes_of(&inputs.params));
            up.params = Some(inputs.params);
        }
        UploadReport {
            params,
            lines: sync(queue, &b.lines, &mut up.lines, inputs.lines),
            weights: sync(queue, &b.weights, &mut up.weights, inputs.weights),
            sensors: sync(queue, &b.sensors, &mut up.sensors, inputs.sensors),
            masks: sync(queue, &b.masks, &mut up.masks, inputs.masks),
            tracks: sync(queue, &b.tracks, &mut up.tracks, inputs.tracks),
            directions: sync(queue, &b.directions, &mut up.directions, inputs.directions),
            radii: sync(queue, &b.radii, &mut up.radii, inputs.radii),
            offsets: sync(queue, &b.offsets, &mut up.offsets, inputs.offsets),
        }
    }
}

/// Writes `new` into `buffer` unless it is empty or what `held` says the
/// buffer already holds; says whether it wrote.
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
