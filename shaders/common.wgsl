// Shared by every marcopolo field kernel: the host-mirrored structs and the
// line-window rule of SPEC §4 (see src/fields/linespace.rs, which evaluates
// the same f32 expressions on the CPU). Each kernel file appends its own
// bindings and entry point to this text.

struct Params {
    origin: vec2<f32>,
    centre: vec2<f32>,
    cell: f32,
    radius: f32,
    inv_step: f32,
    total_weight: f32,
    nx: u32,
    ny: u32,
    n_theta: u32,
    n_rho: u32,
    k: u32,
    n_sensors: u32,
    n_tracks: u32,
    has_weights: u32,
    epsilon: f32,
    tan_half_angle: f32,
    apex_half_width: f32,
    n_offsets: u32,
    n_angles: u32,
    cells: u32,
    words: u32,
    _pad0: u32,
}

// Which slice of sensors (or (track, sensor) pairs) one submission covers.
struct Tile {
    offset: u32,
    len: u32,
    _pad0: u32,
    _pad1: u32,
}

struct Line {
    cos: f32,
    sin: f32,
    first: u32,
    end: u32,
}

struct Sensor {
    position: vec2<f32>,
    radius: f32,
    kind: u32,
}

struct Track {
    origin: vec2<f32>,
    axis: vec2<f32>,
    partial: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

// Bits of the per-cell mask word (layout::mask on the host): bit k is set when
// the cell is free for the sensor kind of index k; the top two bits are flags.
const MASK_INSIDE: u32 = 1u << 30u;
const MASK_TARGET: u32 = 1u << 31u;

// Invocations per workgroup. No value here: the host sets it when it creates
// each pipeline (kernels::WORKGROUP_SIZE), the one value dispatches also use.
override WORKGROUP_SIZE: u32;

fn quiet_nan() -> f32 {
    return bitcast<f32>(0x7fc00000u);
}

// Lines b in [x, y) with |b - u| <= w, clamped to [0, n]: the exact
// floor-and-case rule of linespace::window.
fn window(u: f32, w: f32, n: u32) -> vec2<u32> {
    let m = floor(u);
    let iw = floor(w);
    let f = u - m;
    let fw = w - iw;
    let nf = f32(n);
    let first = clamp(m - iw + select(0.0, 1.0, f > fw), 0.0, nf);
    let end = max(clamp(m + iw + 1.0 + select(0.0, 1.0, f + fw >= 1.0), 0.0, nf), first);
    return vec2<u32>(u32(first), u32(end));
}

// The index position of point p at angle a: ((p - c).n + R) * N/(2R) - 1/2.
fn index_position(p: vec2<f32>, line: Line, params: Params) -> f32 {
    let d = p - params.centre;
    let q = d.x * line.cos + d.y * line.sin;
    return (q + params.radius) * params.inv_step - 0.5;
}

fn cell_centre(cell: u32, params: Params) -> vec2<f32> {
    let ix = cell % params.nx;
    let iy = cell / params.nx;
    return params.origin + vec2<f32>((f32(ix) + 0.5) * params.cell, (f32(iy) + 0.5) * params.cell);
}

// Whether a cell with this mask word is free for sensors of kind index `kind`.
fn is_free(mask: u32, kind: u32) -> bool {
    return ((mask >> kind) & 1u) != 0u;
}

// Flattened invocation index over a 2D grid of workgroups.
fn flat_index(wid: vec3<u32>, nwg: vec3<u32>, lid: vec3<u32>) -> u32 {
    return (wid.y * nwg.x + wid.x) * WORKGROUP_SIZE + lid.x;
}
