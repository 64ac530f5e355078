// Per (track, sensor) pair of the tile and cell: P_R (the share of hypothesis
// rays within r_j), the C-target membership bit and the observation bit
// (SPEC §5). Bits are packed 32 cells to a word.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> tile: Tile;
@group(0) @binding(2) var<storage, read> sensors: array<Sensor>;
@group(0) @binding(3) var<storage, read> masks: array<u32>;
@group(0) @binding(4) var<storage, read> tracks: array<Track>;
@group(0) @binding(5) var<storage, read> directions: array<vec2<f32>>;
@group(0) @binding(6) var<storage, read_write> p_r: array<f32>;
@group(0) @binding(7) var<storage, read_write> ctarget: array<atomic<u32>>;
@group(0) @binding(8) var<storage, read_write> observation: array<atomic<u32>>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_id) lid: vec3<u32>) {
    let cell = flat_index(wid, nwg, lid);
    let local_pair = wid.z;
    if (cell >= params.cells || local_pair >= tile.len) {
        return;
    }
    let pair = tile.offset + local_pair;
    let t = pair / params.n_sensors;
    let j = pair % params.n_sensors;
    let s = sensors[j];
    let track = tracks[t];
    let mask = masks[cell];
    let d = cell_centre(cell, params) - track.origin;
    let f = vec2<f32>(d.x * track.axis.y - d.y * track.axis.x, d.x * track.axis.x + d.y * track.axis.y);
    let r = s.radius;
    var a = params.epsilon * r;
    if (params.apex_half_width > 0.0) {
        a = params.apex_half_width;
    }
    let bit = 1u << (cell % 32u);
    let word = cell / 32u;
    if ((mask & MASK_INSIDE) != 0u && f.y >= 0.0 && abs(f.x) <= a + f.y * params.tan_half_angle) {
        atomicOr(&ctarget[local_pair * params.words + word], bit);
    }
    let out = local_pair * params.cells + cell;
    let free = is_free(mask, s.kind);
    if (!free) {
        p_r[out] = quiet_nan();
        return;
    }
    var hits = 0u;
    let reach = a + max(f.y + r, 0.0) * params.tan_half_angle + r;
    if (f.y >= -r && abs(f.x) <= reach) {
        let r2 = r * r;
        let step = 2.0 * a / f32(params.n_offsets);
        for (var m = 0u; m < params.n_angles; m++) {
            let dir = directions[m];
            for (var i = 0u; i < params.n_offsets; i++) {
                let offset = -a + (f32(i) + 0.5) * step;
                let v = vec2<f32>(f.x - offset, f.y);
                let along = v.x * dir.x + v.y * dir.y;
                var dist2 = v.x * v.x + v.y * v.y;
                if (along >= 0.0) {
                    let c = v.x * dir.y - v.y * dir.x;
                    dist2 = c * c;
                }
                hits += select(0u, 1u, dist2 <= r2);
            }
        }
    }
    let value = f32(hits) / f32(params.n_offsets * params.n_angles);
    p_r[out] = value;
    if (track.partial == 1u && value > params.epsilon) {
        atomicOr(&observation[j * params.words + word], bit);
    }
}
