// Types every generated module shares: the surface point a material is evaluated at (also the
// context `ctx` that node bodies see in `density`, with a zero normal) and the material result.
// Keep in sync with src/compile/mod.rs (MATERIAL_FIELDS) and the rock renderer.

struct Surface {
    position: vec3<f32>,
    normal: vec3<f32>,
    // Fraction of rays that escape the rock: 1 open, 0 buried.
    occlusion: f32,
    // 0 dry .. 1 soaked.
    wetness: f32,
}

struct Material {
    albedo: vec3<f32>,
    specular: f32,
    spec_power: f32,
    bump: f32,
}

fn default_material(s: Surface) -> Material {
    let up = saturate(s.normal.y);
    let albedo = mix(vec3<f32>(0.42, 0.38, 0.33), vec3<f32>(0.5, 0.47, 0.42), up);
    return Material(albedo, 0.25, 24.0, 0.5);
}
