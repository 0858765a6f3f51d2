//! Stage 2's physics: from the aggregate to the separated grains — the
//! coupled flow–DEM–heat simulation (`[entry] mode = "coupled"`, Sect. 3.3)
//! or the cheap model (`"instant-breakup"`). The stage itself (files,
//! progress, pictures) is `stage::entry`.

pub mod checkpoint;
pub mod coupled;
pub mod coupling;
pub mod instant_breakup;

pub const STAGE: &str = "dustball-entry";
/// The files stage 2 owns in a run directory (replaced as one set by a fresh
/// run, in either mode; a resumed run keeps them). `snapshots/` is a folder.
pub const OUTPUTS: &[&str] = &[
    "separated.parquet",
    "entry_history.parquet",
    "snapshots/",
    coupled::CHECKPOINT_FILE,
    checkpoint::VIEW_FACTORS_FILE,
    "rotation_vs_height.png",
    "porosity_vs_height.png",
    "bonds_vs_height.png",
    "temperature_vs_height.png",
    "temperature_cut.png",
    "grain_density.png",
];
/// Sections the entry stage reads (the coupled mode reads them all; the
/// instant break-up a subset, but one list keeps the Makefile's stamps simple).
pub const SECTIONS: &[&str] = &["material", "atmosphere", "trajectory", "flow", "radiation", "dem", "thermal", "coupling", "entry"];

pub use crate::io::records::{read_separated, write_separated, Separated};
