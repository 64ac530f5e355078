// depth(a, b): how many sensor discs meet line (a, b). One invocation per line.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> lines: array<Line>;
@group(0) @binding(2) var<storage, read> sensors: array<Sensor>;
@group(0) @binding(3) var<storage, read_write> depth: array<u32>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_id) lid: vec3<u32>) {
    let idx = flat_index(wid, nwg, lid);
    if (idx >= params.n_theta * params.n_rho) {
        return;
    }
    let a = idx / params.n_rho;
    let b = idx % params.n_rho;
    let line = lines[a];
    var count = 0u;
    for (var j = 0u; j < params.n_sensors; j++) {
        let s = sensors[j];
        let span = window(index_position(s.position, line, params), s.radius * params.inv_step, params.n_rho);
        count += select(0u, 1u, b >= span.x && b < span.y);
    }
    depth[idx] = count;
}
