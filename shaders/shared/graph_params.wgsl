// The graph's parameter buffer (`GraphParams`, generated with the graph: its slots, a
// `vec4<f32>` each) as a read-only storage buffer, which holds a graph of any size: the form
// of exported shaders. The app's own stages read it from a uniform buffer instead where the
// graph's slots fit in one (shared/graph_params_uniform, `compile::ParamsBinding`). Keep the
// group and binding in step with PARAMS_GROUP and PARAMS_BINDING in src/compile/mod.rs.

@group(1) @binding(0) var<storage, read> graph_params: GraphParams;
