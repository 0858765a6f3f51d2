//! The stages: what each executable of `stages/` does, as library functions.
//! A stage locks its run directory, reads and checks its inputs, runs the
//! physics, writes its artifacts as one set (`io::OutputSet`) and draws its
//! pictures (`plot`). This is the only layer that does all of those; the
//! physics modules below it neither draw nor know about run directories'
//! other stages, and stages meet only through their files.

pub mod ablate;
pub mod aggregate;
pub mod entry;
pub mod fit;
pub mod flow;
