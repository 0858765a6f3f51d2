//! The coupled stage's checkpoint (`entry_checkpoint.bin`, with the view
//! factors beside it in `entry_checkpoint.view_factors.bin`, rewritten only
//! when they change): written at flow-solution boundaries, read by `--resume`.

use super::coupled::{State, CHECKPOINT_FILE};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use bincode::Options;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

/// The first bytes of both checkpoint files: a name, then the format's
/// version. A checkpoint is the coupled stage's `State` as bincode, so any
/// change of that struct changes the bytes; the version is raised with it,
/// and a checkpoint of another version is refused with a clear message (an
/// old one used to be read as garbage: a length prefix of 4e18 bytes).
const MAGIC: &[u8; 16] = b"dustball-ckpt\0\0\0";
/// Raise when `State` (or the view-factor file) changes its serialised form.
/// 4: the history rows' `dem_grains`, `rigid_clusters`, `ballistic_grains`.
/// 5: the history rows' `dem_step_s`.
/// 6: the history rows' and the counts' `dem_step_retries`.
/// 7: the history rows' and the counts' `dem_steps`.
/// 8: the history rows' `dem_local_grains`.
pub const FORMAT_VERSION: u32 = 8;

/// bincode as `bincode::serialize_into` writes it (fixed-width integers,
/// trailing bytes allowed), reading at most `limit` bytes: a corrupt length
/// prefix is an error, not an allocation of its value.
fn options(limit: u64) -> impl Options {
    bincode::DefaultOptions::new().with_fixint_encoding().allow_trailing_bytes().with_limit(limit)
}

fn write_header(w: &mut impl Write) -> std::io::Result<()> {
    w.write_all(MAGIC)?;
    w.write_all(&FORMAT_VERSION.to_le_bytes())
}

/// Opens a checkpoint file and checks its header; returns the reader after it
/// and the bytes left.
fn open_checked(path: &Path, what: &str) -> Result<(std::io::BufReader<std::fs::File>, u64)> {
    let f = std::fs::File::open(path).map_err(|e| Error::input(path, format!("cannot open {what}: {e}")))?;
    let len = f.metadata().map(|m| m.len()).unwrap_or(0);
    let mut r = std::io::BufReader::new(f);
    let mut head = [0u8; 20];
    let refuse = |found: String| {
        Error::input(
            path,
            format!(
                "{what} is {found}; this build reads checkpoint format version {FORMAT_VERSION}. A checkpoint holds the stage's \
                 whole state and cannot be carried across versions: run the stage again without --resume"
            ),
        )
    };
    if r.read_exact(&mut head).is_err() || &head[..16] != MAGIC {
        return Err(refuse("not a dustball checkpoint of this format (written by an older build, or another file)".into()));
    }
    let v = u32::from_le_bytes([head[16], head[17], head[18], head[19]]);
    if v != FORMAT_VERSION {
        return Err(refuse(format!("of checkpoint format version {v}")));
    }
    Ok((r, len.saturating_sub(20)))
}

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
            let mut w = std::io::BufWriter::new(f);
            write_header(&mut w).map_err(|e| Error::io(&vp, format!("checkpoint: {e}")))?;
            bincode::serialize_into(w, &(s.radiation.version, &s.radiation.view_factors))
                .map_err(|e| Error::io(&vp, format!("checkpoint: {e}")))
        })?;
    }
    write_atomic(path, |f| {
        let mut w = std::io::BufWriter::new(f);
        write_header(&mut w).map_err(|e| Error::io(path, format!("checkpoint: {e}")))?;
        bincode::serialize_into(w, s).map_err(|e| Error::io(path, format!("checkpoint: {e}")))
    })
}

pub fn read_checkpoint(path: &Path) -> Result<State> {
    let (r, left) = open_checked(path, "the checkpoint to resume from")?;
    let mut s: State = options(left).deserialize_from(r).map_err(|e| Error::input(path, format!("not a readable checkpoint: {e}")))?;
    let vp = view_factor_path(path);
    let (r, left) = open_checked(&vp, "the checkpoint's view factors")?;
    let (count, vf): (u64, Option<crate::radiation::ViewFactors>) =
        options(left).deserialize_from(r).map_err(|e| Error::input(&vp, format!("not readable view factors: {e}")))?;
    if count != s.radiation.version {
        return Err(Error::input(&vp, format!("view factors of version {count}, the checkpoint needs version {}", s.radiation.version)));
    }
    s.radiation.view_factors = vf;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refused(bytes: &[u8], name: &str, expect: &[&str]) {
        let dir = std::env::temp_dir().join(format!("dustball-ckpt-{}-{name}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(crate::entry::coupled::CHECKPOINT_FILE);
        std::fs::write(&p, bytes).unwrap();
        std::fs::write(view_factor_path(&p), bytes).unwrap();
        let e = read_checkpoint(&p).err().unwrap_or_else(|| panic!("{name}: read"));
        let msg = e.to_string();
        assert!(matches!(e, Error::Input { .. }), "{name}: an input error (exit 2): {e:?}");
        for s in expect.iter().chain(&[crate::entry::coupled::CHECKPOINT_FILE]) {
            assert!(msg.contains(s), "{name}: {msg:?} lacks {s:?}");
        }
        std::fs::remove_dir_all(&dir).ok();
    }

    fn header(v: u32) -> Vec<u8> {
        let mut b = MAGIC.to_vec();
        b.extend_from_slice(&v.to_le_bytes());
        b
    }

    #[test]
    fn a_checkpoint_of_another_format_or_a_corrupt_one_is_refused_by_name_without_reading_garbage() {
        // what an old build wrote: bincode from the first byte (here a length prefix of ~4.6e18)
        refused(&[0x56, 0x34, 0x12, 0xf0, 0xde, 0xbc, 0x3a, 0x3f, 1, 2, 3], "old", &["older build", "without --resume"]);
        refused(b"", "empty", &["not a dustball checkpoint"]);
        refused(&header(FORMAT_VERSION - 1), "version", &[&format!("version {}", FORMAT_VERSION - 1), "without --resume"]);
        // the right header, then a length prefix far beyond the file: an error, not an allocation
        let mut b = header(FORMAT_VERSION);
        b.extend_from_slice(&[0xff; 8]);
        b.extend_from_slice(&[0; 32]);
        refused(&b, "corrupt", &["not a readable checkpoint"]);
    }
}
