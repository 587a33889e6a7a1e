//! Atomic file replacement: write a temporary file in the target's directory, fsync it, then
//! rename it over the target. A reader (or a killed process) sees either the old file or the
//! complete new one, never a torn write.

use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

static TEMP_COUNTER: AtomicU64 = AtomicU64::new(0);

/// Writes `bytes` to `path` atomically (temp file in the same directory, fsync, rename).
pub fn write_atomic(path: impl AsRef<Path>, bytes: &[u8]) -> io::Result<()> {
    write_atomic_with(path, |w| w.write_all(bytes))
}

/// Writes `path` atomically with the content produced by `write`.
///
/// The closure writes into a buffered temporary file in the same directory. If the closure
/// fails, the temporary file is removed and the target is left untouched; otherwise the
/// temporary file is flushed, fsynced and renamed over `path`.
pub fn write_atomic_with<F>(path: impl AsRef<Path>, write: F) -> io::Result<()>
where
    F: FnOnce(&mut BufWriter<File>) -> io::Result<()>,
{
    replace_atomic_via_path(path, |tmp| {
        let file = File::create(tmp)?;
        let mut w = BufWriter::with_capacity(1 << 16, file);
        write(&mut w)?;
        w.flush()?;
        Ok(())
    })
}

/// Replaces `path` atomically with a file that `produce` creates at the temporary path it is
/// given (for writers that insist on opening the file themselves, e.g. image encoders).
///
/// The temporary path is in the same directory as `path` and keeps its extension, so encoders
/// that pick a format from the extension behave as for `path`. After `produce` returns `Ok`,
/// the temporary file is fsynced and renamed over `path`; on error it is removed.
pub fn replace_atomic_via_path<T, E, F>(path: impl AsRef<Path>, produce: F) -> Result<T, E>
where
    F: FnOnce(&Path) -> Result<T, E>,
    E: From<io::Error>,
{
    let path = path.as_ref();
    let tmp = temp_path_for(path)?;
    let result = produce(&tmp).and_then(|value| {
        finish(&tmp, path)?;
        Ok(value)
    });
    if result.is_err() {
        let _ = fs::remove_file(&tmp);
    }
    result
}

/// Fsyncs `tmp`, renames it to `path` and (on Unix) fsyncs the directory.
fn finish(tmp: &Path, path: &Path) -> io::Result<()> {
    File::open(tmp)?.sync_all()?;
    fs::rename(tmp, path)?;
    sync_dir(path);
    Ok(())
}

/// Best-effort fsync of the directory holding `path`, so the rename itself is durable.
fn sync_dir(path: &Path) {
    #[cfg(unix)]
    if let Some(dir) = path.parent() {
        let dir = if dir.as_os_str().is_empty() {
            Path::new(".")
        } else {
            dir
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = path;
}

/// A fresh temporary path next to `path`: `.<name>.<pid>.<n>.tmp[.<ext>]`.
fn temp_path_for(path: &Path) -> io::Result<PathBuf> {
    let name = path.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("not a file path: {}", path.display()),
        )
    })?;
    let n = TEMP_COUNTER.fetch_add(1, Ordering::Relaxed);
    let mut tmp_name = format!(
        ".{}.{}.{}.tmp",
        name.to_string_lossy(),
        std::process::id(),
        n
    );
    if let Some(ext) = path.extension() {
        tmp_name.push('.');
        tmp_name.push_str(&ext.to_string_lossy());
    }
    Ok(path.with_file_name(tmp_name))
}
