//! The node library: every node type the product promises is there.

mod common;

use common::*;

#[test]
fn node_library_is_complete() {
    let reg = registry();
    assert!(reg.len() >= 30, "only {} node types", reg.len());
    for id in [
        "position",
        "constant",
        "graph_seed",
        "pillar",
        "negative_channel",
        "outer_wall",
        "helix",
        "shelves",
        "sphere",
        "box",
        "plane",
        "cylinder",
        "torus",
        "noise_octave",
        "fbm",
        "ridged",
        "turbulence",
        "domain_warp",
        "twist",
        "transform",
        "repeat",
        "terrace",
        "add",
        "subtract",
        "multiply",
        "scale",
        "min",
        "max",
        "smooth_union",
        "smooth_subtract",
        "clamp",
        "remap",
        "abs",
        "negate",
        "mix",
        "triplanar",
        "color",
        "height_gradient",
        "slope_moss",
        "occlusion",
        "color_noise",
        "wetness_response",
        "material_output",
        "density_output",
    ] {
        assert!(reg.get(id).is_some(), "missing node type {id}");
    }
}
