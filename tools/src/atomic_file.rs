//! Files replaced whole or not at all.
//!
//! A command that replaces a file (a map folder's `map.bin`, a `waypoints.bin`, a picture)
//! writes the new bytes beside it, flushes them to disk and renames them over it: a crash, a
//! full disk or Ctrl-C part way leaves the old file, never half a new one. Files that belong
//! together (a map folder) are staged first and renamed in one after another at the end, so a
//! failure while any of them is made leaves the whole old set (a rename that fails part way
//! leaves the ones before it in place: order them so that a reader can tell).
//!
//! ```
//! use vnplv_tools::atomic_file::{StagedFiles, write_atomically};
//!
//! let dir = std::env::temp_dir().join(format!("atomic-doc-{}", std::process::id()));
//! std::fs::create_dir_all(&dir).unwrap();
//! write_atomically(&dir.join("a.txt"), b"old").unwrap();
//! let mut set = StagedFiles::default();
//! set.stage(&dir.join("a.txt"), b"new").unwrap();
//! // Staged, not yet in place.
//! assert_eq!(std::fs::read(dir.join("a.txt")).unwrap(), b"old");
//! set.commit().unwrap();
//! assert_eq!(std::fs::read(dir.join("a.txt")).unwrap(), b"new");
//! std::fs::remove_dir_all(&dir).unwrap();
//! ```

use std::io::Write;
use std::path::{Path, PathBuf};

/// A file that could not be written or put in place.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct WriteError {
    /// The file.
    pub path: PathBuf,
    /// Why.
    #[source]
    pub source: std::io::Error,
}

/// Files written beside their places, to be renamed in by [`StagedFiles::commit`]; those
/// never committed are removed when it is dropped.
///
/// A path that is a symbolic link has its target replaced, not the link; one that is a device
/// or a pipe (`/dev/stdout`) is written in place at the commit, as a rename would replace the
/// node itself.
#[derive(Debug, Default)]
pub struct StagedFiles {
    /// (staged copy, place), in the order they go in.
    staged: Vec<(PathBuf, PathBuf)>,
    /// (place, bytes) of the places that are not files, written at the commit.
    in_place: Vec<(PathBuf, Vec<u8>)>,
}

impl StagedFiles {
    /// Writes `bytes` beside `path` (as `.NAME.partial` in its folder) and flushes them.
    pub fn stage(&mut self, path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
        let err = |source| WriteError {
            path: path.to_path_buf(),
            source,
        };
        let resolved;
        let path = match std::fs::metadata(path) {
            Ok(m) if !m.is_file() && !m.is_dir() => {
                self.in_place.push((path.to_path_buf(), bytes.to_vec()));
                return Ok(());
            }
            Ok(_) => {
                resolved = path.canonicalize().map_err(err)?;
                resolved.as_path()
            }
            Err(_) => path,
        };
        let name = path.file_name().ok_or_else(|| {
            err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "not a file name",
            ))
        })?;
        let mut partial = std::ffi::OsString::from(".");
        partial.push(name);
        partial.push(".partial");
        let tmp = path.with_file_name(partial);
        // Recorded before it is written, so that a failed write is cleaned up on drop too.
        self.staged.push((tmp.clone(), path.to_path_buf()));
        let mut f = std::fs::File::create(&tmp).map_err(err)?;
        f.write_all(bytes).map_err(err)?;
        f.sync_all().map_err(err)
    }

    /// Renames every staged file into its place, in the order staged, then writes the places
    /// that are not files.
    pub fn commit(mut self) -> Result<(), WriteError> {
        let staged = std::mem::take(&mut self.staged);
        let mut left = staged.iter();
        for (tmp, path) in left.by_ref() {
            if let Err(source) = std::fs::rename(tmp, path) {
                // The ones not renamed are still staged: put them back for drop to remove.
                self.staged = std::iter::once((tmp.clone(), path.clone()))
                    .chain(left.cloned())
                    .collect();
                return Err(WriteError {
                    path: path.clone(),
                    source,
                });
            }
        }
        for (path, bytes) in std::mem::take(&mut self.in_place) {
            std::fs::write(&path, bytes).map_err(|source| WriteError { path, source })?;
        }
        Ok(())
    }
}

impl Drop for StagedFiles {
    fn drop(&mut self) {
        for (tmp, _) in &self.staged {
            // Best effort: a staged copy that cannot be removed is only a stray dot-file.
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// Replaces `path` with `bytes` whole, or leaves it as it was.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let mut one = StagedFiles::default();
    one.stage(path, bytes)?;
    one.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("vnplv-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_set_dropped_before_its_commit_leaves_the_old_files_and_no_stray_copy() {
        let d = scratch("dropped");
        write_atomically(&d.join("map.bin"), b"old map").unwrap();
        {
            let mut set = StagedFiles::default();
            set.stage(&d.join("land.geojson"), b"new land").unwrap();
            set.stage(&d.join("map.bin"), b"new map").unwrap();
            // A failure here (the next file cannot be made) drops the set.
        }
        assert_eq!(names(&d), ["map.bin"]);
        assert_eq!(std::fs::read(d.join("map.bin")).unwrap(), b"old map");
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn a_commit_puts_every_file_in_place() {
        let d = scratch("committed");
        let mut set = StagedFiles::default();
        set.stage(&d.join("a"), b"1").unwrap();
        set.stage(&d.join("b"), b"2").unwrap();
        set.commit().unwrap();
        assert_eq!(names(&d), ["a", "b"]);
        assert_eq!(std::fs::read(d.join("b")).unwrap(), b"2");
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn a_rename_that_fails_names_the_file_and_removes_what_is_left_staged() {
        let d = scratch("blocked");
        // A folder in the place of the second file: renaming a file over it fails.
        std::fs::create_dir_all(d.join("b").join("inside")).unwrap();
        let mut set = StagedFiles::default();
        set.stage(&d.join("a"), b"1").unwrap();
        set.stage(&d.join("b"), b"2").unwrap();
        set.stage(&d.join("c"), b"3").unwrap();
        let e = set.commit().unwrap_err();
        assert_eq!(e.path, d.join("b"));
        assert_eq!(names(&d), ["a", "b"]);
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn a_link_keeps_pointing_at_its_file_which_is_replaced() {
        // A rename over the link replaced the link itself with a file.
        let d = scratch("link");
        write_atomically(&d.join("real.png"), b"old").unwrap();
        std::os::unix::fs::symlink(d.join("real.png"), d.join("link.png")).unwrap();
        write_atomically(&d.join("link.png"), b"new").unwrap();
        let link = std::fs::symlink_metadata(d.join("link.png")).unwrap();
        assert!(link.file_type().is_symlink());
        assert_eq!(std::fs::read(d.join("real.png")).unwrap(), b"new");
        assert_eq!(names(&d), ["link.png", "real.png"]);
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn a_pipe_is_written_in_place_not_renamed_over() {
        // As `--png /dev/stdout` would be: a rename replaced the node with a file.
        let d = scratch("pipe");
        let fifo = d.join("out.png");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !made.is_ok_and(|s| s.success()) {
            eprintln!("no mkfifo here: skipped");
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        write_atomically(&fifo, b"bytes").unwrap();
        assert_eq!(reader.join().unwrap(), b"bytes");
        let m = std::fs::symlink_metadata(&fifo).unwrap();
        assert!(!m.is_file(), "the pipe was replaced by a file");
        assert_eq!(names(&d), ["out.png"]);
        std::fs::remove_dir_all(d).unwrap();
    }

    #[test]
    fn a_file_in_a_missing_folder_is_an_error_naming_it() {
        let d = scratch("missing");
        let p = d.join("no").join("x.png");
        let e = write_atomically(&p, b"png").unwrap_err();
        assert_eq!(e.path, p);
        assert_eq!(names(&d), Vec::<String>::new());
        std::fs::remove_dir_all(d).unwrap();
    }
}
