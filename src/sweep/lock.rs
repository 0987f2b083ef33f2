//! One process at a time on a sweep's runs: a lock file per shard in the
//! sweep's folder, holding the process id. Two `scoop sweep` processes on the
//! same runs would run them twice at once and write the same files; a shard
//! left running by a killed `--jobs` parent is found this way, by its
//! replacement, instead of overlapping it.

use super::spec::Shard;
use crate::error::ScoopError;
use std::path::{Path, PathBuf};

/// The lock file of a shard (or of the whole sweep) in `out`.
pub fn lock_path(out: &Path, shard: Option<Shard>) -> PathBuf {
    match shard {
        Some(s) => out.join(format!(".lock.shard_{}_of_{}", s.index, s.count)),
        None => out.join(".lock.all"),
    }
}

/// Whether a process with this id is running (Linux: it has a /proc entry;
/// elsewhere a lock is taken as stale, so it never blocks for good).
fn alive(pid: u32) -> bool {
    pid != std::process::id() && Path::new("/proc").join(pid.to_string()).exists()
}

/// A running process whose lock in `out` overlaps `shard`'s runs: the same
/// shard, or another split of the sweep (the whole of it, or shards of
/// another count, which share runs with this one); with its lock file.
pub fn holder(out: &Path, shard: Option<Shard>) -> Option<(u32, PathBuf)> {
    let own = lock_path(out, shard);
    let own_name = own.file_name()?.to_string_lossy().to_string();
    let same_split = |name: &str| match shard {
        Some(s) => name.ends_with(&format!("_of_{}", s.count)) && name.starts_with(".lock.shard_"),
        None => false,
    };
    for entry in std::fs::read_dir(out).ok()?.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if !name.starts_with(".lock.") || (name != own_name && same_split(&name)) {
            continue;
        }
        let Ok(text) = std::fs::read_to_string(entry.path()) else {
            continue;
        };
        if let Ok(pid) = text.trim().parse::<u32>()
            && alive(pid)
        {
            return Some((pid, entry.path()));
        }
    }
    None
}

/// Held while a process runs a shard's runs; removed when dropped.
#[derive(Debug)]
pub struct ShardLock {
    path: PathBuf,
}

impl ShardLock {
    /// Takes the shard's lock, or says which process holds it. A lock left
    /// by a process that has ended is taken over.
    pub fn acquire(out: &Path, shard: Option<Shard>) -> Result<Self, ScoopError> {
        let path = lock_path(out, shard);
        if let Some((pid, lock)) = holder(out, shard) {
            return Err(ScoopError::Invalid(format!(
                "runs of this sweep are already running into '{}' (process {pid}, lock {}): wait for \
                 it to end or stop it (kill {pid}), then run this again; finished runs are kept",
                out.display(),
                lock.display()
            )));
        }
        // create_new: of two processes starting at once, one gets the lock
        // (a stale file, whose process has ended, is removed first)
        let _ = std::fs::remove_file(&path);
        let io = |source| ScoopError::Io {
            path: path.display().to_string(),
            source,
        };
        let mut file = match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&path)
        {
            Ok(f) => f,
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                return Err(ScoopError::Invalid(format!(
                    "another process took the lock {} just now: is a second `scoop sweep` starting on \
                     '{}'? Run one at a time",
                    path.display(),
                    out.display()
                )));
            }
            Err(e) => return Err(io(e)),
        };
        use std::io::Write;
        writeln!(file, "{}", std::process::id()).map_err(io)?;
        Ok(Self { path })
    }
}

impl Drop for ShardLock {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn shard(i: usize, n: usize) -> Option<Shard> {
        Some(Shard::new(i, n).unwrap())
    }

    #[test]
    fn a_running_holder_blocks_its_shard_and_other_splits_not_its_sibling() {
        let out = std::env::temp_dir().join(format!("scoop_lock_test_{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        std::fs::create_dir_all(&out).unwrap();
        // process 1 (init) is always running; 4_000_000_000 never is (above pid_max)
        std::fs::write(lock_path(&out, shard(1, 2)), "1\n").unwrap();
        let err = ShardLock::acquire(&out, shard(1, 2))
            .unwrap_err()
            .to_string();
        assert!(err.contains("process 1") && err.contains("kill 1"), "{err}");
        // the whole sweep and another split share runs with shard 1/2
        assert!(ShardLock::acquire(&out, None).is_err());
        assert!(ShardLock::acquire(&out, shard(2, 3)).is_err());
        // its sibling does not
        let sibling = ShardLock::acquire(&out, shard(2, 2)).unwrap();
        assert_eq!(
            std::fs::read_to_string(lock_path(&out, shard(2, 2)))
                .unwrap()
                .trim(),
            std::process::id().to_string()
        );
        drop(sibling);
        assert!(
            !lock_path(&out, shard(2, 2)).exists(),
            "dropped, the lock is gone"
        );
        // a lock whose process has ended is taken over
        std::fs::write(lock_path(&out, shard(1, 2)), "4000000000\n").unwrap();
        let taken = ShardLock::acquire(&out, shard(1, 2)).unwrap();
        drop(taken);
        let _ = std::fs::remove_dir_all(&out);
    }
}
