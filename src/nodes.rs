//! The node library as data: [`NodeDef`] (one RON file per node type under `nodes/<category>/`)
//! and the [`NodeRegistry`] that loads them at start-up. Adding a node type is adding a file;
//! no Rust changes. This module knows nothing of egui or wgpu.

use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::fmt;
use std::path::{Path, PathBuf};

/// The type of a port or parameter value as the graph sees it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, PartialOrd, Ord)]
pub enum PortType {
    /// A scalar field value (`f32`), e.g. a density.
    Scalar,
    /// A 2-vector (`vec2<f32>`).
    Vec2,
    /// A 3-vector (`vec3<f32>`): positions, warps, directions.
    Vec3,
    /// A linear RGB colour (`vec3<f32>` in WGSL, but not interchangeable with `Vec3` in the graph).
    Color,
}

impl PortType {
    /// The WGSL type this port becomes.
    pub fn wgsl(self) -> &'static str {
        match self {
            PortType::Scalar => "f32",
            PortType::Vec2 => "vec2<f32>",
            PortType::Vec3 | PortType::Color => "vec3<f32>",
        }
    }

    /// Number of `f32` components.
    pub fn components(self) -> usize {
        match self {
            PortType::Scalar => 1,
            PortType::Vec2 => 2,
            PortType::Vec3 | PortType::Color => 3,
        }
    }

    /// The WGSL zero of this type (what a muted node passes when it has no input to pass).
    pub fn zero_wgsl(self) -> &'static str {
        match self {
            PortType::Scalar => "0.0",
            PortType::Vec2 => "vec2<f32>(0.0)",
            PortType::Vec3 | PortType::Color => "vec3<f32>(0.0)",
        }
    }

    /// Lower-case name used in messages and the node finder.
    pub fn name(self) -> &'static str {
        match self {
            PortType::Scalar => "scalar",
            PortType::Vec2 => "vec2",
            PortType::Vec3 => "vec3",
            PortType::Color => "colour",
        }
    }
}

impl fmt::Display for PortType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The type of a node parameter (a value stored in the parameter buffer, never in WGSL text).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum ParamType {
    /// One `f32`.
    Scalar,
    /// A whole number, stored as `f32` and handed to the body as `i32`.
    Int,
    /// Two `f32`.
    Vec2,
    /// Three `f32`.
    Vec3,
    /// Linear RGB in [0, 1].
    Color,
    /// An orientation: Euler angles about X, Y and Z in degrees (three `f32` in files and the
    /// editor). The body sees its rotation matrix, `mat3x3<f32>` (Z * Y * X, as
    /// `rotation_euler` in shared/math builds it), which the parameter buffer holds as a unit
    /// quaternion worked out once on the CPU: no trigonometry per sample.
    Rotation,
}

impl ParamType {
    /// Number of `f32` components the value has.
    pub fn components(self) -> usize {
        match self {
            ParamType::Scalar | ParamType::Int => 1,
            ParamType::Vec2 => 2,
            ParamType::Vec3 | ParamType::Color | ParamType::Rotation => 3,
        }
    }

    /// The parameter-buffer slot of a value of this type (its components, zero-padded; a
    /// rotation's unit quaternion x, y, z, w).
    pub fn slot(self, components: &[f32]) -> [f32; 4] {
        if self == ParamType::Rotation {
            let [x, y, z] =
                [0, 1, 2].map(|i| components.get(i).copied().unwrap_or(0.0).to_radians());
            let q = glam::Quat::from_rotation_z(z)
                * glam::Quat::from_rotation_y(y)
                * glam::Quat::from_rotation_x(x);
            return q.normalize().to_array();
        }
        let mut slot = [0.0; 4];
        for (dst, src) in slot.iter_mut().zip(components) {
            *dst = *src;
        }
        slot
    }

    /// The WGSL type the body sees.
    pub fn wgsl(self) -> &'static str {
        match self {
            ParamType::Scalar => "f32",
            ParamType::Int => "i32",
            ParamType::Vec2 => "vec2<f32>",
            ParamType::Vec3 | ParamType::Color => "vec3<f32>",
            ParamType::Rotation => "mat3x3<f32>",
        }
    }
}

/// A parameter value: one number, or a short list of numbers for vector and colour params.
/// Written in RON as `1.5` or `[0.2, 0.3, 0.4]`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum ParamValue {
    /// A single number (scalar and int params).
    Scalar(f32),
    /// Several numbers (vec2, vec3, colour).
    Vector(Vec<f32>),
}

impl ParamValue {
    /// The components, whatever the shape.
    pub fn components(&self) -> &[f32] {
        match self {
            ParamValue::Scalar(v) => std::slice::from_ref(v),
            ParamValue::Vector(v) => v,
        }
    }

    /// Build the canonical value for a list of components (one component gives a scalar).
    pub fn from_components(c: &[f32]) -> Self {
        if c.len() == 1 {
            ParamValue::Scalar(c[0])
        } else {
            ParamValue::Vector(c.to_vec())
        }
    }
}

// By hand rather than `untagged`, so a wrong value is reported as what was expected instead
// of "data did not match any variant of untagged enum ParamValue".
impl<'de> Deserialize<'de> for ParamValue {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        use serde::de::{Error, SeqAccess, Visitor};
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ParamValue;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number or a list of numbers, like 0.5 or [0.1, 0.2, 0.3]")
            }
            fn visit_f64<E: Error>(self, v: f64) -> Result<ParamValue, E> {
                Ok(ParamValue::Scalar(v as f32))
            }
            fn visit_i64<E: Error>(self, v: i64) -> Result<ParamValue, E> {
                Ok(ParamValue::Scalar(v as f32))
            }
            fn visit_u64<E: Error>(self, v: u64) -> Result<ParamValue, E> {
                Ok(ParamValue::Scalar(v as f32))
            }
            fn visit_i128<E: Error>(self, v: i128) -> Result<ParamValue, E> {
                Ok(ParamValue::Scalar(v as f32))
            }
            fn visit_u128<E: Error>(self, v: u128) -> Result<ParamValue, E> {
                Ok(ParamValue::Scalar(v as f32))
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<ParamValue, A::Error> {
                let mut v = Vec::new();
                while let Some(c) = a.next_element::<f32>()? {
                    v.push(c);
                }
                Ok(ParamValue::Vector(v))
            }
        }
        d.deserialize_any(V)
    }
}

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Scalar(v) => write!(f, "{v}"),
            ParamValue::Vector(v) => {
                let parts: Vec<String> = v.iter().map(|c| c.to_string()).collect();
                write!(f, "[{}]", parts.join(", "))
            }
        }
    }
}

/// What an unconnected input evaluates to.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum InputDefault {
    /// The point being evaluated (world position in `density`, surface position in `material`).
    Position,
    /// The surface normal (zero inside `density`, where there is no surface yet).
    Normal,
    /// A constant scalar.
    Scalar(f32),
    /// A constant vec2.
    Vec2(f32, f32),
    /// A constant vec3.
    Vec3(f32, f32, f32),
    /// A constant colour.
    Color(f32, f32, f32),
}

impl InputDefault {
    /// The zero of port type `ty`.
    pub fn zero(ty: PortType) -> Self {
        match ty {
            PortType::Scalar => InputDefault::Scalar(0.0),
            PortType::Vec2 => InputDefault::Vec2(0.0, 0.0),
            PortType::Vec3 => InputDefault::Vec3(0.0, 0.0, 0.0),
            PortType::Color => InputDefault::Color(0.0, 0.0, 0.0),
        }
    }

    /// The WGSL expression for this default, given the name of the context variable.
    pub fn wgsl(&self, ctx: &str) -> String {
        match self {
            InputDefault::Position => format!("{ctx}.position"),
            InputDefault::Normal => format!("{ctx}.normal"),
            InputDefault::Scalar(v) => wgsl_f32(*v),
            InputDefault::Vec2(a, b) => format!("vec2<f32>({}, {})", wgsl_f32(*a), wgsl_f32(*b)),
            InputDefault::Vec3(a, b, c) | InputDefault::Color(a, b, c) => format!(
                "vec3<f32>({}, {}, {})",
                wgsl_f32(*a),
                wgsl_f32(*b),
                wgsl_f32(*c)
            ),
        }
    }

    fn port_type(&self) -> Option<PortType> {
        match self {
            InputDefault::Position | InputDefault::Normal => None,
            InputDefault::Scalar(_) => Some(PortType::Scalar),
            InputDefault::Vec2(..) => Some(PortType::Vec2),
            InputDefault::Vec3(..) => Some(PortType::Vec3),
            InputDefault::Color(..) => Some(PortType::Color),
        }
    }
}

/// Formats an `f32` as a WGSL literal that always parses as a float.
pub fn wgsl_f32(v: f32) -> String {
    let s = format!("{v:?}");
    if s.contains('.') || s.contains('e') || s.contains("inf") || s.contains("NaN") {
        s
    } else {
        format!("{s}.0")
    }
}

/// An input port of a node type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct InputDef {
    /// Identifier used in the body and in graph files.
    pub name: String,
    /// Port type.
    pub ty: PortType,
    /// Value when unconnected; `None` makes the input required.
    #[serde(default)]
    pub default: Option<InputDefault>,
    /// Hover text.
    #[serde(default)]
    pub doc: String,
}

/// A numeric parameter of a node type (lives in the parameter buffer).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ParamDef {
    /// Identifier used in the body and in graph files.
    pub name: String,
    /// Parameter type.
    pub ty: ParamType,
    /// Default value.
    pub default: ParamValue,
    /// Lowest allowed value of every component.
    pub min: f32,
    /// Highest allowed value of every component.
    pub max: f32,
    /// Hover text.
    #[serde(default)]
    pub doc: String,
}

/// An output port of a node type.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OutputDef {
    /// Identifier used by consumers and in graph files.
    pub name: String,
    /// Port type.
    pub ty: PortType,
}

/// What a node type is for, as the compiler sees it.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum NodeRole {
    /// An ordinary function node.
    #[default]
    Function,
    /// The density output (exactly one per graph); its body returns the `f32` density.
    DensityOutput,
    /// The material output (at most one per graph); its body returns a `Material`.
    MaterialOutput,
    /// A reroute: one input passed unchanged to one output of the same type, drawn as a small
    /// knot on a wire so that long wires can be routed; the compiler emits no call for it.
    Reroute,
    /// Inside a subgraph: its inputs, as outputs of this node (see [`NodeDef::group_input_def`]).
    /// Never written in a node file.
    GroupInput,
    /// Inside a subgraph: its outputs, as inputs of this node (see
    /// [`NodeDef::group_output_def`]). Never written in a node file.
    GroupOutput,
}

impl NodeRole {
    /// Whether this is one of the graph's output nodes (Density Output, Material Output).
    pub fn is_output(self) -> bool {
        matches!(self, NodeRole::DensityOutput | NodeRole::MaterialOutput)
    }

    /// Whether this is a subgraph's Group Input or Group Output node.
    pub fn is_group_port(self) -> bool {
        matches!(self, NodeRole::GroupInput | NodeRole::GroupOutput)
    }
}

/// Type id of the Group Input node inside a subgraph.
pub const GROUP_INPUT: &str = "group_input";
/// Type id of the Group Output node inside a subgraph.
pub const GROUP_OUTPUT: &str = "group_output";
/// Most levels of subgraphs inside subgraphs.
pub const MAX_SUBGRAPH_DEPTH: usize = 32;

/// A node inside a subgraph, as its file stores it (the same record as a graph file's node).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename = "node")]
pub struct SubgraphNode {
    /// Id, unique within the subgraph.
    pub id: u32,
    /// Node type id.
    #[serde(rename = "type")]
    pub kind: String,
    /// Param values that differ from the type's defaults.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub params: BTreeMap<String, ParamValue>,
    /// Position in the editor, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub pos: Option<[f32; 2]>,
    /// Muted (bypassed).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub muted: bool,
}

/// The graph that defines a node type (a subgraph) in place of a WGSL body. Its
/// [`GROUP_INPUT`] node's outputs are the type's inputs, its [`GROUP_OUTPUT`] node's inputs
/// the type's outputs, and each of the type's params sets one param of a node inside.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(rename = "graph")]
pub struct SubgraphDef {
    /// The nodes inside.
    #[serde(default)]
    pub nodes: Vec<SubgraphNode>,
    /// Edges as `(from node, from output, to node, to input)`.
    #[serde(default)]
    pub edges: Vec<(u32, String, u32, String)>,
    /// Exposed params: the type's param name -> the params of nodes inside it sets, as
    /// `(node, param)` (one or more, all of one type).
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub exposed: BTreeMap<String, Vec<(u32, String)>>,
}

impl SubgraphDef {
    /// The node with this id.
    pub fn node(&self, id: u32) -> Option<&SubgraphNode> {
        self.nodes.iter().find(|n| n.id == id)
    }

    /// The node types used inside, sorted and without repeats.
    pub fn kinds(&self) -> Vec<&str> {
        let mut k: Vec<&str> = self.nodes.iter().map(|n| n.kind.as_str()).collect();
        k.sort_unstable();
        k.dedup();
        k
    }
}

/// A node type, as written in `nodes/<category>/<id>.ron`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NodeDef {
    /// Unique id (`[a-z][a-z0-9_]*`), equal to the file stem.
    pub id: String,
    /// Title shown on the node.
    pub title: String,
    /// Category, equal to the folder name.
    pub category: String,
    /// One-line description.
    pub doc: String,
    /// Function node or one of the outputs.
    #[serde(default)]
    pub role: NodeRole,
    /// Input ports.
    #[serde(default)]
    pub inputs: Vec<InputDef>,
    /// Parameters (buffer-backed).
    #[serde(default)]
    pub params: Vec<ParamDef>,
    /// Output ports.
    #[serde(default)]
    pub outputs: Vec<OutputDef>,
    /// Whether the node takes any number of inputs `a`, `b`, `c`, ... (up to
    /// [`MAX_VARIADIC_INPUTS`]): the definition has exactly the two inputs `a` and `b` of one
    /// type and an output of that type, its body combines `a` and `b`, and the compiler applies
    /// it left to right (`f(f(a, b), c)`...) over every connected input. A new empty input
    /// appears in the editor when the last one is connected.
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub variadic: bool,
    /// Shared helper files from `shaders/shared/` the body calls (e.g. `"noise"`).
    #[serde(default)]
    pub imports: Vec<String>,
    /// WGSL statements of the function body. It sees `ctx: Ctx`, the inputs and params by name.
    /// One output: `return` it. Several outputs: assign `out.<name>`. Empty for a node type
    /// defined by a [`graph`](Self::graph).
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub body: String,
    /// The graph that defines this node type instead of a body (a subgraph).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub graph: Option<SubgraphDef>,
    /// File the definition was loaded from (not serialised).
    #[serde(skip)]
    pub source: PathBuf,
}

impl NodeDef {
    /// The WGSL name of the function the compiler wraps the body in.
    pub fn fn_name(&self) -> String {
        format!("node_{}", self.id)
    }

    /// The WGSL name of the output struct (only for several outputs).
    pub fn out_struct_name(&self) -> String {
        format!("Out_{}", self.id)
    }

    /// Finds an input by name. For a [`variadic`](Self::variadic) node, the inputs after `b`
    /// (`c`, `d`, ...) are described by `b`'s definition.
    pub fn input(&self, name: &str) -> Option<&InputDef> {
        self.inputs.iter().find(|i| i.name == name).or_else(|| {
            let extra = self.variadic
                && variadic_index(name).is_some_and(|i| (2..MAX_VARIADIC_INPUTS).contains(&i));
            extra.then(|| self.inputs.last()).flatten()
        })
    }

    /// The input a muted node of this type passes to `output`: its first input of the output's
    /// type (`None`: it passes that type's zero).
    pub fn bypass_input(&self, output: &OutputDef) -> Option<&InputDef> {
        self.inputs.iter().find(|i| i.ty == output.ty)
    }

    /// Where an input comes in the node's list of inputs (for a stable order of edges and
    /// rows); `None` for a name the node does not have.
    pub fn input_rank(&self, name: &str) -> Option<usize> {
        if self.variadic {
            return variadic_index(name).filter(|i| *i < MAX_VARIADIC_INPUTS);
        }
        self.inputs.iter().position(|i| i.name == name)
    }

    /// The names of the inputs a node of this type shows, given which of its inputs are
    /// connected: the declared ones; for a variadic node `a`, `b`, ... up to one past the last
    /// connected input (at least two, at most [`MAX_VARIADIC_INPUTS`]).
    pub fn input_names(&self, connected: impl Fn(&str) -> bool) -> Vec<String> {
        if !self.variadic {
            return self.inputs.iter().map(|i| i.name.clone()).collect();
        }
        let last = (0..MAX_VARIADIC_INPUTS)
            .rev()
            .find(|i| connected(&variadic_port_name(*i)));
        let count = last.map_or(2, |l| l + 2).clamp(2, MAX_VARIADIC_INPUTS);
        (0..count).map(variadic_port_name).collect()
    }

    /// Whether this node type is defined by a graph rather than a WGSL body.
    pub fn is_subgraph(&self) -> bool {
        self.graph.is_some()
    }

    /// The field of this type's output struct (several outputs) that holds output `port`: the
    /// port's name, prefixed `out_` for a subgraph (whose port names are the user's and may be
    /// WGSL keywords such as `union`).
    pub fn output_field(&self, port: &str) -> String {
        if self.is_subgraph() {
            format!("out_{port}")
        } else {
            port.to_owned()
        }
    }

    /// The WGSL name of a subgraph's function.
    pub fn subgraph_fn_name(&self) -> String {
        format!("subgraph_{}", self.id)
    }

    /// The Group Input node inside this subgraph: one output per input of the type.
    pub fn group_input_def(&self) -> NodeDef {
        NodeDef {
            id: GROUP_INPUT.into(),
            title: "Group Input".into(),
            category: "group".into(),
            doc: format!("The inputs of '{}'.", self.title),
            role: NodeRole::GroupInput,
            inputs: Vec::new(),
            params: Vec::new(),
            outputs: self
                .inputs
                .iter()
                .map(|i| OutputDef {
                    name: i.name.clone(),
                    ty: i.ty,
                })
                .collect(),
            variadic: false,
            imports: Vec::new(),
            body: String::new(),
            graph: None,
            source: self.source.clone(),
        }
    }

    /// The Group Output node inside this subgraph: one input per output of the type (an open
    /// one gives its type's zero).
    pub fn group_output_def(&self) -> NodeDef {
        NodeDef {
            id: GROUP_OUTPUT.into(),
            title: "Group Output".into(),
            category: "group".into(),
            doc: format!("The outputs of '{}'.", self.title),
            role: NodeRole::GroupOutput,
            inputs: self
                .outputs
                .iter()
                .map(|o| InputDef {
                    name: o.name.clone(),
                    ty: o.ty,
                    default: Some(InputDefault::zero(o.ty)),
                    doc: String::new(),
                })
                .collect(),
            params: Vec::new(),
            outputs: Vec::new(),
            variadic: false,
            imports: Vec::new(),
            body: String::new(),
            graph: None,
            source: self.source.clone(),
        }
    }

    /// Finds an output by name.
    pub fn output(&self, name: &str) -> Option<&OutputDef> {
        self.outputs.iter().find(|o| o.name == name)
    }

    /// Finds a param by name.
    pub fn param(&self, name: &str) -> Option<&ParamDef> {
        self.params.iter().find(|p| p.name == name)
    }

    /// Checks the definition's own consistency (names, defaults, ranges; for a graph-defined
    /// type, what can be checked without the other types).
    pub fn check(&self) -> Result<(), String> {
        if !is_ident(&self.id) {
            return Err(format!("id '{}' must match [a-z][a-z0-9_]*", self.id));
        }
        if self.id == GROUP_INPUT || self.id == GROUP_OUTPUT {
            return Err(format!(
                "id '{}' is taken by the nodes inside every subgraph",
                self.id
            ));
        }
        // Inputs and params share the function's argument list; outputs are fields of their own.
        let args = self
            .inputs
            .iter()
            .map(|i| &i.name)
            .chain(self.params.iter().map(|p| &p.name));
        let outs = self.outputs.iter().map(|o| &o.name);
        for names in [args.collect::<Vec<_>>(), outs.collect::<Vec<_>>()] {
            let mut seen = std::collections::BTreeSet::new();
            for name in names {
                if !is_ident(name) || RESERVED.contains(&name.as_str()) {
                    return Err(format!(
                        "port or param name '{name}' must match [a-z][a-z0-9_]* and not be one of {RESERVED:?}"
                    ));
                }
                if !seen.insert(name) {
                    return Err(format!("name '{name}' is used twice"));
                }
            }
        }
        for input in &self.inputs {
            if let Some(ty) = input.default.as_ref().and_then(InputDefault::port_type) {
                if ty != input.ty {
                    return Err(format!(
                        "input '{}' is {} but its default is {}",
                        input.name, input.ty, ty
                    ));
                }
            }
        }
        for p in &self.params {
            let c = p.default.components();
            if c.len() != p.ty.components() {
                return Err(format!(
                    "param '{}' default has {} components, {:?} needs {}",
                    p.name,
                    c.len(),
                    p.ty,
                    p.ty.components()
                ));
            }
            if p.min.is_nan() || p.max.is_nan() || p.min > p.max {
                return Err(format!(
                    "param '{}' has min {} > max {}",
                    p.name, p.min, p.max
                ));
            }
            if c.iter().any(|v| !(p.min..=p.max).contains(v)) {
                return Err(format!(
                    "param '{}' default {} is outside [{}, {}]",
                    p.name, p.default, p.min, p.max
                ));
            }
        }
        if let Some(g) = &self.graph {
            self.check_subgraph(g)?;
        } else if self.body.trim().is_empty() && !self.role.is_group_port() {
            return Err("a node type needs a WGSL `body` or a `graph` that defines it".into());
        }
        if self.variadic {
            let [a, b] = self.inputs.as_slice() else {
                return Err("a variadic node declares exactly two inputs, 'a' and 'b'".into());
            };
            if a.name != "a" || b.name != "b" || a.ty != b.ty {
                return Err(
                    "a variadic node declares exactly two inputs, 'a' and 'b', of one type".into(),
                );
            }
            if self.role != NodeRole::Function
                || self.outputs.len() != 1
                || self.outputs[0].ty != a.ty
            {
                return Err(format!(
                    "a variadic node has one output of its inputs' type ({})",
                    a.ty
                ));
            }
        }
        match self.role {
            NodeRole::Reroute => match (self.inputs.as_slice(), self.outputs.as_slice()) {
                ([i], [o]) if i.ty == o.ty && self.params.is_empty() => Ok(()),
                _ => {
                    Err("a reroute has one input, one output of the same type and no params".into())
                }
            },
            NodeRole::Function if self.outputs.is_empty() => {
                Err("a function node needs at least one output".into())
            }
            NodeRole::DensityOutput | NodeRole::MaterialOutput if !self.outputs.is_empty() => {
                Err("an output node has no outputs of its own".into())
            }
            NodeRole::GroupInput | NodeRole::GroupOutput => {
                Err("roles GroupInput and GroupOutput belong to the nodes inside a subgraph".into())
            }
            _ => Ok(()),
        }
    }

    /// The rules of a graph-defined type that need no other node type: unique node ids, one
    /// Group Output at most one Group Input, finite positions, every param exposed once and
    /// every exposure naming a node inside.
    fn check_subgraph(&self, g: &SubgraphDef) -> Result<(), String> {
        if !self.body.trim().is_empty() {
            return Err("a node type has a WGSL `body` or a `graph`, not both".into());
        }
        if self.role != NodeRole::Function || self.variadic || !self.imports.is_empty() {
            return Err(
                "a graph-defined node type is a plain function node (no role, variadic or imports)"
                    .into(),
            );
        }
        let mut ids = std::collections::BTreeSet::new();
        for n in &g.nodes {
            if !ids.insert(n.id) {
                return Err(format!("graph: node id {} is used twice", n.id));
            }
            if n.pos.is_some_and(|p| !p.iter().all(|c| c.is_finite())) {
                return Err(format!(
                    "graph: node {}: pos is not a finite position",
                    n.id
                ));
            }
        }
        let count = |kind: &str| g.nodes.iter().filter(|n| n.kind == kind).count();
        if count(GROUP_OUTPUT) != 1 {
            return Err(format!(
                "graph: needs exactly one '{GROUP_OUTPUT}' node (found {})",
                count(GROUP_OUTPUT)
            ));
        }
        if count(GROUP_INPUT) > 1 {
            return Err(format!("graph: has more than one '{GROUP_INPUT}' node"));
        }
        for (from, _, to, _) in &g.edges {
            if let Some(missing) = [from, to].into_iter().find(|id| !ids.contains(id)) {
                return Err(format!(
                    "graph: an edge names node {missing}, which is not in it"
                ));
            }
        }
        for p in &self.params {
            if !g.exposed.contains_key(&p.name) {
                return Err(format!(
                    "param '{}' is not exposed from a node inside (graph.exposed)",
                    p.name
                ));
            }
        }
        for (name, targets) in &g.exposed {
            if self.param(name).is_none() {
                return Err(format!("graph: exposed '{name}' is not one of the params"));
            }
            if targets.is_empty() {
                return Err(format!("graph: exposed '{name}' sets no param inside"));
            }
            if let Some((node, _)) = targets.iter().find(|(n, _)| !ids.contains(n)) {
                return Err(format!(
                    "graph: exposed '{name}' names node {node}, which is not in it"
                ));
            }
        }
        Ok(())
    }
}

/// Most inputs a [`variadic`](NodeDef::variadic) node has (`a` to `bl`).
pub const MAX_VARIADIC_INPUTS: usize = 64;

/// The name of a variadic node's `i`-th input: `a` ... `z`, then `aa`, `ab`, ... (as
/// spreadsheet columns), so that the first two are the definition's `a` and `b`.
pub fn variadic_port_name(i: usize) -> String {
    let mut n = i + 1;
    let mut out = Vec::new();
    while n > 0 {
        n -= 1;
        out.push(b'a' + (n % 26) as u8);
        n /= 26;
    }
    out.reverse();
    String::from_utf8(out).unwrap_or_default()
}

/// The index of a variadic input name ([`variadic_port_name`]'s inverse); `None` for any
/// other name.
pub fn variadic_index(name: &str) -> Option<usize> {
    if name.is_empty() || name.len() > 3 || !name.bytes().all(|b| b.is_ascii_lowercase()) {
        return None;
    }
    let n = name
        .bytes()
        .fold(0usize, |n, b| n * 26 + usize::from(b - b'a') + 1);
    Some(n - 1)
}

/// "contains itself: a > b > a" (or "nests too deep: ...").
pub fn cycle_message(chain: &[String]) -> String {
    let path = chain.join(" > ");
    if chain.len() > MAX_SUBGRAPH_DEPTH + 1 {
        format!("subgraphs nest deeper than {MAX_SUBGRAPH_DEPTH} levels: {path}")
    } else {
        format!("the subgraph contains itself: {path}")
    }
}

/// Names a body may not use for ports: they are taken by the wrapper.
const RESERVED: &[&str] = &["ctx", "out", "graph_params"];

fn is_ident(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some('a'..='z'))
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

/// A node definition file that could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum NodeLoadError {
    /// The file or folder could not be read.
    #[error("{path}: {cause}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The cause (part of the message, not a separate source, so it is said once).
        cause: std::io::Error,
    },
    /// The RON did not parse into a node definition.
    #[error("{path}:{line}:{column}: {message}")]
    Parse {
        /// The file.
        path: PathBuf,
        /// 1-based line.
        line: usize,
        /// 1-based column.
        column: usize,
        /// What ron said.
        message: String,
    },
    /// The definition parsed but is inconsistent.
    #[error("{path}: node '{id}': {message}")]
    Invalid {
        /// The file.
        path: PathBuf,
        /// The node id in the file.
        id: String,
        /// What is wrong.
        message: String,
    },
    /// Two files define the same id.
    #[error("{path}: node id '{id}' is already defined by {other}")]
    Duplicate {
        /// The second file.
        path: PathBuf,
        /// The id.
        id: String,
        /// The first file.
        other: PathBuf,
    },
}

/// What [`NodeRegistry::overlay_dir`] did besides adding node types.
#[derive(Debug, Default)]
pub struct Overlay {
    /// Node types that replaced one already present.
    pub overridden: Vec<Override>,
    /// Files that did not load; the others did.
    pub problems: Vec<NodeLoadError>,
}

/// A user node type that replaced one with its id.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Override {
    /// The id.
    pub id: String,
    /// The replacing file.
    pub path: PathBuf,
    /// The file of the replaced definition (`nodes/...` for the shipped library).
    pub replaced: PathBuf,
}

fn io_error(path: &Path) -> impl FnOnce(std::io::Error) -> NodeLoadError {
    let path = path.to_owned();
    move |cause| NodeLoadError::Io { path, cause }
}

/// The `*.ron` files in the category folders of `dir`, sorted.
fn node_files(dir: &Path) -> Result<Vec<PathBuf>, NodeLoadError> {
    let mut files = Vec::new();
    for entry in std::fs::read_dir(dir).map_err(io_error(dir))? {
        let category = entry.map_err(io_error(dir))?.path();
        if !category.is_dir() {
            continue;
        }
        for file in std::fs::read_dir(&category).map_err(io_error(&category))? {
            let path = file.map_err(io_error(&category))?.path();
            if path.extension().is_some_and(|e| e == "ron") {
                files.push(path);
            }
        }
    }
    files.sort();
    Ok(files)
}

/// All node types known to the program, by id (sorted, so iteration is deterministic).
#[derive(Debug, Clone, Default)]
pub struct NodeRegistry {
    // Shared, so that a registry with a graph's local groups (or a subgraph's Group Input and
    // Output) added is a cheap copy.
    defs: BTreeMap<String, std::sync::Arc<NodeDef>>,
}

impl NodeRegistry {
    /// Parses one node definition from RON text; `path` is used for messages and checks.
    pub fn parse_def(path: &Path, text: &str) -> Result<NodeDef, NodeLoadError> {
        let options = ron::Options::default()
            .with_default_extension(ron::extensions::Extensions::IMPLICIT_SOME);
        let mut def: NodeDef = options.from_str(text).map_err(|e| NodeLoadError::Parse {
            path: path.to_owned(),
            line: e.span.start.line,
            column: e.span.start.col,
            message: e.code.to_string(),
        })?;
        def.source = path.to_owned();
        let invalid = |message: String| NodeLoadError::Invalid {
            path: path.to_owned(),
            id: def.id.clone(),
            message,
        };
        def.check().map_err(invalid)?;
        if let Some(stem) = path.file_stem().and_then(|s| s.to_str()) {
            if stem != def.id {
                return Err(invalid(format!("the file must be named '{}.ron'", def.id)));
            }
        }
        if let Some(folder) = path
            .parent()
            .and_then(|p| p.file_name())
            .and_then(|s| s.to_str())
        {
            if folder != def.category {
                return Err(invalid(format!(
                    "category '{}' does not match its folder '{folder}'",
                    def.category
                )));
            }
        }
        Ok(def)
    }

    /// Loads every `*.ron` in the category folders of `dir` (e.g. `nodes/`).
    ///
    /// Stops at the first broken file so the caller can keep the last good registry.
    pub fn load_dir(dir: &Path) -> Result<Self, NodeLoadError> {
        let mut reg = NodeRegistry::default();
        for path in node_files(dir)? {
            let text = std::fs::read_to_string(&path).map_err(io_error(&path))?;
            reg.insert(Self::parse_def(&path, &text)?)?;
        }
        reg.strict_subgraphs()
    }

    /// Loads every `<category>/<id>.ron` of a library built into the program (see
    /// [`crate::shipped_nodes`]), as strictly as [`NodeRegistry::load_dir`]. Messages name the
    /// files `nodes/<category>/<id>.ron`.
    pub fn load_embedded(dir: &include_dir::Dir<'_>) -> Result<Self, NodeLoadError> {
        let mut files: Vec<(PathBuf, &str)> = Vec::new();
        for category in dir.dirs() {
            for file in category.files() {
                if file.path().extension().is_some_and(|e| e == "ron") {
                    let path = Path::new("nodes").join(file.path());
                    let text = file.contents_utf8().ok_or_else(|| NodeLoadError::Io {
                        path: path.clone(),
                        cause: std::io::Error::new(
                            std::io::ErrorKind::InvalidData,
                            "the file is not UTF-8",
                        ),
                    })?;
                    files.push((path, text));
                }
            }
        }
        files.sort_by(|a, b| a.0.cmp(&b.0));
        let mut reg = NodeRegistry::default();
        for (path, text) in files {
            reg.insert(Self::parse_def(&path, text)?)?;
        }
        reg.strict_subgraphs()
    }

    /// Fails on the first graph-defined type that contains itself (for the strict loaders).
    fn strict_subgraphs(mut self) -> Result<Self, NodeLoadError> {
        match self.remove_subgraph_cycles().into_iter().next() {
            Some(e) => Err(e),
            None => Ok(self),
        }
    }

    /// Adds the node types of a user folder (laid out like `nodes/`) over this registry. A type
    /// with the id of one already present replaces it (and is listed in
    /// [`Overlay::overridden`]); a file that does not load is listed in [`Overlay::problems`]
    /// (with `file:line:col` where it did not parse) and the rest still load. Two files of the
    /// folder with one id are a problem: the first one stays. A missing folder adds nothing.
    pub fn overlay_dir(&mut self, dir: &Path) -> Overlay {
        let mut overlay = Overlay::default();
        if !dir.is_dir() {
            return overlay;
        }
        let files = match node_files(dir) {
            Ok(files) => files,
            Err(e) => {
                overlay.problems.push(e);
                return overlay;
            }
        };
        let mut seen: BTreeMap<String, PathBuf> = BTreeMap::new();
        for path in files {
            let def = match std::fs::read_to_string(&path)
                .map_err(io_error(&path))
                .and_then(|text| Self::parse_def(&path, &text))
            {
                Ok(def) => def,
                Err(e) => {
                    overlay.problems.push(e);
                    continue;
                }
            };
            if let Some(other) = seen.get(&def.id) {
                overlay.problems.push(NodeLoadError::Duplicate {
                    path: path.clone(),
                    id: def.id.clone(),
                    other: other.clone(),
                });
                continue;
            }
            seen.insert(def.id.clone(), path.clone());
            if let Some(old) = self.defs.get(&def.id) {
                overlay.overridden.push(Override {
                    id: def.id.clone(),
                    path,
                    replaced: old.source.clone(),
                });
            }
            self.defs.insert(def.id.clone(), def.into());
        }
        overlay.problems.extend(self.remove_subgraph_cycles());
        overlay
    }

    /// Removes every graph-defined type that contains itself, directly or through others, or
    /// that nests deeper than [`MAX_SUBGRAPH_DEPTH`]; returns one error per type removed, with
    /// the chain named (`a > b > a`). Uses of a removed type become unknown nodes.
    pub fn remove_subgraph_cycles(&mut self) -> Vec<NodeLoadError> {
        let mut problems = Vec::new();
        let ids: Vec<String> = self
            .defs
            .values()
            .filter(|d| d.is_subgraph())
            .map(|d| d.id.clone())
            .collect();
        let bad: Vec<(String, Vec<String>)> = ids
            .into_iter()
            .filter_map(|id| self.subgraph_cycle(&id).map(|chain| (id, chain)))
            .collect();
        for (id, chain) in bad {
            if let Some(def) = self.defs.remove(&id) {
                problems.push(NodeLoadError::Invalid {
                    path: def.source.clone(),
                    id,
                    message: cycle_message(&chain),
                });
            }
        }
        problems
    }

    /// The chain by which graph-defined type `id` contains itself (`[a, b, a]`), or nests
    /// deeper than [`MAX_SUBGRAPH_DEPTH`]; `None` when it does neither.
    pub fn subgraph_cycle(&self, id: &str) -> Option<Vec<String>> {
        fn walk(reg: &NodeRegistry, id: &str, stack: &mut Vec<String>) -> bool {
            if stack.iter().any(|s| s == id) || stack.len() > MAX_SUBGRAPH_DEPTH {
                stack.push(id.to_owned());
                return true;
            }
            let Some(g) = reg.get(id).and_then(|d| d.graph.as_ref()) else {
                return false;
            };
            stack.push(id.to_owned());
            for kind in g.kinds() {
                if walk(reg, kind, stack) {
                    return true;
                }
            }
            stack.pop();
            false
        }
        let mut stack = Vec::new();
        walk(self, id, &mut stack).then_some(stack)
    }

    /// This registry with `defs` added (a graph's local groups); one with the id of a type
    /// already present replaces it.
    pub fn with_local(&self, defs: &[NodeDef]) -> NodeRegistry {
        let mut reg = self.clone();
        for d in defs {
            reg.defs.insert(d.id.clone(), d.clone().into());
        }
        reg
    }

    /// This registry as seen from inside the subgraph `def`: with its Group Input and Group
    /// Output node types.
    pub fn scoped(&self, def: &NodeDef) -> NodeRegistry {
        let mut reg = self.clone();
        for d in [def.group_input_def(), def.group_output_def()] {
            reg.defs.insert(d.id.clone(), d.into());
        }
        reg
    }

    /// Adds a definition; an id already present is an error.
    pub fn insert(&mut self, def: NodeDef) -> Result<(), NodeLoadError> {
        if let Some(other) = self.defs.get(&def.id) {
            return Err(NodeLoadError::Duplicate {
                path: def.source.clone(),
                id: def.id.clone(),
                other: other.source.clone(),
            });
        }
        self.defs.insert(def.id.clone(), def.into());
        Ok(())
    }

    /// Removes a definition; its uses become unknown nodes.
    pub fn remove(&mut self, id: &str) -> Option<NodeDef> {
        self.defs.remove(id).map(|d| (*d).clone())
    }

    /// Adds or replaces a definition (a library subgraph published from the editor).
    pub fn replace(&mut self, def: NodeDef) {
        self.defs.insert(def.id.clone(), def.into());
    }

    /// Looks up a node type.
    pub fn get(&self, id: &str) -> Option<&NodeDef> {
        self.defs.get(id).map(|d| &**d)
    }

    /// All node types, sorted by id.
    pub fn iter(&self) -> impl Iterator<Item = &NodeDef> {
        self.defs.values().map(|d| &**d)
    }

    /// Number of node types.
    pub fn len(&self) -> usize {
        self.defs.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.defs.is_empty()
    }

    /// The categories present, sorted.
    pub fn categories(&self) -> Vec<&str> {
        let mut c: Vec<&str> = self.defs.values().map(|d| d.category.as_str()).collect();
        c.sort_unstable();
        c.dedup();
        c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `rotation_euler` of shared/math: Z * Y * X of the angles in degrees.
    fn euler_matrix(degrees: [f32; 3]) -> glam::Mat3 {
        let [x, y, z] = degrees.map(f32::to_radians);
        glam::Mat3::from_rotation_z(z)
            * glam::Mat3::from_rotation_y(y)
            * glam::Mat3::from_rotation_x(x)
    }

    #[test]
    fn a_rotation_params_slot_is_the_quaternion_of_its_euler_angles() {
        for degrees in [
            [0.0, 0.0, 0.0],
            [90.0, 0.0, 0.0],
            [0.0, -45.0, 0.0],
            [0.0, 0.0, 180.0],
            [12.0, 47.0, 33.0],
            [-310.0, 271.5, 359.0],
        ] {
            let slot = ParamType::Rotation.slot(&degrees);
            let norm = slot.iter().map(|c| c * c).sum::<f32>().sqrt();
            assert!((norm - 1.0).abs() < 1e-6, "{degrees:?}: |q| = {norm}");
            let got = glam::Mat3::from_quat(glam::Quat::from_array(slot));
            let want = euler_matrix(degrees);
            assert!(
                got.abs_diff_eq(want, 1e-6),
                "{degrees:?}: {got:?} against {want:?}"
            );
        }
        // Other types keep their components, zero-padded.
        assert_eq!(ParamType::Vec3.slot(&[1.0, 2.0, 3.0]), [1.0, 2.0, 3.0, 0.0]);
        assert_eq!(ParamType::Scalar.slot(&[4.0]), [4.0, 0.0, 0.0, 0.0]);
    }

    const SCALE: &str = r#"(
        id: "scale", title: "Scale", category: "math", doc: "a * factor",
        inputs: [(name: "a", ty: Scalar)],
        params: [(name: "factor", ty: Scalar, default: 1.0, min: -10.0, max: 10.0)],
        outputs: [(name: "out_value", ty: Scalar)],
        body: "return a * factor;",
    )"#;

    #[test]
    fn parses_and_checks_names() {
        let def = NodeRegistry::parse_def(Path::new("nodes/math/scale.ron"), SCALE).unwrap();
        assert_eq!(def.fn_name(), "node_scale");
        let err = NodeRegistry::parse_def(Path::new("nodes/math/other.ron"), SCALE).unwrap_err();
        assert!(
            err.to_string().contains("must be named 'scale.ron'"),
            "{err}"
        );
        let err = NodeRegistry::parse_def(Path::new("nodes/noise/scale.ron"), SCALE).unwrap_err();
        assert!(
            err.to_string().contains("does not match its folder"),
            "{err}"
        );
    }

    #[test]
    fn parse_error_has_line_and_column() {
        let err = NodeRegistry::parse_def(
            Path::new("x/math/bad.ron"),
            "(\n  id: \"bad\",\n  title: 3,\n)",
        )
        .unwrap_err();
        let msg = err.to_string();
        assert!(msg.starts_with("x/math/bad.ron:3:"), "{msg}");
    }

    #[test]
    fn default_out_of_range_is_rejected() {
        let text = SCALE.replace("default: 1.0", "default: 11.0");
        let err = NodeRegistry::parse_def(Path::new("nodes/math/scale.ron"), &text).unwrap_err();
        assert!(err.to_string().contains("outside [-10, 10]"), "{err}");
    }

    #[test]
    fn float_literals_parse_as_floats() {
        assert_eq!(wgsl_f32(1.0), "1.0");
        assert_eq!(wgsl_f32(-0.25), "-0.25");
        assert_eq!(wgsl_f32(1e-8), "1e-8");
    }
}
