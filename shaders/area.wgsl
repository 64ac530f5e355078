// Area coverage: counts target-free cells, and those within some sensor's disc.

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> sensors: array<Sensor>;
@group(0) @binding(2) var<storage, read> masks: array<u32>;
@group(0) @binding(3) var<storage, read_write> counters: array<atomic<u32>>;

@compute @workgroup_size(WORKGROUP_SIZE)
fn main(@builtin(workgroup_id) wid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>,
        @builtin(local_invocation_id) lid: vec3<u32>) {
    let cell = flat_index(wid, nwg, lid);
    if (cell >= params.cells || (masks[cell] & MASK_TARGET) == 0u) {
        return;
    }
    let x = cell_centre(cell, params);
    var hit = false;
    for (var j = 0u; j < params.n_sensors; j++) {
        let s = sensors[j];
        let d = x - s.position;
        // Fusion-proof: the squares are rounded before they are added, as
        // glam's length_squared does on the CPU.
        let z = params.zero;
        hit = hit || (rounded(d.x * d.x, z) + rounded(d.y * d.y, z) <= s.radius * s.radius);
    }
    atomicAdd(&counters[0], 1u);
    if (hit) {
        atomicAdd(&counters[1], 1u);
    }
}
