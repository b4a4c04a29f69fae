//! Whole-file writes that never leave a half-written output: write a temporary file
//! `.NAME.partial-PID` in the same directory, flush it to disk, then rename it over the
//! destination. A destination that exists and is not a regular file (`/dev/stdout`, `/dev/full`,
//! a pipe) is written in place: renaming over a device would replace it.
//!
//! Partial files are registered while they exist: [`clean_up_on_signals`] removes them on
//! SIGINT, SIGTERM or SIGHUP and exits 128 + the signal (130, 143, 129), and creating the partial
//! file of `X` first removes the partial files of `X` whose process is gone (SIGKILL, a crash,
//! a power cut). Errors name the destination, the step and the operating system's cause.
//! Must not import rerun or any crate above.

use std::fs::{self, File, OpenOptions};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use anyhow::{Context, bail};

/// The partial files of this process that exist now. Held while a partial file is created,
/// renamed or removed, and by the signal handler until the process exits, so a signal never
/// races a new partial file.
static PARTIALS: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn partials() -> MutexGuard<'static, Vec<PathBuf>> {
    // A panic while holding the list leaves it valid: every change is one push or retain.
    PARTIALS.lock().unwrap_or_else(|e| e.into_inner())
}

/// The temporary name used while `path` is being written.
fn temporary_path(path: &Path) -> PathBuf {
    path.with_file_name(format!("{}{}", partial_prefix(path), std::process::id()))
}

/// `.NAME.partial-`: what every process's temporary file for `path` starts with.
fn partial_prefix(path: &Path) -> String {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    format!(".{name}.partial-")
}

/// An output file being written: a registered temporary file beside the destination that
/// [`PendingFile::commit`] renames over it, or the destination itself when that is a device
/// or a pipe. Dropped without a commit, it removes the temporary file.
#[derive(Debug)]
pub struct PendingFile {
    path: PathBuf,
    /// The temporary file; `None` when writing in place, or once renamed into place.
    tmp: Option<PathBuf>,
}

impl PendingFile {
    /// Start writing `path`: create its directory if missing, remove the partial files of
    /// `path` that dead processes left, and create this process's temporary file (or open
    /// `path` itself if it is a device or a pipe). Returns the guard and the file to write.
    pub fn create(path: &Path) -> anyhow::Result<(PendingFile, File)> {
        match fs::metadata(path) {
            Ok(m) if m.is_dir() => bail!("{} is a directory", path.display()),
            Ok(m) if !m.is_file() => {
                let file = OpenOptions::new()
                    .write(true)
                    .open(path)
                    .with_context(|| format!("opening {}", path.display()))?;
                let pending = PendingFile {
                    path: path.to_path_buf(),
                    tmp: None,
                };
                return Ok((pending, file));
            }
            _ => {}
        }
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            fs::create_dir_all(dir)
                .with_context(|| format!("creating directory {}", dir.display()))?;
        }
        remove_stale_partials(path);
        let tmp = temporary_path(path);
        let mut registry = partials();
        let file = File::create(&tmp)
            .with_context(|| format!("creating temporary file {}", tmp.display()))?;
        registry.push(tmp.clone());
        drop(registry);
        let pending = PendingFile {
            path: path.to_path_buf(),
            tmp: Some(tmp),
        };
        Ok((pending, file))
    }

    /// The destination.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The temporary file being written, `None` when writing in place.
    pub fn temporary(&self) -> Option<&Path> {
        self.tmp.as_deref()
    }

    /// Flush `file` (which [`PendingFile::create`] returned, fully written) to disk and rename
    /// it over the destination. On error the destination is untouched and the temporary file
    /// is removed when `self` drops.
    pub fn commit(mut self, file: File) -> anyhow::Result<()> {
        let Some(tmp) = self.tmp.clone() else {
            // A device or a pipe: there is nothing to rename, and fsync would fail on most.
            return Ok(());
        };
        file.sync_all()
            .with_context(|| format!("flushing {} to disk", tmp.display()))?;
        drop(file);
        let mut registry = partials();
        fs::rename(&tmp, &self.path)
            .with_context(|| format!("renaming {} to {}", tmp.display(), self.path.display()))?;
        registry.retain(|p| *p != tmp);
        self.tmp = None;
        Ok(())
    }
}

impl Drop for PendingFile {
    fn drop(&mut self) {
        if let Some(tmp) = self.tmp.take() {
            let mut registry = partials();
            let _ = fs::remove_file(&tmp);
            registry.retain(|p| *p != tmp);
        }
    }
}

/// Remove `.NAME.partial-PID` files of `path` whose process no longer runs (no `/proc/PID`).
/// Where there is no `/proc`, nothing is removed: a live writer cannot be told from a dead one.
/// A PID the system has since given to another process keeps its file until that one ends.
fn remove_stale_partials(path: &Path) {
    if !Path::new("/proc/self").exists() {
        return;
    }
    let prefix = partial_prefix(path);
    let dir = match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => d,
        None => Path::new("."),
    };
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    let own = std::process::id().to_string();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(|n| n.strip_prefix(&prefix)) else {
            continue;
        };
        let is_pid = !pid.is_empty() && pid.bytes().all(|b| b.is_ascii_digit());
        if !is_pid || pid == own || Path::new("/proc").join(pid).exists() {
            continue;
        }
        if entry.file_type().is_ok_and(|t| t.is_file()) {
            let _ = fs::remove_file(entry.path());
        }
    }
}

/// On SIGINT, SIGTERM or SIGHUP: remove this process's partial files and exit with
/// 128 + the signal (130, 143, 129). Call once, early in `main`.
#[cfg(unix)]
pub fn clean_up_on_signals() -> std::io::Result<()> {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let mut signals = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP])?;
    std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(signal) = signals.forever().next() {
                // Held until the process ends, so no partial file appears after the sweep.
                let registry = partials();
                for p in registry.iter() {
                    let _ = fs::remove_file(p);
                }
                std::process::exit(128 + signal);
            }
        })?;
    Ok(())
}

/// Write `path` through `fill`; on any error the destination is left untouched.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> anyhow::Result<()>,
) -> anyhow::Result<()> {
    (|| -> anyhow::Result<()> {
        let (pending, file) = PendingFile::create(path)?;
        // Written in place, the outer context already names the file.
        let step = |r: anyhow::Result<()>| match pending.temporary() {
            Some(tmp) => r.with_context(|| format!("writing temporary file {}", tmp.display())),
            None => r,
        };
        let mut w = BufWriter::new(file);
        step(fill(&mut w))?;
        let file = match w.into_inner() {
            Ok(file) => file,
            Err(e) => return step(Err(e.into_error().into())),
        };
        pending.commit(file)
    })()
    .with_context(|| format!("writing {}", path.display()))
}

/// Write bytes to `path` atomically.
pub fn write_bytes(path: &Path, bytes: &[u8]) -> anyhow::Result<()> {
    write_atomically(path, |w| w.write_all(bytes).map_err(Into::into))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ilirl-atomic-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn writes_replace_and_leave_no_partial_file() {
        let dir = scratch("replace");
        let out = dir.join("a.json");
        write_bytes(&out, b"one").unwrap();
        write_bytes(&out, b"two").unwrap();
        assert_eq!(fs::read(&out).unwrap(), b"two");
        let names: Vec<_> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");
        assert!(partials().iter().all(|p| !p.starts_with(&dir)));
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_failed_fill_leaves_the_destination_and_no_partial_file() {
        let dir = scratch("fail");
        let out = dir.join("a.json");
        write_bytes(&out, b"old").unwrap();
        let err = write_atomically(&out, |_| anyhow::bail!("no")).unwrap_err();
        assert!(format!("{err:#}").contains("a.json"), "{err:#}");
        assert_eq!(fs::read(&out).unwrap(), b"old");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(unix)]
    #[test]
    fn stale_partials_of_dead_processes_are_removed_live_ones_kept() {
        let dir = scratch("stale");
        let out = dir.join("p.rrd");
        // PIDs above the kernel's limit (at most 2^22) never run.
        let dead = dir.join(".p.rrd.partial-999999999");
        // Another process that runs while this test does: the one that started it.
        let parent = std::os::unix::process::parent_id();
        assert_ne!(parent, std::process::id());
        let live = dir.join(format!(".p.rrd.partial-{parent}"));
        let other = dir.join(".q.rrd.partial-999999999");
        for p in [&dead, &live, &other] {
            fs::write(p, b"x").unwrap();
        }
        write_bytes(&out, b"new").unwrap();
        if Path::new("/proc/self").exists() {
            assert!(!dead.exists(), "the dead process's partial file is removed");
        }
        assert_eq!(
            fs::read(&live).unwrap(),
            b"x",
            "a running process's partial file is kept"
        );
        assert!(
            other.exists(),
            "another output's partial file is not ours to remove"
        );
        fs::remove_dir_all(&dir).unwrap();
    }

    #[cfg(target_os = "linux")]
    #[test]
    fn devices_are_written_in_place_and_a_full_one_names_itself() {
        let err = write_bytes(Path::new("/dev/full"), b"{}").unwrap_err();
        let msg = format!("{err:#}");
        assert!(
            msg.contains("/dev/full") && msg.contains("No space left"),
            "{msg}"
        );
        assert!(Path::new("/dev/full").exists());
        assert!(!Path::new(&format!("/dev/.full.partial-{}", std::process::id())).exists());
        write_bytes(Path::new("/dev/null"), b"{}").unwrap();
    }
}
