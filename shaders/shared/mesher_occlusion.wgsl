// How the mesher (shaders/mesher.wgsl) fills a vertex's occlusion byte (shared/vertex): read
// from the lighting volume at its edge's air corner, the lighting stage being done. Where the
// mesher runs beside the occlusion march instead (`StageTuning::mesher_beside_march`),
// shared/mesher_occlusion_later stands in for this file.

@group(1) @binding(0) var lighting_tex: texture_3d<f32>;

// The occlusion byte of a vertex whose edge's air corner is texel `air` (texture coordinates)
// and whose edge code is `code` (shared/mesh_edge).
fn vertex_occlusion_byte(air: vec3<i32>, code: u32) -> u32 {
    return occlusion_byte(textureLoad(lighting_tex, air, 0).w);
}
