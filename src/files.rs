//! Files the commands write: never one of their inputs, and complete or not at all.
//!
//! An output is compared with the inputs as the file system sees them — device and inode
//! after following symbolic links — so `recover a.mcap ./link-to-a.mcap` is caught as surely
//! as `recover a.mcap a.mcap`. Whole-file outputs are written to a temporary file beside the
//! target (same directory, so the same file system) and renamed over it when complete: a
//! crash, a full disk or a failed encoder leaves the old file, never half of a new one.

use std::io::Write;
use std::path::{Path, PathBuf};

/// Why an output cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum FileError {
    /// The output is one of the command's inputs (perhaps through a link).
    #[error("{output} is the input {input}: refusing to write over it (choose another output)")]
    IsInput {
        /// The output as given.
        output: PathBuf,
        /// The input it resolves to.
        input: PathBuf,
    },
    /// The output exists and replacing it was not asked for.
    #[error(
        "{path} exists: refusing to replace it (give --force to replace it, or choose another output)"
    )]
    Exists {
        /// The output as given.
        path: PathBuf,
    },
    /// The temporary file, the write or the rename failed.
    #[error("cannot write {path}: {source}")]
    Io {
        /// The output as given.
        path: PathBuf,
        /// What the operating system reported.
        #[source]
        source: std::io::Error,
    },
}

/// Whether `a` and `b` name the same existing file (links followed).
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    {
        use std::os::unix::fs::MetadataExt;
        match (std::fs::metadata(a), std::fs::metadata(b)) {
            (Ok(x), Ok(y)) => x.dev() == y.dev() && x.ino() == y.ino(),
            _ => false,
        }
    }
    #[cfg(not(unix))]
    {
        match (a.canonicalize(), b.canonicalize()) {
            (Ok(x), Ok(y)) => x == y,
            _ => false,
        }
    }
}

/// Refuses an `output` that is one of `inputs`.
pub fn ensure_not_input(output: &Path, inputs: &[&Path]) -> Result<(), FileError> {
    match inputs.iter().find(|i| same_file(output, i)) {
        Some(input) => Err(FileError::IsInput {
            output: output.to_path_buf(),
            input: input.to_path_buf(),
        }),
        None => Ok(()),
    }
}

/// Refuses an `output` that already exists (a file, a link, anything) unless `replace`:
/// a user's file is replaced only when they asked for it.
pub fn ensure_new(output: &Path, replace: bool) -> Result<(), FileError> {
    if !replace && std::fs::symlink_metadata(output).is_ok() {
        return Err(FileError::Exists {
            path: output.to_path_buf(),
        });
    }
    Ok(())
}

/// A temporary file beside `path` (its directory made if missing), to be renamed over it.
pub fn temporary_beside(path: &Path) -> Result<tempfile::NamedTempFile, FileError> {
    let io = |source| FileError::Io {
        path: path.to_path_buf(),
        source,
    };
    let dir = match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(dir) => {
            std::fs::create_dir_all(dir).map_err(io)?;
            dir
        }
        None => Path::new("."),
    };
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    tempfile::Builder::new()
        .prefix(&format!(".{name}."))
        .suffix(".partial")
        .tempfile_in(dir)
        .map_err(io)
}

/// Moves a complete temporary file over `path`.
pub fn rename_into_place(tmp: tempfile::NamedTempFile, path: &Path) -> Result<(), FileError> {
    tmp.persist(path).map(drop).map_err(|e| FileError::Io {
        path: path.to_path_buf(),
        source: e.error,
    })
}

/// Writes `path` whole through `write`, beside it first and renamed when complete.
pub fn write_atomic(
    path: &Path,
    write: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> Result<(), FileError> {
    let io = |source| FileError::Io {
        path: path.to_path_buf(),
        source,
    };
    let tmp = temporary_beside(path)?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file());
        write(&mut w).map_err(io)?;
        w.flush().map_err(io)?;
    }
    tmp.as_file().sync_all().map_err(io)?;
    rename_into_place(tmp, path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_link_to_an_input_is_the_input() {
        let dir = tempfile::tempdir().unwrap();
        let input = dir.path().join("in.txt");
        std::fs::write(&input, b"keep me").unwrap();
        let link = dir.path().join("link.txt");
        std::os::unix::fs::symlink(&input, &link).unwrap();
        assert!(ensure_not_input(&input, &[&input]).is_err());
        let e = ensure_not_input(&link, &[&input]).unwrap_err();
        assert!(e.to_string().contains("refusing"), "{e}");
        let other = dir.path().join("other.txt");
        assert!(ensure_not_input(&other, &[&input]).is_ok());
        // A path that does not exist yet is never an input.
        assert!(!same_file(&other, &other));
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_and_no_debris() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out.csv");
        std::fs::write(&path, b"old").unwrap();
        let failed = write_atomic(&path, |w| {
            w.write_all(b"half")?;
            Err(std::io::Error::other("disk full"))
        });
        assert!(failed.is_err());
        assert_eq!(std::fs::read(&path).unwrap(), b"old");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
        write_atomic(&path, |w| w.write_all(b"new")).unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"new");
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }
}
