// Most cell rows one mesher thread classifies (shaders/mesher.wgsl; `cfg.rows_per_thread` is at
// most this). The fixed pipelines resolve the mesher with the tuning's in place of this file
// (`StageTuning::mesher_rows`, `MESHER_ROWS_IMPORT` in src/gpu/stages.rs).

const MAX_ROWS_PER_THREAD: u32 = 4u;
