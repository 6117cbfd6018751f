// The march of shared/occlusion_march: MARCH_BLOCK_EXITS (0), MARCH_BATCHES (1) or
// MARCH_BATCHES_SKIPPING_BLOCKS (2); and whether the occlusion stage marches the air texels
// beside rock in its dispatch (SURFACE_WITH_LATTICE, shared/surface_texel); and whether the
// lighting pass takes the coarse lattice's occlusion at the fine lattice texels left
// NOT_MARCHED as it reads them, with no fill pass (LATTICE_FILL_IN_LIGHTING,
// shared/coarse_occlusion); and the texels a thread of the interpolating lighting pass lights
// along X (INTERPOLATE_TEXELS, 2 or 4; `interpolate` in shaders/lighting.wgsl). The fixed
// pipelines resolve the occlusion and lighting stages with the tuning's in place of this file
// (`MARCH_KIND_IMPORT` in src/gpu/stages.rs); as it stands: block exits, not, not, and two.

const MARCH: u32 = 0u;
const MARCH_SURFACE_WITH_LATTICE: bool = false;
const LATTICE_FILL_IN_LIGHTING: bool = false;
const INTERPOLATE_TEXELS: u32 = 2u;
