// base_j = Σ_θ partial base, P_S^k of the current placement (scalars[0]) and
// the weight of the lines covered now (scalars[1]).

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<uniform> tile: Tile;
@group(0) @binding(2) var<storage, read> partial_base: array<f32>;
@group(0) @binding(3) var<storage, read> covered: array<f32>;
@group(0) @binding(4) var<storage, read_write> base: array<f32>;
@group(0) @binding(5) var<storage, read_write> scalars: array<f32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_id) lid: vec3<u32>) {
    let local_j = flat_index(wid, nwg, lid);
    if (local_j >= tile.len) {
        return;
    }
    var sum = 0.0;
    for (var a = 0u; a < params.n_theta; a++) {
        sum += partial_base[local_j * params.n_theta + a];
    }
    base[local_j] = sum;
    if (tile.offset == 0u && local_j == 0u) {
        var now = 0.0;
        for (var a = 0u; a < params.n_theta; a++) {
            now += covered[a];
        }
        scalars[0] = now / params.total_weight;
        scalars[1] = now;
    }
}
