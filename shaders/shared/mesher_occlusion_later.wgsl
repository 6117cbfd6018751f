// Stands in for shared/mesher_occlusion where the mesher runs beside the occlusion march
// (`StageTuning::mesher_beside_march`): the vertex keeps its edge code (shared/mesh_edge) in
// place of its occlusion, which the mesher's occlusion pass (shared/mesh_occlusion) stores
// once the texels beside rock are lit.

fn vertex_occlusion_byte(air: vec3<i32>, code: u32) -> u32 {
    return code;
}
