// G_j(x) for every (sensor of the tile, cell) pair in one dispatch: the window
// sums of the sensor's prefix rows over all θ, O(N_θ) per cell (SPEC §4).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> tile: Tile;
@group(0) @binding(2) var<storage, read> lines: array<Line>;
@group(0) @binding(3) var<storage, read> sensors: array<Sensor>;
@group(0) @binding(4) var<storage, read> masks: array<u32>;
@group(0) @binding(5) var<storage, read> prefix: array<f32>;
@group(0) @binding(6) var<storage, read> base: array<f32>;
@group(0) @binding(7) var<storage, read> scalars: array<f32>;
@group(0) @binding(8) var<storage, read_write> gain: array<f32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_id) lid: vec3<u32>) {
    let cell = flat_index(wid, nwg, lid);
    let local_j = wid.z;
    if (cell >= params.cells || local_j >= tile.len) {
        return;
    }
    let s = sensors[tile.offset + local_j];
    let out = local_j * params.cells + cell;
    if (!is_free(masks[cell], s.kind)) {
        gain[out] = quiet_nan();
        return;
    }
    let x = cell_centre(cell, params);
    let w = s.radius * params.inv_step;
    let n1 = params.n_rho + 1u;
    var acc = 0.0;
    for (var a = 0u; a < params.n_theta; a++) {
        let span = window(index_position(x, lines[a], params), w, params.n_rho);
        let row = (local_j * params.n_theta + a) * n1;
        acc += prefix[row + span.y] - prefix[row + span.x];
    }
    // (base − now + acc) / Σw with one rounding at the end: with unit weights
    // every term is a whole number below 2^24, so the numerator is exact and
    // the gain is the correctly rounded quotient, whatever the compiler fuses.
    gain[out] = (base[local_j] - scalars[1] + acc) / params.total_weight;
}
