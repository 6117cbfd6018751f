// Probe stage: the graph's probed nodes (`graph_probe`, generated with the compiler's probes
// option, see src/compile/probe.rs) evaluated at the points of a grid on a plane, one thread per
// point, for rows [first_row, first_row + rows) of the grid. graph_probe writes probe k of point
// (col, row) to `probe_out[k * width * height + row * width + col]` (`probe_out` is
// @binding(1), declared with it). The editor's node thumbnails.

//#import graph

// Keep in sync with ProbeGrid in src/gpu/probe.rs.
struct ProbeGrid {
    // World position of point (0, 0) (xyz).
    origin: vec4<f32>,
    // World step from one column to the next (xyz).
    across: vec4<f32>,
    // World step from one row to the next (xyz).
    up: vec4<f32>,
    // Grid width, height, the first row of this dispatch and its row count.
    size: vec4<u32>,
    // .x: 6, the taps of the material side's surface normal (src/compile/probe.rs).
    normal_taps: vec4<u32>,
}

// A storage buffer, not a uniform one: lavapipe recompiles a shader at every dispatch whose loop
// is bounded by a uniform buffer's value (normal_taps bounds graph_probe_normal's).
@group(0) @binding(0) var<storage, read> grid: ProbeGrid;
// @binding(1): probe_out, in the generated code.

@compute @workgroup_size(64)
fn main(@builtin(global_invocation_id) id: vec3<u32>) {
    let width = grid.size.x;
    let height = grid.size.y;
    if id.x >= width * grid.size.w {
        return;
    }
    let col = id.x % width;
    let row = grid.size.z + id.x / width;
    let p = grid.origin.xyz + f32(col) * grid.across.xyz + f32(row) * grid.up.xyz;
    graph_probe(p, row * width + col, width * height, grid.normal_taps.x);
}
