//! Atomic output files: a reader, a crash or a kill never sees a half-written file.
//!
//! [`write_atomic`] writes a temporary file beside the target (`.<name>.tmp-<pid>`, mode 0644),
//! fsyncs it, renames it over the target and fsyncs the folder. Errors name the file and the
//! operating system's own cause with its errno name (`ENOSPC`, `EROFS`, `EACCES`, …); the
//! temporary file is removed on failure, so a full disk never leaves a 0-byte file behind.

use std::fs::{File, OpenOptions};
use std::io::Write;
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// Permission bits of every output file (owner read/write, everyone read).
pub const OUTPUT_FILE_MODE: u32 = 0o644;

/// A file that could not be written: which file, which step, and the OS error.
#[derive(Debug, thiserror::Error)]
#[error("cannot write {path}: {step}: {}", describe_io(source))]
pub struct WriteError {
    pub path: PathBuf,
    pub step: &'static str,
    pub source: std::io::Error,
}

/// The errno's symbolic name for the common causes of a failed write, if it is one of them.
pub fn errno_name(code: i32) -> Option<&'static str> {
    Some(match code {
        libc::ENOSPC => "ENOSPC",
        libc::EROFS => "EROFS",
        libc::EACCES => "EACCES",
        libc::EPERM => "EPERM",
        libc::EDQUOT => "EDQUOT",
        libc::EIO => "EIO",
        libc::ENOENT => "ENOENT",
        libc::ENOTDIR => "ENOTDIR",
        libc::EISDIR => "EISDIR",
        libc::EEXIST => "EEXIST",
        libc::EFBIG => "EFBIG",
        libc::EMFILE => "EMFILE",
        libc::ENAMETOOLONG => "ENAMETOOLONG",
        libc::EXDEV => "EXDEV",
        _ => return None,
    })
}

/// An I/O error as text with its errno name: `No space left on device (ENOSPC, os error 28)`.
pub fn describe_io(e: &std::io::Error) -> String {
    match e.raw_os_error() {
        Some(code) => {
            let text = std::io::Error::from_raw_os_error(code).to_string();
            let text = text
                .strip_suffix(&format!(" (os error {code})"))
                .unwrap_or(&text)
                .to_owned();
            match errno_name(code) {
                Some(name) => format!("{text} ({name}, os error {code})"),
                None => format!("{text} (os error {code})"),
            }
        }
        None => e.to_string(),
    }
}

fn parent_of(path: &Path) -> &Path {
    match path.parent() {
        Some(d) if !d.as_os_str().is_empty() => d,
        _ => Path::new("."),
    }
}

/// The temporary sibling `path` is written through.
pub fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    parent_of(path).join(format!(".{name}.tmp-{}", std::process::id()))
}

/// Creates (truncates) `path` with mode 0644 regardless of the process's umask-less defaults.
pub fn create_output(path: &Path) -> std::io::Result<File> {
    let f = OpenOptions::new()
        .write(true)
        .create(true)
        .truncate(true)
        .mode(OUTPUT_FILE_MODE)
        .open(path)?;
    // `mode` is filtered by the umask; set the bits explicitly so that every output is 0644
    // (regular files only: never a device a path happens to lead to).
    if f.metadata()?.is_file() {
        f.set_permissions(std::os::unix::fs::PermissionsExt::from_mode(
            OUTPUT_FILE_MODE,
        ))?;
    }
    Ok(f)
}

/// Fsyncs a folder so that a rename in it survives a power loss.
pub fn sync_dir(dir: &Path) -> std::io::Result<()> {
    File::open(dir)?.sync_all()
}

/// Writes `bytes` to `path` atomically (temp + fsync + rename + folder fsync), mode 0644.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), WriteError> {
    let tmp = temp_path(path);
    let result = (|| {
        let err = |step| {
            move |source| WriteError {
                path: path.to_owned(),
                step,
                source,
            }
        };
        let mut f = create_output(&tmp).map_err(err("create"))?;
        f.write_all(bytes).map_err(err("write"))?;
        f.sync_all().map_err(err("fsync"))?;
        drop(f);
        std::fs::rename(&tmp, path).map_err(err("rename"))?;
        sync_dir(parent_of(path)).map_err(err("fsync folder"))
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// Moves a finished file `from` into place at `to` atomically (fsync `from`, rename, fsync folder).
pub fn persist(from: &Path, to: &Path) -> Result<(), WriteError> {
    let err = |step| {
        move |source| WriteError {
            path: to.to_owned(),
            step,
            source,
        }
    };
    File::open(from)
        .and_then(|f| f.sync_all())
        .map_err(err("fsync"))?;
    std::fs::rename(from, to).map_err(err("rename"))?;
    sync_dir(parent_of(to)).map_err(err("fsync folder"))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    #[test]
    fn writes_0644_and_leaves_no_temp_file() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        let mode = std::fs::metadata(&p).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o644);
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1, "only the target remains: {names:?}");
    }

    #[test]
    fn a_missing_folder_names_the_file_and_enoent() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("no/such/a.json");
        let e = write_atomic(&p, b"x").unwrap_err().to_string();
        assert!(e.contains("a.json") && e.contains("ENOENT"), "{e}");
    }

    #[test]
    fn a_full_disk_is_named_enospc_and_leaves_no_file() {
        // The temporary file is made a link to /dev/full, where every write fails with ENOSPC
        // (a real kernel error, as on a full disk).
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("summary.json");
        std::os::unix::fs::symlink("/dev/full", temp_path(&p)).unwrap();
        let e = write_atomic(&p, b"{}").unwrap_err().to_string();
        assert!(
            e.contains("summary.json")
                && e.contains("No space left on device (ENOSPC, os error 28)"),
            "{e}"
        );
        assert!(!p.exists(), "no (0-byte) summary is left behind");
        assert!(!temp_path(&p).exists(), "the temporary file is removed");
    }
}
