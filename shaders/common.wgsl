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
    n_radii: u32,
    hit_words: u32,
    hits_packed: u32,
    zero: u32,
    _pad0: u32,
}

// Which slice of sensors (or (track, radius) planes) one submission covers.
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

// One distinct sensor radius r and the cone's apex half-width a for it,
// both from the host's ConeShape (so no division happens here).
struct Radius {
    radius: f32,
    half_width: f32,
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

// Free bits of the mask word: set when the cell is free for some kind.
const MASK_FREE_ANY: u32 = ~(MASK_INSIDE | MASK_TARGET);

// x, rounded to f32 and opaque to the compiler. The CPU evaluates every
// product and sum separately rounded; a GPU compiler may fuse `a * b + c` into
// one FMA (naga never marks arithmetic as unfusable, and NVIDIA's compiler
// fuses), which moves a point lying exactly on a line's or a cone's edge to
// the other side. Passing a product through an integer XOR with `zero` (a
// uniform the host sets to 0, so unknown when the shader is compiled) makes it
// an integer result the following add cannot be fused with: the product is
// rounded as on the CPU, whatever the compiler contracts.
fn rounded(x: f32, zero: u32) -> f32 {
    return bitcast<f32>(bitcast<u32>(x) ^ zero);
}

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

// The index position of point p at angle a: ((p - c).n + R) * N/(2R) - 1/2,
// in the CPU's operation order. Fusion-proof: each product is `rounded`
// before it is added, so no FMA can change u and with it a window edge.
fn index_position(p: vec2<f32>, line: Line, params: Params) -> f32 {
    let z = params.zero;
    let d = p - params.centre;
    let q = rounded(d.x * line.cos, z) + rounded(d.y * line.sin, z);
    return rounded((q + params.radius) * params.inv_step, z) - 0.5;
}

// Cell centre origin + (i + 1/2)·h as GridShape::centre computes it.
// Fusion-proof: the products are `rounded` before the origin is added.
fn cell_centre(cell: u32, params: Params) -> vec2<f32> {
    let z = params.zero;
    let ix = cell % params.nx;
    let iy = cell / params.nx;
    let x = rounded((f32(ix) + 0.5) * params.cell, z);
    let y = rounded((f32(iy) + 0.5) * params.cell, z);
    return params.origin + vec2<f32>(x, y);
}

// Whether a cell with this mask word is free for sensors of kind index `kind`.
fn is_free(mask: u32, kind: u32) -> bool {
    return ((mask >> kind) & 1u) != 0u;
}

// Flattened invocation index over a 2D grid of workgroups.
fn flat_index(wid: vec3<u32>, nwg: vec3<u32>, lid: vec3<u32>) -> u32 {
    return (wid.y * nwg.x + wid.x) * WORKGROUP_SIZE + lid.x;
}
