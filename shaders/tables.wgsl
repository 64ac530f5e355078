// Per (sensor, θ): the prefix sums over ρ of E_j = [meets S]·w·[depth − h_j = k − 1]
// and the partial base_j = Σ [meets S]·w·[depth − h_j ≥ k] (SPEC §4). The tile's
// first sensor of the first tile also sums the currently covered weight per θ.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> tile: Tile;
@group(0) @binding(2) var<storage, read> lines: array<Line>;
@group(0) @binding(3) var<storage, read> weights: array<f32>;
@group(0) @binding(4) var<storage, read> sensors: array<Sensor>;
@group(0) @binding(5) var<storage, read> depth: array<u32>;
@group(0) @binding(6) var<storage, read_write> prefix: array<f32>;
@group(0) @binding(7) var<storage, read_write> partial_base: array<f32>;
@group(0) @binding(8) var<storage, read_write> covered: array<f32>;

fn weight(idx: u32) -> f32 {
    if (params.has_weights == 1u) {
        return weights[idx];
    }
    return 1.0;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_id) lid: vec3<u32>) {
    let idx = flat_index(wid, nwg, lid);
    if (idx >= tile.len * params.n_theta) {
        return;
    }
    let local_j = idx / params.n_theta;
    let a = idx % params.n_theta;
    let j = tile.offset + local_j;
    let line = lines[a];
    let s = sensors[j];
    let own = window(index_position(s.position, line, params), s.radius * params.inv_step, params.n_rho);
    let n = params.n_rho;
    let row = (local_j * params.n_theta + a) * (n + 1u);
    let k = i32(params.k);
    var sum = 0.0;
    var base = 0.0;
    var now = 0.0;
    prefix[row] = 0.0;
    for (var b = 0u; b < n; b++) {
        let d = depth[a * n + b];
        let others = i32(d) - select(0, 1, b >= own.x && b < own.y);
        if (b >= line.first && b < line.end) {
            let w = weight(a * n + b);
            if (others == k - 1) {
                sum += w;
            } else if (others >= k) {
                base += w;
            }
            if (i32(d) >= k) {
                now += w;
            }
        }
        prefix[row + b + 1u] = sum;
    }
    partial_base[local_j * params.n_theta + a] = base;
    if (j == 0u) {
        covered[a] = now;
    }
}
