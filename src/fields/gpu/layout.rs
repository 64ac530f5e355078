//! Host mirrors of the WGSL structs in `shaders/common.wgsl`.
//!
//! Each is `#[repr(C)]` + bytemuck `Pod` with explicit padding, so its bytes
//! are exactly what the shader reads; `tests/gpu_layout.rs` parses the WGSL
//! with naga and checks every size and member offset against these.

use bytemuck::{Pod, Zeroable};

/// Per-call constants (`Params`, a uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct ParamsRaw {
    /// Lower-left corner of the grid.
    pub origin: [f32; 2],
    /// Line-space centre c.
    pub centre: [f32; 2],
    /// Cell side h.
    pub cell: f32,
    /// Line-space radius R.
    pub radius: f32,
    /// N_ρ / 2R.
    pub inv_step: f32,
    /// Σ w over lines meeting S.
    pub total_weight: f32,
    /// Grid columns.
    pub nx: u32,
    /// Grid rows.
    pub ny: u32,
    /// N_θ.
    pub n_theta: u32,
    /// N_ρ.
    pub n_rho: u32,
    /// k.
    pub k: u32,
    /// All sensors (not only the tile's).
    pub n_sensors: u32,
    /// Tracks.
    pub n_tracks: u32,
    /// 1 when the weights buffer holds w(a, b).
    pub has_weights: u32,
    /// ε.
    pub epsilon: f32,
    /// tan β.
    pub tan_half_angle: f32,
    /// Absolute apex half-width, or 0 for ε·r_j.
    pub apex_half_width: f32,
    /// N_s.
    pub n_offsets: u32,
    /// N_δ.
    pub n_angles: u32,
    /// nx·ny.
    pub cells: u32,
    /// ⌈cells / 32⌉: words per bit-packed mask row.
    pub words: u32,
    /// Padding to a multiple of 16 bytes.
    pub _pad0: u32,
}

/// The slice of sensors or pairs one submission covers (`Tile`, a uniform).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Eq, Pod, Zeroable)]
pub struct TileRaw {
    /// First sensor (or pair) of the tile.
    pub offset: u32,
    /// Sensors (or pairs) in the tile.
    pub len: u32,
    /// Padding.
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
}

impl TileRaw {
    /// The tile of `len` sensors (or pairs) from `offset`.
    pub fn new(offset: u32, len: u32) -> TileRaw {
        TileRaw {
            offset,
            len,
            _pad0: 0,
            _pad1: 0,
        }
    }
}

/// One angle of the line space (`Line`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LineRaw {
    /// cos θ_a.
    pub cos: f32,
    /// sin θ_a.
    pub sin: f32,
    /// First b whose line meets S.
    pub first: u32,
    /// One past the last such b.
    pub end: u32,
}

/// One sensor disc (`Sensor`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct SensorRaw {
    /// Disc centre.
    pub position: [f32; 2],
    /// Radius.
    pub radius: f32,
    /// 0 = UGV, 1 = UAV.
    pub kind: u32,
}

/// One track's cone frame (`Track`).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct TrackRaw {
    /// Apex o.
    pub origin: [f32; 2],
    /// ŷ.
    pub axis: [f32; 2],
    /// 1 when partially observed.
    pub partial: u32,
    /// Padding.
    pub _pad0: u32,
    /// Padding.
    pub _pad1: u32,
    /// Padding.
    pub _pad2: u32,
}

/// Bits of the per-cell mask word (must match `MASK_*` in common.wgsl).
pub mod mask {
    /// Free for UGVs.
    pub const FREE_UGV: u32 = 1;
    /// Free for UAVs.
    pub const FREE_UAV: u32 = 2;
    /// Centre inside S.
    pub const INSIDE: u32 = 4;
    /// A target may be here.
    pub const TARGET: u32 = 8;
}

const _: () = {
    assert!(std::mem::size_of::<ParamsRaw>() == 96);
    assert!(std::mem::size_of::<TileRaw>() == 16);
    assert!(std::mem::size_of::<LineRaw>() == 16);
    assert!(std::mem::size_of::<SensorRaw>() == 16);
    assert!(std::mem::size_of::<TrackRaw>() == 32);
};
