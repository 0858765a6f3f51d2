//! The coupled stage's checkpoint (`entry_checkpoint.bin`, with the view
//! factors beside it in `entry_checkpoint.view_factors.bin`, rewritten only
//! when they change): written at flow-solution boundaries, read by `--resume`.

use super::coupled::{State, CHECKPOINT_FILE};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use std::path::{Path, PathBuf};

/// The file of the view factors, beside the checkpoint (one of the stage's outputs).
pub const VIEW_FACTORS_FILE: &str = "entry_checkpoint.view_factors.bin";

pub fn checkpoint_path(run_dir: &Path) -> PathBuf {
    run_dir.join(CHECKPOINT_FILE)
}

/// The view factors of a checkpoint, beside it.
pub fn view_factor_path(ckpt: &Path) -> PathBuf {
    ckpt.with_file_name(VIEW_FACTORS_FILE)
}

/// Writes the checkpoint; the view factors only when `vf_changed`.
pub fn write_checkpoint(path: &Path, s: &State, vf_changed: bool) -> Result<()> {
    if vf_changed {
        let vp = view_factor_path(path);
        write_atomic(&vp, |f| {
            bincode::serialize_into(std::io::BufWriter::new(f), &(s.radiation.version, &s.radiation.view_factors))
                .map_err(|e| Error::io(&vp, format!("checkpoint: {e}")))
        })?;
    }
    write_atomic(path, |f| bincode::serialize_into(std::io::BufWriter::new(f), s).map_err(|e| Error::io(path, format!("checkpoint: {e}"))))
}

pub fn read_checkpoint(path: &Path) -> Result<State> {
    let f = std::fs::File::open(path).map_err(|e| Error::input(path, format!("cannot open the checkpoint to resume from: {e}")))?;
    let mut s: State =
        bincode::deserialize_from(std::io::BufReader::new(f)).map_err(|e| Error::input(path, format!("not a readable checkpoint: {e}")))?;
    let vp = view_factor_path(path);
    let f = std::fs::File::open(&vp).map_err(|e| Error::input(&vp, format!("cannot open the checkpoint's view factors: {e}")))?;
    let (count, vf): (u64, Option<crate::radiation::ViewFactors>) =
        bincode::deserialize_from(std::io::BufReader::new(f)).map_err(|e| Error::input(&vp, format!("not readable view factors: {e}")))?;
    if count != s.radiation.version {
        return Err(Error::input(&vp, format!("view factors of version {count}, the checkpoint needs version {}", s.radiation.version)));
    }
    s.radiation.view_factors = vf;
    Ok(s)
}
