//! The `[[bind]]` lines of a robot file or a drive manifest: a port, its resource (one, or one
//! per element of an array port) and the transform between them.

use serde::Deserialize;
use spinal_runtime::bind::{BindEntry, Resources};

/// `[[bind]]`: `port = "theta"` (or one element, `port = "hip[2]"`) with
/// `resource = "j0/position"`, or a whole array port `port = "hip"` with
/// `resource = ["lf_hip", "rf_hip", "rh_hip", "lh_hip"]`, one per element in index order.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BindLine {
    pub port: String,
    pub resource: ResourceField,
    #[serde(default = "one")]
    pub scale: f64,
    #[serde(default)]
    pub offset: f64,
    #[serde(default)]
    pub invert: bool,
    pub threshold: Option<f64>,
}

/// `resource = "name"` or `resource = ["name", ...]`.
#[derive(Clone, Debug)]
pub struct ResourceField(pub Resources);

impl<'de> Deserialize<'de> for ResourceField {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = ResourceField;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(
                    "a resource name, or a list of names (one per element of an array port)",
                )
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<ResourceField, E> {
                Ok(ResourceField(Resources::One(v.to_string())))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut seq: A,
            ) -> Result<ResourceField, A::Error> {
                let mut names = Vec::new();
                while let Some(n) = seq.next_element::<String>()? {
                    names.push(n);
                }
                Ok(ResourceField(Resources::List(names)))
            }
        }
        d.deserialize_any(V)
    }
}

/// The `[[bind]]` lines of a manifest or robot file as binding entries.
pub fn entries_of(lines: &[BindLine]) -> Vec<BindEntry> {
    lines
        .iter()
        .map(|b| BindEntry {
            port: b.port.clone(),
            resource: b.resource.0.clone(),
            scale: b.scale,
            offset: b.offset,
            invert: b.invert,
            threshold: b.threshold,
        })
        .collect()
}

fn one() -> f64 {
    1.0
}
