// Most cell rows one mesher thread classifies (shaders/mesher.wgsl; `cfg.rows_per_thread` is at
// most this), and the vertices it writes at a time: 1, or 3 (a triangle). The fixed pipelines
// resolve the mesher with the tuning's in place of this file (`StageTuning::mesher_rows` and
// `mesher_triangles`, `MESHER_ROWS_IMPORT` in src/gpu/stages.rs).

const MAX_ROWS_PER_THREAD: u32 = 4u;
const VERTICES_PER_THREAD: u32 = 1u;
