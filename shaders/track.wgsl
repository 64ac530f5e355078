// Per (track, distinct sensor radius) plane of the tile and cell: the P_R hit
// count (how many hypothesis rays pass within r) and the C-target membership
// bit (SPEC §5). P_R and the cone depend on a sensor only through its radius,
// so the host expands each plane to every sensor of that radius, masking by
// kind and dividing by N_s·N_δ as ConeShape::p_r does. Hit counts are packed
// two to a word (16 bits each) when N_s·N_δ < 2^16, else one per word; C-target
// bits 32 cells to a word.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> tile: Tile;
@group(0) @binding(2) var<storage, read> radii: array<Radius>;
@group(0) @binding(3) var<storage, read> masks: array<u32>;
@group(0) @binding(4) var<storage, read> tracks: array<Track>;
@group(0) @binding(5) var<storage, read> directions: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read> offsets: array<f32>;
@group(0) @binding(7) var<storage, read_write> hits: array<atomic<u32>>;
@group(0) @binding(8) var<storage, read_write> ctarget: array<atomic<u32>>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_id) lid: vec3<u32>) {
    let cell = flat_index(wid, nwg, lid);
    let local_plane = wid.z;
    if (cell >= params.cells || local_plane >= tile.len) {
        return;
    }
    let plane = tile.offset + local_plane;
    let t = plane / params.n_radii;
    let ri = plane % params.n_radii;
    let shape = radii[ri];
    let track = tracks[t];
    let mask = masks[cell];
    let z = params.zero;
    // TrackCone::to_frame. Fusion-proof: every product is rounded before the
    // add, so f is the CPU's f bit for bit.
    let d = cell_centre(cell, params) - track.origin;
    let f = vec2<f32>(
        rounded(d.x * track.axis.y, z) - rounded(d.y * track.axis.x, z),
        rounded(d.x * track.axis.x, z) + rounded(d.y * track.axis.y, z),
    );
    let r = shape.radius;
    let a = shape.half_width;
    // ConeShape::contains; fusion-proof: the edge a + y·tan β is rounded as on
    // the CPU before |x| is compared with it.
    let edge = a + rounded(f.y * params.tan_half_angle, z);
    if ((mask & MASK_INSIDE) != 0u && f.y >= 0.0 && abs(f.x) <= edge) {
        atomicOr(&ctarget[local_plane * params.words + cell / 32u], 1u << (cell % 32u));
    }
    if ((mask & MASK_FREE_ANY) == 0u) {
        return;
    }
    var count = 0u;
    // ConeShape::p_r's early exit, in its operation order (fusion-proof as above).
    let reach = a + rounded(max(f.y + r, 0.0) * params.tan_half_angle, z) + r;
    if (f.y >= -r && abs(f.x) <= reach) {
        let r2 = r * r;
        let row = ri * params.n_offsets;
        for (var m = 0u; m < params.n_angles; m++) {
            let dir = directions[m];
            for (var i = 0u; i < params.n_offsets; i++) {
                let v = vec2<f32>(f.x - offsets[row + i], f.y);
                // Fusion-proof: the sign of `along` and the squared distance
                // come from rounded products, as on the CPU; a lone product
                // compared with r² has nothing to fuse with.
                let along = rounded(v.x * dir.x, z) + rounded(v.y * dir.y, z);
                var dist2 = rounded(v.x * v.x, z) + rounded(v.y * v.y, z);
                if (along >= 0.0) {
                    let c = rounded(v.x * dir.y, z) - rounded(v.y * dir.x, z);
                    dist2 = c * c;
                }
                count += select(0u, 1u, dist2 <= r2);
            }
        }
    }
    if (count == 0u) {
        return;
    }
    let base = local_plane * params.hit_words;
    if (params.hits_packed == 1u) {
        atomicOr(&hits[base + cell / 2u], count << (16u * (cell % 2u)));
    } else {
        atomicStore(&hits[base + cell], count);
    }
}
