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

/// An exclusive claim on an output file while one process writes it: `F.lock` beside it holds
/// the owner's process id. A second writer is refused; a lock whose process is gone (a sweep
/// killed with `kill -9`) is taken over. The lock file is removed when the claim is dropped.
#[derive(Debug)]
pub struct OutputLock {
    path: std::path::PathBuf,
}

impl OutputLock {
    pub fn acquire(target: &Path) -> Result<Self, String> {
        let mut name = target.as_os_str().to_owned();
        name.push(".lock");
        let path = std::path::PathBuf::from(name);
        for _ in 0..2 {
            match std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(&path)
            {
                Ok(mut f) => {
                    f.write_all(std::process::id().to_string().as_bytes())
                        .map_err(|e| format!("writing {}: {e}", path.display()))?;
                    return Ok(Self { path });
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                    let owner = std::fs::read_to_string(&path).unwrap_or_default();
                    let pid: Option<u32> = owner.trim().parse().ok();
                    if pid.is_some_and(process_alive) {
                        return Err(format!(
                            "{} is being written by another process (pid {}, lock {}); wait for it or choose another --out",
                            target.display(),
                            owner.trim(),
                            path.display()
                        ));
                    }
                    eprintln!(
                        "note: taking over {} left by process {} that no longer runs",
                        path.display(),
                        if owner.trim().is_empty() {
                            "?"
                        } else {
                            owner.trim()
                        }
                    );
                    let _ = std::fs::remove_file(&path);
                }
                Err(e) => return Err(format!("creating {}: {e}", path.display())),
            }
        }
        Err(format!("could not claim {}", path.display()))
    }
}

impl Drop for OutputLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

/// Whether a process with this id runs. Where /proc is absent, a lock is assumed live: the
/// message names the file to remove by hand.
fn process_alive(pid: u32) -> bool {
    if pid == std::process::id() {
        return true;
    }
    let proc = Path::new("/proc");
    !proc.is_dir() || proc.join(pid.to_string()).exists()
}
