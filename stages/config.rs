//! Prints the resolved config sections a stage reads, or keeps a stamp file
//! that changes only when they change (what the Makefile depends on).
use clap::Parser;
use dustball::cli::{exit_on_error, CommonArgs};
use dustball::Error;

#[derive(Parser)]
#[command(name = "dustball-config", about = "Resolve and validate the config; write per-stage stamps")]
struct Args {
    #[command(flatten)]
    common: CommonArgs,
    /// Comma-separated sections (default: all).
    #[arg(long, conflicts_with = "stage")]
    sections: Option<String>,
    /// The sections a stage reads: aggregate, entry, ablate or fit.
    #[arg(long)]
    stage: Option<String>,
    /// Write the resolved sections to this file, but only if its content changes.
    #[arg(long)]
    stamp: Option<std::path::PathBuf>,
}

fn main() {
    let args = Args::parse();
    let cfg = exit_on_error(args.common.load());
    let names: Vec<String> = match (&args.sections, &args.stage) {
        (Some(s), _) => s.split(',').map(|x| x.trim().to_string()).filter(|x| !x.is_empty()).collect(),
        (None, Some(stage)) => {
            let list: &[&str] = match stage.as_str() {
                "aggregate" => dustball::aggregate::SECTIONS,
                "entry" => dustball::entry::SECTIONS,
                "ablate" => dustball::ablation::SECTIONS,
                "fit" => dustball::fit::SECTIONS,
                "flow" => dustball::stage::flow::SECTIONS,
                other => exit_on_error(Err(Error::Usage(format!(
                    "--stage: unknown stage `{other}`; known: aggregate, entry, ablate, fit, flow"
                )))),
            };
            list.iter().map(|s| s.to_string()).collect()
        }
        (None, None) => dustball::config::SECTIONS.iter().map(|s| s.to_string()).collect(),
    };
    for n in &names {
        if !dustball::config::SECTIONS.contains(&n.as_str()) {
            exit_on_error::<()>(Err(Error::Usage(format!(
                "--sections: unknown section `{n}`; known: {}",
                dustball::config::SECTIONS.join(", ")
            ))));
        }
    }
    let refs: Vec<&str> = names.iter().map(|s| s.as_str()).collect();
    let text = cfg.section_text(&refs);
    match &args.stamp {
        None => print!("{text}"),
        Some(path) => {
            if std::fs::read_to_string(path).ok().as_deref() != Some(text.as_str()) {
                exit_on_error(dustball::io::write_atomic(path, |f| {
                    use std::io::Write;
                    f.write_all(text.as_bytes()).map_err(|e| Error::io(path, e))
                }));
            }
        }
    }
}
