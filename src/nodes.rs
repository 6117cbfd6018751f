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
}

impl ParamType {
    /// Number of `f32` components the value has.
    pub fn components(self) -> usize {
        match self {
            ParamType::Scalar | ParamType::Int => 1,
            ParamType::Vec2 => 2,
            ParamType::Vec3 | ParamType::Color => 3,
        }
    }

    /// The WGSL type the body sees.
    pub fn wgsl(self) -> &'static str {
        match self {
            ParamType::Scalar => "f32",
            ParamType::Int => "i32",
            ParamType::Vec2 => "vec2<f32>",
            ParamType::Vec3 | ParamType::Color => "vec3<f32>",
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
}

impl NodeRole {
    /// Whether this is one of the graph's output nodes (Density Output, Material Output).
    pub fn is_output(self) -> bool {
        matches!(self, NodeRole::DensityOutput | NodeRole::MaterialOutput)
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
    /// One output: `return` it. Several outputs: assign `out.<name>`.
    pub body: String,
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

    /// Finds an output by name.
    pub fn output(&self, name: &str) -> Option<&OutputDef> {
        self.outputs.iter().find(|o| o.name == name)
    }

    /// Finds a param by name.
    pub fn param(&self, name: &str) -> Option<&ParamDef> {
        self.params.iter().find(|p| p.name == name)
    }

    /// Checks the definition's own consistency (names, defaults, ranges).
    fn check(&self) -> Result<(), String> {
        if !is_ident(&self.id) {
            return Err(format!("id '{}' must match [a-z][a-z0-9_]*", self.id));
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
            _ => Ok(()),
        }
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
    defs: BTreeMap<String, NodeDef>,
}

impl NodeRegistry {
    /// Parses one node definition from RON text; `path` is used for messages and checks.
    pub fn parse_def(path: &Path, text: &str) -> Result<NodeDef, NodeLoadError> {
        let mut def: NodeDef = ron::from_str(text).map_err(|e| NodeLoadError::Parse {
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
        Ok(reg)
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
        Ok(reg)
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
            self.defs.insert(def.id.clone(), def);
        }
        overlay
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
        self.defs.insert(def.id.clone(), def);
        Ok(())
    }

    /// Looks up a node type.
    pub fn get(&self, id: &str) -> Option<&NodeDef> {
        self.defs.get(id)
    }

    /// All node types, sorted by id.
    pub fn iter(&self) -> impl Iterator<Item = &NodeDef> {
        self.defs.values()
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
