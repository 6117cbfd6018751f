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

#[test]
fn variadic_and_reroute_definitions_are_checked() {
    use cascades::nodes::{variadic_index, variadic_port_name, NodeRegistry, MAX_VARIADIC_INPUTS};
    let reg = registry();
    for id in ["sum", "min", "max", "smooth_union"] {
        assert!(
            reg.get(id).unwrap().variadic,
            "{id} takes any number of inputs"
        );
    }
    let sum = reg.get("sum").unwrap();
    assert_eq!(sum.input_names(|_| false), ["a", "b"]);
    assert_eq!(sum.input_names(|n| n == "b"), ["a", "b", "c"]);
    assert_eq!(
        sum.input_names(|n| n == "z").len(),
        27,
        "a..z and one empty input"
    );
    assert_eq!(sum.input_names(|_| true).len(), MAX_VARIADIC_INPUTS);
    assert!(
        sum.input("c").is_some()
            && sum
                .input(&variadic_port_name(MAX_VARIADIC_INPUTS))
                .is_none()
    );
    for i in [0, 1, 25, 26, 27, 63, 700] {
        assert_eq!(variadic_index(&variadic_port_name(i)), Some(i));
    }
    assert_eq!(variadic_port_name(26), "aa");
    assert_eq!(variadic_index("value"), None);

    // Definitions that break the rules are refused with the reason.
    let bad = [
        (
            "variadic: true, inputs: [(name: \"a\", ty: Scalar), (name: \"c\", ty: Scalar)], outputs: [(name: \"r\", ty: Scalar)]",
            "exactly two inputs, 'a' and 'b'",
        ),
        (
            "variadic: true, inputs: [(name: \"a\", ty: Scalar), (name: \"b\", ty: Scalar)], outputs: [(name: \"r\", ty: Vec3)]",
            "one output of its inputs' type",
        ),
        (
            "role: Reroute, inputs: [(name: \"value\", ty: Scalar)], outputs: [(name: \"through\", ty: Vec3)]",
            "a reroute has one input, one output of the same type",
        ),
    ];
    for (fields, says) in bad {
        let text = format!(
            "(id: \"bad\", title: \"Bad\", category: \"math\", doc: \"\", {fields}, body: \"return a;\")"
        );
        let e = NodeRegistry::parse_def(std::path::Path::new("nodes/math/bad.ron"), &text)
            .unwrap_err()
            .to_string();
        assert!(e.contains(says), "{e}");
    }
}
