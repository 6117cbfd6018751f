//! The file's own types: what a graph file holds, record by record, as serde reads it (params as
//! a map in version 2, as `(name, value)` pairs in version 1), before it becomes a [`Graph`].

use super::super::{Attractor, Frame, Settings, Swarm, ViewCamera, Waterfall, DEFAULT_DIMS};
use crate::nodes::ParamValue;
use serde::de::{self, Deserializer, MapAccess, SeqAccess, Visitor};
use serde::Deserialize;
use std::collections::BTreeMap;

/// The file's top level; `N` is the node record of the file's version.
// Renamed so parser messages say `graph`, `node`... rather than the Rust type's name.
#[derive(Deserialize)]
#[serde(rename = "graph", bound(deserialize = "N: Deserialize<'de>"))]
pub(super) struct FileOf<N> {
    #[serde(rename = "version")]
    pub(super) _version: ron::Value,
    #[serde(default)]
    pub(super) name: String,
    #[serde(default)]
    pub(super) settings: SettingsFile,
    #[serde(default = "Vec::new")]
    pub(super) nodes: Vec<N>,
    #[serde(default)]
    pub(super) edges: Vec<(u32, String, u32, String)>,
    #[serde(default)]
    pub(super) swarm: Option<SwarmFile>,
    #[serde(default)]
    pub(super) view: Option<ron::Value>,
    #[serde(default)]
    pub(super) waterfalls: Vec<Waterfall>,
    #[serde(default)]
    pub(super) frames: Vec<Frame>,
    #[serde(default)]
    pub(super) camera: Option<ViewCamera>,
    #[serde(default)]
    pub(super) groups: Vec<crate::nodes::NodeDef>,
}

/// The `swarm` section; fields left out take [`Swarm::default`]'s values.
#[derive(Deserialize)]
#[serde(rename = "swarm")]
pub(super) struct SwarmFile {
    #[serde(default = "default_count")]
    pub(super) count: u32,
    #[serde(default = "default_speed")]
    pub(super) speed: f32,
    #[serde(default = "default_size")]
    pub(super) size: f32,
    #[serde(default = "default_swarm_seed")]
    pub(super) seed: u32,
    #[serde(default = "default_attractors")]
    pub(super) attractors: Vec<Attractor>,
}

fn default_count() -> u32 {
    Swarm::default().count
}

fn default_speed() -> f32 {
    Swarm::default().speed
}

fn default_size() -> f32 {
    Swarm::default().size
}

fn default_swarm_seed() -> u32 {
    Swarm::default().seed
}

fn default_attractors() -> Vec<Attractor> {
    Swarm::default().attractors
}

#[derive(Deserialize)]
#[serde(rename = "settings")]
pub(super) struct SettingsFile {
    #[serde(default = "default_dims")]
    pub(super) dims: [u32; 3],
    #[serde(default = "default_seed")]
    pub(super) seed: u32,
}

impl Default for SettingsFile {
    fn default() -> Self {
        SettingsFile {
            dims: DEFAULT_DIMS,
            seed: default_seed(),
        }
    }
}

fn default_dims() -> [u32; 3] {
    DEFAULT_DIMS
}

fn default_seed() -> u32 {
    Settings::default().seed
}

/// A node as the current version stores it: params as a map.
#[derive(Deserialize)]
#[serde(try_from = "NodeRecord<ParamMap>")]
pub(super) struct NodeFile {
    pub(super) id: u32,
    pub(super) kind: String,
    pub(super) params: BTreeMap<String, ParamValue>,
    pub(super) pos: Option<[f32; 2]>,
    pub(super) muted: bool,
}

/// A node as version 1 stored it: params as a list of `(name, value)` pairs.
#[derive(Deserialize)]
#[serde(try_from = "NodeRecord<ParamPairs>")]
pub(super) struct NodeFileV1(pub(super) NodeFile);

/// The fields of a node record, before the position is checked.
#[derive(Deserialize)]
#[serde(rename = "node", bound(deserialize = "P: Deserialize<'de> + Default"))]
pub(super) struct NodeRecord<P> {
    pub(super) id: u32,
    #[serde(rename = "type")]
    pub(super) kind: String,
    #[serde(default)]
    pub(super) params: P,
    // f64, so a coordinate beyond f32's range is reported rather than read as infinity.
    #[serde(default)]
    pub(super) pos: Option<[f64; 2]>,
    #[serde(default)]
    pub(super) muted: bool,
}

impl<P: Into<BTreeMap<String, ParamValue>>> TryFrom<NodeRecord<P>> for NodeFile {
    type Error = String;

    fn try_from(r: NodeRecord<P>) -> Result<Self, String> {
        let pos = match r.pos {
            None => None,
            Some([x, y]) => {
                let ok = |c: f64| c.is_finite() && c.abs() <= f64::from(f32::MAX);
                if !(ok(x) && ok(y)) {
                    return Err(format!(
                        "node {}: pos ({x}, {y}) is not a finite position",
                        r.id
                    ));
                }
                Some([x as f32, y as f32])
            }
        };
        Ok(NodeFile {
            id: r.id,
            kind: r.kind,
            params: r.params.into(),
            pos,
            muted: r.muted,
        })
    }
}

impl TryFrom<NodeRecord<ParamPairs>> for NodeFileV1 {
    type Error = String;

    fn try_from(r: NodeRecord<ParamPairs>) -> Result<Self, String> {
        NodeFile::try_from(r).map(NodeFileV1)
    }
}

/// Params written as a map (`{"radius": 0.5}`); a name given twice is an error.
#[derive(Default)]
pub(super) struct ParamMap(pub(super) BTreeMap<String, ParamValue>);

/// Params written as version 1 did (`[("radius", 0.5)]`), or as a map (a version 2 file whose
/// version line was edited); a name given twice is an error.
#[derive(Default)]
pub(super) struct ParamPairs(pub(super) BTreeMap<String, ParamValue>);

impl From<ParamMap> for BTreeMap<String, ParamValue> {
    fn from(p: ParamMap) -> Self {
        p.0
    }
}

impl From<ParamPairs> for BTreeMap<String, ParamValue> {
    fn from(p: ParamPairs) -> Self {
        p.0
    }
}

fn insert_param<E: de::Error>(
    map: &mut BTreeMap<String, ParamValue>,
    name: String,
    value: ParamValue,
) -> Result<(), E> {
    if map.contains_key(&name) {
        return Err(E::custom(format!("param \"{name}\" is given twice")));
    }
    map.insert(name, value);
    Ok(())
}

impl<'de> Deserialize<'de> for ParamMap {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ParamMap;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a map of param names to values, like {\"radius\": 0.5}")
            }
            fn visit_map<A: MapAccess<'de>>(self, mut a: A) -> Result<ParamMap, A::Error> {
                let mut map = BTreeMap::new();
                while let Some(name) = a.next_key::<String>()? {
                    if map.contains_key(&name) {
                        return Err(de::Error::custom(format!(
                            "param \"{name}\" is given twice"
                        )));
                    }
                    let value = a.next_value::<ParamValue>()?;
                    map.insert(name, value);
                }
                Ok(ParamMap(map))
            }
        }
        d.deserialize_map(V)
    }
}

impl<'de> Deserialize<'de> for ParamPairs {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = ParamPairs;
            fn expecting(&self, f: &mut std::fmt::Formatter) -> std::fmt::Result {
                f.write_str("a list of (name, value) pairs, like [(\"radius\", 0.5)]")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut a: A) -> Result<ParamPairs, A::Error> {
                let mut map = BTreeMap::new();
                while let Some((name, value)) = a.next_element::<(String, ParamValue)>()? {
                    insert_param(&mut map, name, value)?;
                }
                Ok(ParamPairs(map))
            }
            fn visit_map<A: MapAccess<'de>>(self, a: A) -> Result<ParamPairs, A::Error> {
                ParamMap::deserialize(de::value::MapAccessDeserializer::new(a))
                    .map(|m| ParamPairs(m.0))
            }
        }
        d.deserialize_any(V)
    }
}
