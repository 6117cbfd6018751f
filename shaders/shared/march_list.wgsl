// The texels of one volume-stage workgroup that march occlusion rays, packed together. Rays
// are marched a texel to a thread, and the threads of a GPU warp (or of a CPU adapter's vector)
// run in lockstep: with the marching texels scattered among ones that only interpolate, most
// threads of a marching warp would wait. So each thread first does its texel's cheap work or
// lists the texel here, and then the first threads of the workgroup march the listed ones, a
// texel each: the same march at the same texels, in fewer warps. The importing stage uses the
// volume workgroup (shared/volume) and calls the three functions below from uniform control
// flow, `march_list_begin` first.

var<workgroup> march_count: atomic<u32>;
var<workgroup> march_list: array<u32, VOLUME_WORKGROUP_THREADS>;

// Empties the list (thread `local` of the workgroup; every thread calls it).
fn march_list_begin(local: u32) {
    if local == 0u {
        atomicStore(&march_count, 0u);
    }
    workgroupBarrier();
}

// Lists thread `local`'s texel to be marched.
fn march_list_add(local: u32) {
    march_list[atomicAdd(&march_count, 1u)] = local;
}

// Once every thread has listed its texel or not: the thread whose texel thread `local`
// marches, or -1 (every thread calls it).
fn march_list_take(local: u32) -> i32 {
    workgroupBarrier();
    let listed = atomicLoad(&march_count);
    return select(-1, i32(march_list[local]), local < listed);
}
