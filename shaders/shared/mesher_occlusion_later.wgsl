// Stands in for shared/mesher_occlusion where the mesher runs beside the occlusion march
// (`StageTuning::mesher_beside_march`): the vertex keeps its edge code (shared/mesh_edge) in
// place of its occlusion, which shaders/mesher_occlusion.wgsl stores once the lighting volume
// is done.

fn vertex_occlusion_byte(air: vec3<i32>, code: u32) -> u32 {
    return code;
}
