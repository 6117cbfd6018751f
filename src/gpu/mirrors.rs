//! The Rust mirrors of GPU structs against their WGSL: every `#[repr(C)]` + `Pod` record the
//! stages upload or read back has the size and field offsets naga lays out for the WGSL struct
//! of the same role (the stage's text as the import resolver gives it). A field added,
//! dropped, retyped or reordered on either side fails here rather than on the GPU.

use super::stages::{
    mesher_rows_source, mesher_rows_within, mesher_workgroup_bytes, FrameUniform, VolumeConfig,
    WetVolumeUniform, MAX_RAYS, MESHER_ROWS_IMPORT, ROCK_VERTEX, VOLUME_WORKGROUP,
};
use super::swarm::{Dragonfly, MeshVertex, SwarmConfig};
use super::water::{Control, Particle, WaterParams};
use crate::compile::shaders::ShaderLibrary;
use crate::volume::mc::PackedVertex;
use std::mem::{offset_of, size_of};

/// `(WGSL member, Rust offset)` of fields with the same name on both sides.
macro_rules! same {
    ($ty:ty; $($field:ident),* $(,)?) => {
        [$((stringify!($field), offset_of!($ty, $field))),*]
    };
}

/// `shader` resolved with its imports (and the `extra` files) and parsed by naga.
fn parsed(shader: &str, extra: &[(&str, &str)]) -> naga::Module {
    let text = ShaderLibrary::embedded()
        .resolve(shader, extra)
        .unwrap_or_else(|e| panic!("resolving {shader}: {e}"));
    naga::front::wgsl::parse_str(&text)
        .unwrap_or_else(|e| panic!("parsing {shader}: {}", e.emit_to_string(&text)))
}

/// The size and member offsets naga gives struct `name` of `shader` (resolved with its
/// imports).
fn wgsl_layout(shader: &str, name: &str) -> (usize, Vec<(String, usize)>) {
    let module = parsed(shader, &[]);
    let ty = module
        .types
        .iter()
        .find_map(|(_, t)| (t.name.as_deref() == Some(name)).then_some(&t.inner))
        .unwrap_or_else(|| panic!("{shader} declares no struct {name}"));
    let naga::TypeInner::Struct { members, span } = ty else {
        panic!("{name} in {shader} is not a struct");
    };
    let members = members
        .iter()
        .map(|m| (m.name.clone().unwrap_or_default(), m.offset as usize))
        .collect();
    (*span as usize, members)
}

/// Asserts that a Rust mirror of `size` bytes with fields `fields` (WGSL member name, Rust
/// offset) matches struct `name` of `shader` member for member.
fn check(shader: &str, name: &str, size: usize, fields: &[(&str, usize)]) {
    let (span, members) = wgsl_layout(shader, name);
    assert_eq!(
        size, span,
        "{name}: Rust mirror is {size} bytes, WGSL ({shader}) {span}"
    );
    let mut listed: Vec<&str> = fields.iter().map(|(n, _)| *n).collect();
    listed.sort_unstable();
    let mut declared: Vec<&str> = members.iter().map(|(n, _)| n.as_str()).collect();
    declared.sort_unstable();
    assert_eq!(
        listed, declared,
        "{name}: the Rust fields checked must be the WGSL members ({shader})"
    );
    for (member, wgsl_offset) in &members {
        let rust_offset = fields
            .iter()
            .find(|(n, _)| n == member)
            .map(|(_, o)| *o)
            .unwrap_or_default();
        assert_eq!(
            rust_offset, *wgsl_offset,
            "{name}.{member}: Rust offset {rust_offset}, WGSL ({shader}) {wgsl_offset}"
        );
    }
}

#[test]
fn volume_config_matches_shared_volume() {
    let fields = same!(VolumeConfig; dims, window_first, voxel_size, first, count, chunk_rows,
        ray_length, samples, rays, vertex_capacity, slots, rows_per_thread, march_surface,
        ray_lanes);
    check(
        "shared/volume",
        "VolumeConfig",
        size_of::<VolumeConfig>(),
        &fields,
    );
}

/// The volume stages' entry points run in workgroups of the shape their dispatches count.
#[test]
fn volume_stages_run_in_the_workgroups_their_dispatches_count() {
    // The density stage imports the graph's functions: a plane stands in for them.
    let graph = [("graph", "fn density(p: vec3<f32>) -> f32 { return -p.y; }")];
    let stages = [
        ("density", "main"),
        ("occlusion", "main"),
        ("occlusion", "fill"),
        ("lighting", "main"),
        ("lighting", "interpolate"),
    ];
    for (stage, entry) in stages {
        let module = parsed(stage, &graph);
        let found = module
            .entry_points
            .iter()
            .find(|e| e.name == entry)
            .unwrap_or_else(|| panic!("{stage} has no {entry}"));
        assert_eq!(found.workgroup_size, VOLUME_WORKGROUP, "{stage} {entry}");
    }
}

#[test]
fn frame_uniform_matches_shared_frame() {
    let fields = same!(FrameUniform; view_proj, inv_view_proj, eye, light_dirs, light_colors,
        params, clip);
    check("shared/frame", "Frame", size_of::<FrameUniform>(), &fields);
}

#[test]
fn wet_volume_matches_shared_wetness() {
    let fields = same!(WetVolumeUniform; dims, cell);
    check(
        "shared/wetness",
        "WetVolume",
        size_of::<WetVolumeUniform>(),
        &fields,
    );
}

#[test]
fn occlusion_rays_match_the_uniform() {
    let (span, _) = wgsl_layout("occlusion", "RayDirs");
    assert_eq!(span, size_of::<[[f32; 4]; MAX_RAYS]>());
}

#[test]
fn mesh_vertex_matches_the_mesher_and_the_rock_vertex_layout() {
    let fields = same!(PackedVertex; position, normal_occlusion);
    check(
        "shared/vertex",
        "PackedVertex",
        size_of::<PackedVertex>(),
        &fields,
    );
    assert_eq!(ROCK_VERTEX.array_stride as usize, size_of::<PackedVertex>());
    let offsets: Vec<u64> = ROCK_VERTEX.attributes.iter().map(|a| a.offset).collect();
    let expected = [
        offset_of!(PackedVertex, position),
        offset_of!(PackedVertex, normal_occlusion),
    ]
    .map(|o| o as u64);
    assert_eq!(offsets, expected);
}

#[test]
fn water_records_match_shared_water() {
    let mut fields = same!(Particle; position, velocity, age, id, normal, blend, life).to_vec();
    fields.push(("kind", offset_of!(Particle, kind_bits)));
    check("shared/water", "Particle", size_of::<Particle>(), &fields);

    let mut fields = same!(WaterParams; dims, window_first, wet_dims, voxel_size, gravity, dt,
        time, random_seed, capacity, generation, inject_count, frame, dry_per_step,
        wet_per_particle)
    .to_vec();
    let pad = offset_of!(WaterParams, pad);
    fields.extend([("pad0", pad), ("pad1", pad + 4)]);
    check(
        "shared/water",
        "WaterParams",
        size_of::<WaterParams>(),
        &fields,
    );
}

#[test]
fn water_control_matches_the_simulation() {
    let mut fields = same!(Control; count, appended, next_id, dropped, blocked, culled).to_vec();
    let pad = offset_of!(Control, pad);
    fields.extend([("pad0", pad), ("pad1", pad + 4)]);
    check("water_sim", "Control", size_of::<Control>(), &fields);
}

#[test]
fn swarm_records_match_shared_swarm() {
    let fields = same!(Dragonfly; position, phase, velocity, id);
    check("shared/swarm", "Dragonfly", size_of::<Dragonfly>(), &fields);
    let fields = same!(SwarmConfig; attractors, lo, hi, eye, dims, window_first, count, seed,
        step, list_capacity, speed, size, lod_near, lod_far, lod_vertices);
    check(
        "shared/swarm",
        "SwarmConfig",
        size_of::<SwarmConfig>(),
        &fields,
    );
    let fields = same!(MeshVertex; position, normal);
    check(
        "shared/swarm",
        "MeshVertex",
        size_of::<MeshVertex>(),
        &fields,
    );
}

/// The check itself catches a reordering: a mirror with two fields swapped fails.
#[test]
#[should_panic(expected = "Rust offset")]
fn a_reordered_field_fails() {
    #[repr(C)]
    struct Reordered {
        cell: f32,
        dims: [u32; 3],
    }
    let fields = same!(Reordered; dims, cell);
    check(
        "shared/wetness",
        "WetVolume",
        size_of::<Reordered>(),
        &fields,
    );
}

/// The mesher's workgroup memory at each row count is what `mesher_workgroup_bytes` says (the
/// tuning halves the rows until it fits an adapter's limit).
#[test]
fn mesher_workgroup_memory_is_as_counted() {
    for (rows, triangles) in [(1, false), (2, true), (4, false), (8, true), (16, true)] {
        let text = mesher_rows_source(rows, triangles);
        let module = parsed("mesher", &[(MESHER_ROWS_IMPORT, text.as_str())]);
        let mut layouter = naga::proc::Layouter::default();
        layouter.update(module.to_ctx()).unwrap();
        let bytes: u32 = module
            .global_variables
            .iter()
            .filter(|(_, v)| v.space == naga::AddressSpace::WorkGroup)
            .map(|(_, v)| layouter[v.ty].size)
            .sum();
        assert_eq!(bytes, mesher_workgroup_bytes(rows), "{rows} rows");
    }
    assert_eq!(mesher_rows_within(16, 16_384), 8);
    assert_eq!(mesher_rows_within(16, 32_768), 16);
    assert_eq!(mesher_rows_within(4, 16_384), 4);
    assert_eq!(mesher_rows_within(16, 100), 1);
}
