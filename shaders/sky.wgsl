// Sky: a full-screen triangle at the far plane, drawn after the rock where it left the depth
// cleared (so the pixels behind the rock are not shaded twice), coloured by view direction
// (shared/frame's sky_color: zenith blue, a horizon warmed towards the sun, a glow and the sun's
// disc in the first light's direction), the same sky the rock's ambient light and fog use.

//#import shared/frame

struct SkyOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) ndc: vec2<f32>,
}

@vertex
fn vs_main(@builtin(vertex_index) i: u32) -> SkyOut {
    let uv = vec2<f32>(f32((i << 1u) & 2u), f32(i & 2u));
    var out: SkyOut;
    out.ndc = uv * 2.0 - 1.0;
    out.clip = vec4<f32>(out.ndc, 1.0, 1.0);
    return out;
}

@fragment
fn fs_main(v: SkyOut) -> @location(0) vec4<f32> {
    let far = frame.inv_view_proj * vec4<f32>(v.ndc, 1.0, 1.0);
    let near = frame.inv_view_proj * vec4<f32>(v.ndc, 0.0, 1.0);
    let dir = normalize(far.xyz / far.w - near.xyz / near.w);
    return vec4<f32>(present(sky_color(dir), v.clip.xy), 1.0);
}
