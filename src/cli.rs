//! What every stage executable shares: `--config`, `--scene`, `--run-dir`,
//! repeatable `--set section.key=value`, and the exit codes of [`crate::Error`].

use crate::config::{Config, ConfigSource};
use crate::error::Result;
use std::path::PathBuf;

#[derive(Debug, Clone, clap::Args)]
pub struct CommonArgs {
    /// The pipeline config.
    #[arg(long, default_value = "pipeline.toml")]
    pub config: PathBuf,
    /// A scene: `scenes/<NAME>.toml` beside the config (or a path ending in .toml), merged over it.
    #[arg(long)]
    pub scene: Option<String>,
    /// Where the stage reads its inputs and writes its outputs.
    #[arg(long, default_value = ".")]
    pub run_dir: PathBuf,
    /// Override one key: `section.key=value`, the value in TOML (strings quoted). Repeatable.
    #[arg(long = "set", value_name = "SECTION.KEY=VALUE")]
    pub sets: Vec<String>,
}

impl CommonArgs {
    pub fn load(&self) -> Result<Config> {
        Config::load(&ConfigSource { file: Some(self.config.clone()), scene: self.scene.clone(), sets: self.sets.clone() })
    }
}

/// Runs a stage body; on error prints the message and exits with its code.
pub fn exit_on_error<T>(result: Result<T>) -> T {
    match result {
        Ok(v) => v,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}

/// A progress bar on stderr (hidden when stderr is not a terminal).
pub fn spinner(msg: &str) -> indicatif::ProgressBar {
    let pb = indicatif::ProgressBar::new_spinner();
    pb.set_style(indicatif::ProgressStyle::with_template("{spinner} {elapsed_precise} {msg}").expect("template"));
    pb.set_message(msg.to_string());
    pb
}
