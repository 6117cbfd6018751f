// The texels of one volume-stage workgroup that march occlusion rays, packed together, and
// each marched by `cfg.ray_lanes` threads. Rays are marched in lockstep by the threads of a GPU
// warp (or of a CPU adapter's vector): with the marching texels scattered among ones that only
// interpolate, most threads of a marching warp would wait. So each thread first does its
// texel's cheap work or lists the texel here; the workgroup's threads then take the listed
// texels' work items in turn, `ray_lanes` a texel (lane l marches rays l, l + ray_lanes, ...),
// and the last lane of a texel to finish stores it. Adjacent threads take the same lane of
// adjacent listed texels (item j: lane j / listed of texel j % listed), so a warp marches one
// ray direction from texels a few apart: its samples lie side by side, in the same cache lines,
// and its rays end at about the same step. (With a texel's lanes on adjacent threads instead,
// a warp's samples went in as many directions as it had lanes: on an H200 at 96 x 256 x 96
// the lighting stage took 0.299 ms against 0.248, at 512^3 7.36 against 6.80 ms.)
// One lane a texel (CPU adapters, whose vectors gain nothing from shorter marches) is the
// plain march of one texel a thread; more lanes (GPUs) shorten each texel's march, where a
// warp of texels each marching all their rays leaves too few warps to hide the samples' wait.
// The importing stage declares `cfg: VolumeConfig` (shared/volume) and calls
// `march_list_begin` and `march_list_items` from uniform control flow:
//
//     let items = march_list_items();
//     for (var j = local; j < items; j += VOLUME_WORKGROUP_THREADS) {
//         let p = the point of thread march_item_texel(j)'s texel;
//         let total = march_item_done(j, march_escaped(p, march_item_lane(j), march_lanes()));
//         if total >= 0 { store total / cfg.rays }
//     }

var<workgroup> march_count: atomic<u32>;
var<workgroup> march_list: array<u32, VOLUME_WORKGROUP_THREADS>;
// Per listed texel: its lanes finished (bits 16 and up) and the rays that escaped (below).
var<workgroup> march_done: array<atomic<u32>, VOLUME_WORKGROUP_THREADS>;
// The texels listed, once `march_list_items` has counted them.
var<private> march_listed: u32;

// Threads that march one texel (at most 256; a texel has at most 64 rays, so the escaped
// count fits below bit 16).
fn march_lanes() -> u32 {
    return clamp(cfg.ray_lanes, 1u, 256u);
}

// Empties the list (thread `local` of the workgroup; every thread calls it).
fn march_list_begin(local: u32) {
    if local == 0u {
        atomicStore(&march_count, 0u);
    }
    atomicStore(&march_done[local], 0u);
    workgroupBarrier();
}

// Lists thread `local`'s texel to be marched.
fn march_list_add(local: u32) {
    march_list[atomicAdd(&march_count, 1u)] = local;
}

// Once every thread has listed its texel or not (every thread calls it): the work items, a
// listed texel's lanes each.
fn march_list_items() -> u32 {
    workgroupBarrier();
    march_listed = atomicLoad(&march_count);
    return march_listed * march_lanes();
}

// The listed texel work item j marches a lane of.
fn march_item(j: u32) -> u32 {
    return j % max(march_listed, 1u);
}

// The thread whose texel work item j marches.
fn march_item_texel(j: u32) -> u32 {
    return march_list[march_item(j)];
}

// Which lane of its texel work item j is.
fn march_item_lane(j: u32) -> u32 {
    return j / max(march_listed, 1u);
}

// Adds the rays that escaped in work item j to its texel's count: the texel's total if j is
// the last of its lanes to finish, else -1.
fn march_item_done(j: u32, escaped: u32) -> i32 {
    let before = atomicAdd(&march_done[march_item(j)], (1u << 16u) | escaped);
    return select(-1, i32((before & 0xffffu) + escaped), (before >> 16u) + 1u == march_lanes());
}
