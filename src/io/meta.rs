//! Provenance stored in each artifact's Parquet key-value metadata.

use crate::config::Config;
use std::collections::BTreeMap;

/// Key prefix of all our metadata keys.
pub const PREFIX: &str = "dustball.";

/// What produced an artifact, from which config sections and inputs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ArtifactMeta {
    /// Producing stage, e.g. `dustball-aggregate`.
    pub stage: String,
    /// Crate version.
    pub version: String,
    /// Names of the config sections the stage read.
    pub sections: Vec<String>,
    /// Their resolved TOML text.
    pub config_toml: String,
    /// SHA-256 of `config_toml`.
    pub config_hash: String,
    /// Seed of the stage's random numbers, if it uses any.
    pub seed: Option<u64>,
    /// Input artifact file name → SHA-256 of its bytes.
    pub inputs: BTreeMap<String, String>,
    /// Further stage-specific facts (e.g. the measured porosity).
    pub extra: BTreeMap<String, String>,
}

impl ArtifactMeta {
    pub fn new(stage: &str, cfg: &Config, sections: &[&str], seed: Option<u64>) -> Self {
        ArtifactMeta {
            stage: stage.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            sections: sections.iter().map(|s| s.to_string()).collect(),
            config_toml: cfg.section_text(sections),
            config_hash: cfg.section_hash(sections),
            seed,
            inputs: BTreeMap::new(),
            extra: BTreeMap::new(),
        }
    }

    /// As key-value pairs, sorted, all keys prefixed `dustball.`.
    pub fn to_pairs(&self) -> Vec<(String, String)> {
        let mut v = vec![
            (format!("{PREFIX}stage"), self.stage.clone()),
            (format!("{PREFIX}version"), self.version.clone()),
            (format!("{PREFIX}config_sections"), self.sections.join(",")),
            (format!("{PREFIX}config_toml"), self.config_toml.clone()),
            (format!("{PREFIX}config_hash"), self.config_hash.clone()),
            (format!("{PREFIX}inputs"), serde_json::to_string(&self.inputs).expect("json")),
        ];
        if let Some(seed) = self.seed {
            v.push((format!("{PREFIX}seed"), seed.to_string()));
        }
        for (k, val) in &self.extra {
            v.push((format!("{PREFIX}{k}"), val.clone()));
        }
        v
    }

    /// Reads our keys back; `None` for a file without them (e.g. written by a user).
    pub fn from_pairs(pairs: &BTreeMap<String, String>) -> Option<Self> {
        let get = |k: &str| pairs.get(&format!("{PREFIX}{k}")).cloned();
        let stage = get("stage")?;
        // the values checksum belongs to the file, not to the provenance (parquet_io)
        let known =
            ["stage", "version", "config_sections", "config_toml", "config_hash", "inputs", "seed", "values_sha256", "values_columns"];
        let extra = pairs
            .iter()
            .filter_map(|(k, v)| k.strip_prefix(PREFIX).map(|s| (s.to_string(), v.clone())))
            .filter(|(k, _)| !known.contains(&k.as_str()))
            .collect();
        Some(ArtifactMeta {
            stage,
            version: get("version").unwrap_or_default(),
            sections: get("config_sections")
                .map(|s| s.split(',').filter(|x| !x.is_empty()).map(String::from).collect())
                .unwrap_or_default(),
            config_toml: get("config_toml").unwrap_or_default(),
            config_hash: get("config_hash").unwrap_or_default(),
            seed: get("seed").and_then(|s| s.parse().ok()),
            inputs: get("inputs").and_then(|s| serde_json::from_str(&s).ok()).unwrap_or_default(),
            extra,
        })
    }
}
