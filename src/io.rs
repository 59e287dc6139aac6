//! Small file helpers.

use std::io::Write;
use std::path::Path;

/// Writes `bytes` to `path` atomically: a sibling temporary file is written, flushed to disk,
/// then renamed over the target, so readers see the old or the new file, never half of one.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    if let Some(dir) = path.parent() {
        if !dir.as_os_str().is_empty() {
            std::fs::create_dir_all(dir)?;
        }
    }
    let mut tmp = path.as_os_str().to_owned();
    tmp.push(".tmp");
    let tmp = std::path::PathBuf::from(tmp);
    {
        let mut f = std::fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
    }
    std::fs::rename(&tmp, path)
}

/// Makes sure `path` can be written as a file before any work starts: its folder is created,
/// and a path that is a directory is refused with a message naming the flag.
pub fn prepare_output(flag: &str, path: &Path) -> Result<(), String> {
    if path.is_dir() {
        return Err(format!(
            "{flag} {}: is a directory; give a file path, e.g. {}",
            path.display(),
            path.join("out.json").display()
        ));
    }
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| {
            format!(
                "{flag} {}: cannot create {}: {e}",
                path.display(),
                dir.display()
            )
        })?;
    }
    Ok(())
}

/// Makes sure `dir` can take output files before any work starts: it is created, and a path that
/// is a file, or a folder that cannot be created or written, is refused with a message naming
/// the flag.
pub fn prepare_output_dir(flag: &str, dir: &Path) -> Result<(), String> {
    if dir.exists() && !dir.is_dir() {
        return Err(format!(
            "{flag} {}: is not a folder; give a folder for the frames",
            dir.display()
        ));
    }
    std::fs::create_dir_all(dir)
        .map_err(|e| format!("{flag} {}: cannot create the folder: {e}", dir.display()))?;
    let probe = dir.join(".atoms-bench-write-probe");
    std::fs::write(&probe, b"")
        .and_then(|()| std::fs::remove_file(&probe))
        .map_err(|e| format!("{flag} {}: cannot write in the folder: {e}", dir.display()))
}

/// An exclusive claim on an output file while one process writes it: an advisory lock
/// (`flock`) on `F.lock` beside it, which also holds the owner's process id for messages. A
/// second writer is refused; the kernel releases the lock when its process ends, however it
/// ends (`kill -9` included), so a stale lock file never blocks. The file is left in place:
/// removing it would let a third process lock a new file while a second still holds the old.
#[derive(Debug)]
pub struct OutputLock {
    _file: std::fs::File,
}

impl OutputLock {
    pub fn acquire(target: &Path) -> Result<Self, String> {
        let mut name = target.as_os_str().to_owned();
        name.push(".lock");
        let path = std::path::PathBuf::from(name);
        let mut file = std::fs::OpenOptions::new()
            .read(true)
            .write(true)
            .create(true)
            .truncate(false)
            .open(&path)
            .map_err(|e| format!("creating {}: {e}", path.display()))?;
        match file.try_lock() {
            Ok(()) => {}
            Err(std::fs::TryLockError::WouldBlock) => {
                let owner = std::fs::read_to_string(&path).unwrap_or_default();
                let owner = owner.trim();
                return Err(format!(
                    "{} is being written by another process (pid {}, lock {}); wait for it or choose another --out",
                    target.display(),
                    if owner.is_empty() { "?" } else { owner },
                    path.display()
                ));
            }
            Err(std::fs::TryLockError::Error(e)) => {
                return Err(format!("locking {}: {e}", path.display()))
            }
        }
        file.set_len(0)
            .and_then(|_| file.write_all(std::process::id().to_string().as_bytes()))
            .map_err(|e| format!("writing {}: {e}", path.display()))?;
        Ok(Self { _file: file })
    }
}
