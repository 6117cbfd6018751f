// The march of shared/occlusion_march: MARCH_BLOCK_EXITS (0), MARCH_BATCHES (1) or
// MARCH_BATCHES_SKIPPING_BLOCKS (2). The fixed pipelines resolve the occlusion and lighting
// stages with the tuning's march in place of this file (`MARCH_KIND_IMPORT` in
// src/gpu/stages.rs); as it stands it is the block exits.

const MARCH: u32 = 0u;
