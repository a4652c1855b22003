//! Atomic output: write to a temporary file in the same directory, then rename,
//! so that a reader never sees a half-written file.

use std::io::Write;
use std::path::Path;

use crate::error::{Error, Result};

/// Write `bytes` to `path` atomically (temp file + fsync + rename). Creates parent directories.
///
/// Only a regular file (or a path that does not exist yet) is replaced by rename. A symbolic
/// link is followed, so the link survives and its target is replaced. A path that names a
/// device or a FIFO (`/dev/null`, `/dev/stdout`, a named pipe) cannot be replaced without
/// destroying it, so the bytes are written straight into it instead. A directory is an error.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    if let Ok(meta) = std::fs::metadata(path) {
        if meta.is_dir() {
            return Err(Error::io(
                path,
                std::io::Error::other("is a directory, not a file"),
            ));
        }
        if !meta.is_file() {
            return write_in_place(path, bytes);
        }
    }
    let target = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    replace_by_rename(&target, bytes).map_err(|e| Error::io(path, e))
}

/// Write into an existing special file (device, FIFO) without replacing it.
fn write_in_place(path: &Path, bytes: &[u8]) -> Result<()> {
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::OpenOptions::new().write(true).open(path)?;
        f.write_all(bytes)?;
        f.flush()
    })();
    result.map_err(|e| Error::io(path, e))
}

/// Temp file in the same directory, fsync, rename over `path`.
fn replace_by_rename(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let dir = match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    };
    std::fs::create_dir_all(dir)?;
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| -> std::io::Result<()> {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_and_replaces() {
        let d = std::env::temp_dir().join(format!("tyrefit-atomic-{}", std::process::id()));
        let p = d.join("sub").join("a.txt");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let leftovers: Vec<_> = std::fs::read_dir(p.parent().unwrap()).unwrap().collect();
        assert_eq!(leftovers.len(), 1);
        std::fs::remove_dir_all(&d).unwrap();
    }

    fn scratch(tag: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("tyrefit-atomic-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[cfg(unix)]
    #[test]
    fn symlink_is_followed_and_kept() {
        use std::os::unix::fs::symlink;
        let d = scratch("link");
        let target = d.join("real.json");
        std::fs::write(&target, b"old").unwrap();
        let link = d.join("link.json");
        symlink(&target, &link).unwrap();
        write_atomic(&link, b"new").unwrap();
        assert!(std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read(&target).unwrap(), b"new");
        std::fs::remove_dir_all(&d).unwrap();
    }

    /// A FIFO stands for `/dev/null` and `/dev/stdout`: it must receive the bytes and still be
    /// a FIFO afterwards (a rename over `/dev/null` turns it into a regular file for every
    /// process on the machine).
    #[cfg(unix)]
    #[test]
    fn special_file_is_written_in_place_not_replaced() {
        use std::os::unix::fs::FileTypeExt;
        let d = scratch("fifo");
        let fifo = d.join("pipe");
        let made = std::process::Command::new("mkfifo").arg(&fifo).status();
        if !matches!(made, Ok(s) if s.success()) {
            eprintln!("mkfifo not available; skipping");
            return;
        }
        let reader = {
            let fifo = fifo.clone();
            std::thread::spawn(move || std::fs::read(fifo).unwrap())
        };
        write_atomic(&fifo, b"through the pipe").unwrap();
        assert!(std::fs::symlink_metadata(&fifo)
            .unwrap()
            .file_type()
            .is_fifo());
        assert_eq!(reader.join().unwrap(), b"through the pipe");
        std::fs::remove_dir_all(&d).unwrap();
    }

    #[test]
    fn directory_target_is_an_error_naming_it() {
        let d = scratch("dir");
        let err = write_atomic(&d, b"x").unwrap_err().to_string();
        assert!(err.contains(&d.display().to_string()), "{err}");
        assert!(err.contains("directory"), "{err}");
        std::fs::remove_dir_all(&d).unwrap();
    }
}
