//! Configuration: `pipeline.toml`, scenes and `--set` overrides, validated once.
//!
//! A stage reads only the sections it depends on ([`Config::section_text`]); the
//! text and hash of those sections go into every artifact it writes, so that a
//! change of one section re-runs only the stages that read it.

mod sections;
mod validate;
pub use validate::num;

pub use sections::*;

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::path::{Path, PathBuf};

/// The whole model configuration, one field per section of `pipeline.toml`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Config {
    pub material: Material,
    pub aggregate: Aggregate,
    pub atmosphere: Atmosphere,
    pub trajectory: Trajectory,
    pub flow: Flow,
    pub radiation: Radiation,
    pub dem: Dem,
    pub thermal: Thermal,
    pub coupling: Coupling,
    pub entry: Entry,
    pub ablation: Ablation,
    pub products: Products,
    pub fit: Fit,
}

/// Names of the sections, in file order.
pub const SECTIONS: &[&str] = &[
    "material",
    "aggregate",
    "atmosphere",
    "trajectory",
    "flow",
    "radiation",
    "dem",
    "thermal",
    "coupling",
    "entry",
    "ablation",
    "products",
    "fit",
];

/// Where a config comes from: a base file, an optional scene and `--set` overrides.
#[derive(Debug, Clone, Default)]
pub struct ConfigSource {
    pub file: Option<PathBuf>,
    pub scene: Option<String>,
    pub sets: Vec<String>,
}

impl Config {
    /// Reads, merges, deserialises and validates a config.
    pub fn load(src: &ConfigSource) -> Result<Config> {
        let mut table = toml::Table::new();
        if let Some(file) = &src.file {
            merge(&mut table, read_table(file)?);
            if let Some(scene) = &src.scene {
                merge(&mut table, read_scene(file, scene)?);
            }
        } else if let Some(scene) = &src.scene {
            merge(&mut table, read_scene(Path::new("pipeline.toml"), scene)?);
        }
        for set in &src.sets {
            apply_set(&mut table, set)?;
        }
        let name = describe(src);
        let cfg = Self::from_table(table, &name)?;
        cfg.validate()?;
        Ok(cfg)
    }

    /// Parses TOML text (no scene, no overrides) and validates it.
    pub fn from_toml_str(text: &str, name: &str) -> Result<Config> {
        let table: toml::Table =
            text.parse().map_err(|e: toml::de::Error| Error::ConfigParse { source_name: name.into(), message: e.to_string() })?;
        let cfg = Self::from_table(table, name)?;
        cfg.validate()?;
        Ok(cfg)
    }

    fn from_table(table: toml::Table, name: &str) -> Result<Config> {
        let value = toml::Value::Table(table);
        serde_path_to_error::deserialize(value).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner().to_string();
            Error::ConfigParse { source_name: name.into(), message: explain_serde(&path, &inner) }
        })
    }

    /// The resolved TOML text of the named sections, in the given order.
    pub fn section_text(&self, names: &[&str]) -> String {
        let full = toml::Value::try_from(self).expect("config serialises");
        let mut out = String::new();
        for name in names {
            let mut one = toml::Table::new();
            if let Some(v) = full.get(*name) {
                one.insert((*name).to_string(), v.clone());
            }
            out.push_str(&toml::to_string(&one).expect("section serialises"));
            out.push('\n');
        }
        out
    }

    /// SHA-256 (hex) of [`Config::section_text`].
    pub fn section_hash(&self, names: &[&str]) -> String {
        sha256_hex(self.section_text(names).as_bytes())
    }
}

/// The keys whose values differ between two resolved TOML texts, as
/// `section.key: old → new` (keys only in one of them included).
pub fn changed_keys(old: &str, new: &str) -> Vec<String> {
    fn flatten(prefix: &str, v: &toml::Value, out: &mut std::collections::BTreeMap<String, String>) {
        match v {
            toml::Value::Table(t) => {
                for (k, x) in t {
                    let key = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                    flatten(&key, x, out);
                }
            }
            other => {
                out.insert(prefix.to_string(), other.to_string());
            }
        }
    }
    let parse = |text: &str| {
        let mut out = std::collections::BTreeMap::new();
        if let Ok(v) = text.parse::<toml::Table>() {
            flatten("", &toml::Value::Table(v), &mut out);
        }
        out
    };
    let (a, b) = (parse(old), parse(new));
    let mut keys: Vec<&String> = a.keys().chain(b.keys()).collect();
    keys.sort();
    keys.dedup();
    keys.into_iter()
        .filter(|k| a.get(*k) != b.get(*k))
        .map(|k| {
            let show = |v: Option<&String>| v.cloned().unwrap_or_else(|| "(unset)".into());
            format!("{k}: {} → {}", show(a.get(k)), show(b.get(k)))
        })
        .collect()
}

/// SHA-256 of bytes as lowercase hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    let digest = Sha256::digest(bytes);
    digest.iter().map(|b| format!("{b:02x}")).collect()
}

fn describe(src: &ConfigSource) -> String {
    let mut s = src.file.as_ref().map(|f| f.display().to_string()).unwrap_or_else(|| "(defaults)".into());
    if let Some(scene) = &src.scene {
        s.push_str(&format!(" + scene {scene}"));
    }
    if !src.sets.is_empty() {
        s.push_str(" + --set");
    }
    s
}

/// `scenes/<name>.toml` beside the base config, or the path itself if it ends in `.toml`.
pub fn scene_path(base: &Path, scene: &str) -> PathBuf {
    if scene.ends_with(".toml") {
        PathBuf::from(scene)
    } else {
        base.parent().unwrap_or(Path::new(".")).join("scenes").join(format!("{scene}.toml"))
    }
}

/// The scene's table; a scene name that is not a file lists the scenes there are.
fn read_scene(base: &Path, scene: &str) -> Result<toml::Table> {
    let path = scene_path(base, scene);
    if !scene.ends_with(".toml") && !path.exists() {
        let dir = path.parent().unwrap_or(Path::new("."));
        let mut names: Vec<String> = std::fs::read_dir(dir)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .filter_map(|e| e.file_name().to_str().and_then(|n| n.strip_suffix(".toml")).map(str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        let known = if names.is_empty() {
            format!("there are no scenes in {}", dir.display())
        } else {
            format!("the scenes are: {}", names.join(", "))
        };
        return Err(Error::ConfigParse {
            source_name: path.display().to_string(),
            message: format!("no scene `{scene}`: {known} (or give a path ending in .toml)"),
        });
    }
    read_table(&path)
}

fn read_table(path: &Path) -> Result<toml::Table> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| Error::ConfigParse { source_name: path.display().to_string(), message: format!("cannot read the file: {e}") })?;
    text.parse::<toml::Table>().map_err(|e| Error::ConfigParse { source_name: path.display().to_string(), message: e.to_string() })
}

/// Deep merge: tables merge key by key, anything else is replaced.
fn merge(base: &mut toml::Table, over: toml::Table) {
    for (k, v) in over {
        match (base.get_mut(&k), v) {
            (Some(toml::Value::Table(b)), toml::Value::Table(o)) => merge(b, o),
            (_, v) => {
                base.insert(k, v);
            }
        }
    }
}

/// Applies one `section.key=value` override; the value is TOML.
fn apply_set(table: &mut toml::Table, set: &str) -> Result<()> {
    let bad = |m: &str| Error::ConfigParse { source_name: format!("--set {set}"), message: m.to_string() };
    let (key, value) = set.split_once('=').ok_or_else(|| bad("expected section.key=value"))?;
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if parts.len() < 2 || parts.iter().any(|p| p.is_empty()) {
        return Err(bad("the key must be section.key, e.g. aggregate.porosity"));
    }
    let parsed: toml::Table = format!("v = {}", value.trim())
        .parse()
        .map_err(|_| bad("the value must be a TOML value: numbers as they are, strings quoted, e.g. trajectory.earth='\"flat\"'"))?;
    let value = parsed.get("v").cloned().ok_or_else(|| bad("empty value"))?;
    let mut t = table;
    for p in &parts[..parts.len() - 1] {
        let entry = t.entry(p.to_string()).or_insert_with(|| toml::Value::Table(toml::Table::new()));
        t = match entry {
            toml::Value::Table(tt) => tt,
            _ => return Err(bad(&format!("`{p}` is not a section"))),
        };
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

/// Turns serde's message into one that names the full key.
fn explain_serde(path: &str, inner: &str) -> String {
    // toml appends "\nin `section`"; the path already says where
    let inner = inner.lines().next().unwrap_or("").trim();
    if let Some(rest) = inner.strip_prefix("unknown field `") {
        let field = rest.split('`').next().unwrap_or("");
        let key = if path == "." || path.is_empty() || path == field || path.ends_with(&format!(".{field}")) {
            if path == "." || path.is_empty() {
                field.to_string()
            } else {
                path.to_string()
            }
        } else {
            format!("{path}.{field}")
        };
        let allowed = rest.split_once("expected ").map(|x| x.1).unwrap_or("");
        if let Some(k) = field.strip_prefix("dsmc_").filter(|_| path == "flow" || path.starts_with("flow.")) {
            return format!("config key `flow.{field}` is now `flow.dsmc.{k}`: the DSMC's keys form the [flow.dsmc] table");
        }
        return format!("unknown config key `{key}`; allowed here: {allowed}");
    }
    format!("config key `{path}`: {inner}")
}
