//! Host mirrors of the WGSL structs in `shaders/common.wgsl`, and how each is
//! filled from a [`FieldProblem`].
//!
//! Each mirror is `#[repr(C)]` + bytemuck `Pod` with explicit padding, so its
//! bytes are exactly what the shader reads; `tests/gpu_layout.rs` parses the
//! WGSL with naga and checks every size and member offset against these. The
//! mirrors are public only so that test can reach them; they are not part of
//! the crate's API. Which buffers hold them is `resources.rs`'s business.

use crate::fields::ctarget::TrackCone;
use crate::fields::linespace::LineSpace;
use crate::fields::{FieldProblem, SensorDisc};
use bytemuck::{Pod, Zeroable};

/// Per-call constants (`Params`, a uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ParamsRaw {
    /// Lower-left corner of the grid, in metres.
    pub origin: [f32; 2],
    /// Line-space centre c, in metres.
    pub centre: [f32; 2],
    /// Cell side h, in metres.
    pub cell: f32,
    /// Line-space radius R, in metres.
    pub radius: f32,
    /// Line indices per metre, N_ρ / 2R.
    pub inv_step: f32,
    /// Σ w over lines meeting S (1 per line when unweighted).
    pub total_weight: f32,
    /// Grid columns.
    pub nx: u32,
    /// Grid rows.
    pub ny: u32,
    /// Line angles N_θ.
    pub n_theta: u32,
    /// Line offsets per angle N_ρ.
    pub n_rho: u32,
    /// Detections needed for track coverage, k ≥ 1.
    pub k: u32,
    /// All sensors (not only the tile's).
    pub n_sensors: u32,
    /// All tracks.
    pub n_tracks: u32,
    /// 1 when the weights buffer holds w(a, b), 0 for unit weights.
    pub has_weights: u32,
    /// Observation threshold ε on P_R, and the apex half-width factor.
    pub epsilon: f32,
    /// tan β of the cone half-angle β.
    pub tan_half_angle: f32,
    /// Absolute apex half-width in metres, or 0 for ε·r_j.
    pub apex_half_width: f32,
    /// Hypothesis offsets across the apex N_s.
    pub n_offsets: u32,
    /// Hypothesis directions N_δ.
    pub n_angles: u32,
    /// Cells nx·ny, the length of every per-cell field row.
    pub cells: u32,
    /// ⌈cells / 32⌉: words per bit-packed mask row.
    pub words: u32,
    /// Distinct sensor radii: P_R planes per track.
    pub n_radii: u32,
    /// u32 words per plane of hit counts (⌈cells / 2⌉ when packed, else cells).
    pub hit_words: u32,
    /// 1 when hit counts are packed two to a word (N_s·N_δ < 2^16).
    pub hits_packed: u32,
    /// Always 0: the shaders XOR products with it so no compiler can fuse
    /// them into a multiply-add (`rounded` in common.wgsl).
    pub zero: u32,
    /// Padding to a multiple of 16 bytes.
    pub _pad0: u32,
}

impl ParamsRaw {
    /// The constants of `problem` with `n_radii` distinct sensor radii.
    pub fn from_problem(problem: &FieldProblem, n_radii: u32) -> ParamsRaw {
        let (shape, lines, cone) = (&problem.shape, &problem.lines, &problem.cone);
        let cells = shape.len();
        let packed = hits_fit_16_bits(cone.n_offsets, cone.n_angles);
        ParamsRaw {
            origin: shape.origin.to_array(),
            centre: lines.centre.to_array(),
            cell: shape.cell,
            radius: lines.radius,
            inv_step: lines.inv_step,
            total_weight: lines.total_weight as f32,
            nx: shape.nx as u32,
            ny: shape.ny as u32,
            n_theta: lines.n_theta,
            n_rho: lines.n_rho,
            k: problem.k,
            n_sensors: problem.sensors.len() as u32,
            n_tracks: problem.tracks.len() as u32,
            has_weights: lines.weights.is_some() as u32,
            epsilon: problem.epsilon,
            tan_half_angle: cone.half_angle.tan(),
            apex_half_width: cone.apex_half_width.unwrap_or(0.0),
            n_offsets: cone.n_offsets,
            n_angles: cone.n_angles,
            cells: cells as u32,
            words: cells.div_ceil(32) as u32,
            n_radii,
            hit_words: hit_words(cells as u32, packed),
            hits_packed: packed as u32,
            zero: 0,
            _pad0: 0,
        }
    }
}

/// Whether `n` hypotheses per plane give counts that fit 16 bits.
pub fn hits_fit_16_bits(n_offsets: u32, n_angles: u32) -> bool {
    (n_offsets as u64 * n_angles as u64) < 1 << 16
}

/// u32 words per plane of `cells` hit counts.
pub fn hit_words(cells: u32, packed: bool) -> u32 {
    if packed {
        cells.div_ceil(2)
    } else {
        cells
    }
}

/// The slice of sensors or planes one submission covers (`Tile`, a uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct TileRaw {
    /// First sensor (or (track, radius) plane) of the tile.
    pub offset: u32,
    /// Sensors (or planes) in the tile.
    pub len: u32,
    /// Padding to 16 bytes.
    pub _pad0: u32,
    /// Padding to 16 bytes.
    pub _pad1: u32,
}

impl TileRaw {
    /// The tile of `len` sensors (or planes) from `offset`.
    pub fn new(offset: u32, len: u32) -> TileRaw {
        TileRaw {
            offset,
            len,
            _pad0: 0,
            _pad1: 0,
        }
    }
}

/// One angle θ_a of the line space (`Line`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LineRaw {
    /// cos θ_a.
    pub cos: f32,
    /// sin θ_a.
    pub sin: f32,
    /// First offset index b whose line meets S.
    pub first: u32,
    /// One past the last such b.
    pub end: u32,
}

impl LineRaw {
    /// Angle `a` of `lines`.
    pub fn from_angle(lines: &LineSpace, a: usize) -> LineRaw {
        LineRaw {
            cos: lines.cos[a],
            sin: lines.sin[a],
            first: lines.meets[a][0],
            end: lines.meets[a][1],
        }
    }
}

/// One sensor disc (`Sensor`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct SensorRaw {
    /// Disc centre, in metres.
    pub position: [f32; 2],
    /// Disc radius r_j, in metres.
    pub radius: f32,
    /// `SensorKind::index()`; the kind's free bit in a mask word is `1 << kind`.
    pub kind: u32,
}

impl SensorRaw {
    /// The disc of one sensor.
    pub fn from_disc(disc: &SensorDisc) -> SensorRaw {
        SensorRaw {
            position: disc.position.to_array(),
            radius: disc.radius,
            kind: disc.kind.index() as u32,
        }
    }
}

/// One distinct sensor radius and its cone's apex half-width (`Radius`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct RadiusRaw {
    /// Sensing radius r, in metres.
    pub radius: f32,
    /// Apex half-width a of the C-target cone for r, in metres.
    pub half_width: f32,
}

impl RadiusRaw {
    /// From the CPU's cone shape for this radius, so both read the same a.
    pub fn from_shape(shape: &crate::fields::ctarget::ConeShape) -> RadiusRaw {
        RadiusRaw {
            radius: shape.radius,
            half_width: shape.half_width,
        }
    }
}

/// One track's cone frame (`Track`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct TrackRaw {
    /// Cone apex o, in metres.
    pub origin: [f32; 2],
    /// Unit axis ŷ of the cone (the track's heading).
    pub axis: [f32; 2],
    /// 1 when partially observed (only those set observation bits).
    pub partial: u32,
    /// Padding to 32 bytes.
    pub _pad0: u32,
    /// Padding to 32 bytes.
    pub _pad1: u32,
    /// Padding to 32 bytes.
    pub _pad2: u32,
}

impl TrackRaw {
    /// The frame of one track's cone.
    pub fn from_cone(cone: &TrackCone) -> TrackRaw {
        TrackRaw {
            origin: cone.origin.to_array(),
            axis: cone.axis.to_array(),
            partial: cone.partial as u32,
            _pad0: 0,
            _pad1: 0,
            _pad2: 0,
        }
    }
}

/// Bits of the per-cell mask word (must match `MASK_*` and `is_free` in
/// common.wgsl): bit k is "free for the sensor kind of index k", the two
/// top bits are per-cell flags, so up to 30 kinds fit.
pub mod mask {
    use crate::world::SensorKind;

    /// The bit set when the cell is free for the kind of index `kind`
    /// (`SensorKind::index()`).
    pub const fn free(kind: usize) -> u32 {
        1 << kind
    }
    /// Centre inside S.
    pub const INSIDE: u32 = 1 << 30;
    /// A target may be here.
    pub const TARGET: u32 = 1 << 31;

    const _: () = assert!(SensorKind::ALL.len() <= 30, "free bits would reach INSIDE");

    /// One word per cell of `problem`.
    pub fn pack(problem: &crate::fields::FieldProblem) -> Vec<u32> {
        let bit = |on: u8, bit: u32| if on != 0 { bit } else { 0 };
        (0..problem.shape.len())
            .map(|i| {
                let free = (problem.free.iter().enumerate())
                    .fold(0, |word, (kind, cells)| word | bit(cells[i], free(kind)));
                free | bit(problem.inside[i], INSIDE) | bit(problem.target_free[i], TARGET)
            })
            .collect()
    }
}

const _: () = {
    assert!(std::mem::size_of::<ParamsRaw>() == 112);
    assert!(std::mem::size_of::<RadiusRaw>() == 8);
    assert!(std::mem::size_of::<TileRaw>() == 16);
    assert!(std::mem::size_of::<LineRaw>() == 16);
    assert!(std::mem::size_of::<SensorRaw>() == 16);
    assert!(std::mem::size_of::<TrackRaw>() == 32);
};
