//! The output folder is blocksim's own: it is written under a unique staging name beside the
//! target and put in place whole on success, so a reader never sees half old and half new, and
//! blocksim never deletes or overwrites what it did not write.
//!
//! Before anything is touched, [`OutDir::begin`] refuses a target that
//! - is `/`, the home folder, the current folder or one above it, or an existing file or link;
//! - holds the diagram or any file the run reads;
//! - is a non-empty folder without blocksim's [`MARKER`] (unless `force`);
//! - has a read-only folder inside (it could be only partly removed);
//! - is in use by another blocksim (a lock file beside it, holding the owner's process id).
//!
//! The staging folder and the lock are removed on every exit path that does not commit
//! (errors, a second Ctrl-C, a panic unwinding through the [`OutDir`]).

use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// The file that marks a folder as written by blocksim (it holds the run's identity).
pub const MARKER: &str = ".blocksim-output";

/// What may be replaced, and what must never be.
#[derive(Debug, Clone, Copy, Default)]
pub struct Policy<'a> {
    /// Replace a non-empty folder that blocksim did not write (`--force`).
    pub force: bool,
    /// The files the run reads (canonical): a folder holding one is never replaced.
    pub reads: &'a [PathBuf],
}

/// An output folder being written; see the module docs.
#[derive(Debug)]
pub struct OutDir {
    target: PathBuf,
    staging: PathBuf,
    lock: PathBuf,
    committed: bool,
}

/// A counter that makes sibling names unique within the process.
static SERIAL: AtomicU64 = AtomicU64::new(0);

fn unique_sibling(parent: &Path, name: &str, what: &str) -> PathBuf {
    let n = SERIAL.fetch_add(1, Ordering::Relaxed);
    let nanos = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.subsec_nanos());
    parent.join(format!(
        ".{name}.{what}-{}-{n}-{nanos:x}",
        std::process::id()
    ))
}

impl OutDir {
    /// Checks `target` against `policy`, takes its lock and creates the staging folder with
    /// the marker holding `identity` (one line of JSON naming the run).
    pub fn begin(target: &Path, policy: &Policy, identity: &str) -> Result<Self, String> {
        let shown = target.display();
        let link = std::fs::symlink_metadata(target).is_ok_and(|m| m.file_type().is_symlink());
        if link {
            return Err(format!(
                "`{shown}` is a symbolic link; give the folder it points to, or a new folder"
            ));
        }
        // an existing target by its real name, so that `.` and `..` are seen for what they are
        let real = std::fs::canonicalize(target).unwrap_or_else(|_| target.to_path_buf());
        let target = real.as_path();
        let name = match target.file_name() {
            Some(n) if !target.as_os_str().is_empty() => n.to_string_lossy().into_owned(),
            _ => {
                return Err(format!(
                    "`{shown}` cannot be an output folder (it names no folder of its own); give a new folder such as `out/run1`"
                ));
            }
        };
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent)
            .map_err(|e| format!("cannot create `{}`: {e}", parent.display()))?;
        let parent = std::fs::canonicalize(&parent)
            .map_err(|e| format!("cannot find `{}`: {e}", parent.display()))?;
        let full = parent.join(&name);
        refuse_special(&full, &shown.to_string())?;
        if let Some(read) = policy.reads.iter().find(|r| r.starts_with(&full)) {
            return Err(format!(
                "`{shown}` holds `{}`, which this run reads; blocksim replaces its output folder whole, so choose a folder of its own (e.g. `{shown}/results`)",
                read.display()
            ));
        }
        match std::fs::symlink_metadata(&full) {
            Ok(meta) if !meta.is_dir() => {
                return Err(format!(
                    "`{shown}` is an existing file, not a folder; give a new folder for the results"
                ));
            }
            Ok(_) => check_replaceable(&full, &shown.to_string(), policy.force)?,
            Err(_) => {}
        }
        let lock = take_lock(&parent, &name, &shown.to_string())?;
        let mut dir = OutDir {
            target: full,
            staging: PathBuf::new(),
            lock,
            committed: false,
        };
        let staging = unique_sibling(&parent, &name, "staging");
        std::fs::create_dir(&staging)
            .map_err(|e| format!("cannot create `{}`: {e}", staging.display()))?;
        dir.staging = staging;
        std::fs::write(dir.staging.join(MARKER), format!("{identity}\n"))
            .map_err(|e| format!("cannot write in `{}`: {e}", dir.staging.display()))?;
        Ok(dir)
    }

    /// The folder being written (files placed here appear in the target on commit).
    pub fn staging(&self) -> &Path {
        &self.staging
    }

    /// The folder the files will be in once committed.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Puts the written folder in place of the old one (which is then removed). On failure the
    /// old folder is left as it was.
    pub fn commit(mut self) -> std::io::Result<PathBuf> {
        if std::fs::symlink_metadata(&self.target).is_ok() {
            let parent = self.target.parent().unwrap_or(Path::new("."));
            let name = self
                .target
                .file_name()
                .unwrap_or_default()
                .to_string_lossy();
            let old = unique_sibling(parent, &name, "old");
            std::fs::rename(&self.target, &old)?;
            if let Err(e) = std::fs::rename(&self.staging, &self.target) {
                let _ = std::fs::rename(&old, &self.target);
                return Err(e);
            }
            self.committed = true;
            if let Err(e) = std::fs::remove_dir_all(&old) {
                eprintln!(
                    "warning: the new results are in `{}`, but the previous ones could not be removed from `{}`: {e}",
                    self.target.display(),
                    old.display()
                );
            }
        } else {
            std::fs::rename(&self.staging, &self.target)?;
            self.committed = true;
        }
        Ok(self.target.clone())
    }
}

impl Drop for OutDir {
    fn drop(&mut self) {
        if !self.committed && !self.staging.as_os_str().is_empty() {
            let _ = std::fs::remove_dir_all(&self.staging);
        }
        let _ = std::fs::remove_file(&self.lock);
    }
}

/// Refuses `/`, the home folder and the current folder or any folder above it.
fn refuse_special(full: &Path, shown: &str) -> Result<(), String> {
    let canonical = std::fs::canonicalize(full).unwrap_or_else(|_| full.to_path_buf());
    if canonical.parent().is_none() {
        return Err(format!(
            "`{shown}` is the root folder; give a new folder for the results"
        ));
    }
    let home = std::env::var_os("HOME").and_then(|h| std::fs::canonicalize(h).ok());
    if home.as_deref() == Some(canonical.as_path()) {
        return Err(format!(
            "`{shown}` is the home folder; give a new folder for the results"
        ));
    }
    if let Ok(cwd) = std::env::current_dir().and_then(std::fs::canonicalize)
        && cwd.starts_with(&canonical)
    {
        return Err(format!(
            "`{shown}` is the current folder or holds it; give a new folder for the results (e.g. `out/run1`)"
        ));
    }
    Ok(())
}

/// A folder may be replaced when blocksim wrote it (or `force`), and nothing in it is a
/// read-only folder (which would stop its removal half-way).
fn check_replaceable(full: &Path, shown: &str, force: bool) -> Result<(), String> {
    let mut entries = std::fs::read_dir(full).map_err(|e| format!("cannot read `{shown}`: {e}"))?;
    let empty = entries.next().is_none();
    if empty {
        return Ok(());
    }
    if !force && !full.join(MARKER).is_file() {
        return Err(format!(
            "`{shown}` is not empty and was not written by blocksim (it has no `{MARKER}`); blocksim replaces its output folder whole, so choose a new folder, or pass --force to replace this one and everything in it"
        ));
    }
    let mut stack = vec![full.to_path_buf()];
    while let Some(dir) = stack.pop() {
        let meta = std::fs::symlink_metadata(&dir)
            .map_err(|e| format!("cannot read `{}`: {e}", dir.display()))?;
        if meta.permissions().readonly() {
            return Err(format!(
                "`{}` is read-only, so `{shown}` could be removed only in part; make it writable or choose another folder",
                dir.display()
            ));
        }
        for entry in
            std::fs::read_dir(&dir).map_err(|e| format!("cannot read `{}`: {e}", dir.display()))?
        {
            let entry = entry.map_err(|e| format!("cannot read `{}`: {e}", dir.display()))?;
            if entry.file_type().is_ok_and(|t| t.is_dir()) {
                stack.push(entry.path());
            }
        }
    }
    Ok(())
}

/// Takes the lock beside the target: a file created exclusively, holding this process's id. A
/// lock left by a process that no longer runs is taken over.
fn take_lock(parent: &Path, name: &str, shown: &str) -> Result<PathBuf, String> {
    let lock = parent.join(format!(".{name}.blocksim-lock"));
    for _ in 0..2 {
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&lock)
        {
            Ok(mut f) => {
                let _ = writeln!(f, "{}", std::process::id());
                return Ok(lock);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
                let owner = std::fs::read_to_string(&lock)
                    .ok()
                    .and_then(|t| t.trim().parse::<u32>().ok());
                match owner {
                    Some(pid) if Path::new(&format!("/proc/{pid}")).exists() => {
                        return Err(format!(
                            "`{shown}` is in use by another blocksim run (process {pid}); wait for it to finish or choose another folder"
                        ));
                    }
                    // a lock being written this instant has no id yet: treat it as held
                    None if lock_is_fresh(&lock) => {
                        return Err(format!(
                            "`{shown}` is in use by another blocksim run; wait for it to finish or choose another folder"
                        ));
                    }
                    _ => {
                        let _ = std::fs::remove_file(&lock);
                    }
                }
            }
            Err(e) => return Err(format!("cannot lock `{shown}` ({}): {e}", lock.display())),
        }
    }
    Err(format!(
        "`{shown}` is in use by another blocksim run; wait for it to finish or choose another folder"
    ))
}

fn lock_is_fresh(lock: &Path) -> bool {
    std::fs::metadata(lock)
        .and_then(|m| m.modified())
        .ok()
        .and_then(|t| t.elapsed().ok())
        .is_some_and(|age| age.as_secs() < 10)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn begin(target: &Path, force: bool) -> Result<OutDir, String> {
        OutDir::begin(target, &Policy { force, reads: &[] }, "{}")
    }

    #[test]
    fn a_folder_blocksim_did_not_write_is_refused_unless_forced() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("mine");
        std::fs::create_dir(&target).unwrap();
        std::fs::write(target.join("thesis.tex"), "precious").unwrap();
        let e = begin(&target, false).unwrap_err();
        assert!(
            e.contains("not written by blocksim") && e.contains("--force"),
            "{e}"
        );
        assert_eq!(
            std::fs::read_to_string(target.join("thesis.tex")).unwrap(),
            "precious"
        );
        let out = begin(&target, true).unwrap();
        std::fs::write(out.staging().join("a.txt"), "new").unwrap();
        out.commit().unwrap();
        assert!(!target.join("thesis.tex").exists() && target.join(MARKER).is_file());
        // now it is blocksim's own: replaced without --force
        let out = begin(&target, false).unwrap();
        out.commit().unwrap();
        assert!(!target.join("a.txt").exists());
        let names: Vec<_> = std::fs::read_dir(tmp.path()).unwrap().collect();
        assert_eq!(
            names.len(),
            1,
            "no staging, old folder or lock is left behind"
        );
    }

    #[test]
    fn a_folder_holding_a_file_the_run_reads_is_refused_even_forced() {
        let tmp = tempfile::tempdir().unwrap();
        let diagram = tmp.path().join("proj/diagrams/msd.yaml");
        std::fs::create_dir_all(diagram.parent().unwrap()).unwrap();
        std::fs::write(&diagram, "x").unwrap();
        let reads = [std::fs::canonicalize(&diagram).unwrap()];
        let policy = Policy {
            force: true,
            reads: &reads,
        };
        let e = OutDir::begin(&tmp.path().join("proj"), &policy, "{}").unwrap_err();
        assert!(e.contains("which this run reads"), "{e}");
        assert!(diagram.exists());
    }

    #[test]
    fn files_links_root_and_home_are_refused() {
        let tmp = tempfile::tempdir().unwrap();
        let file = tmp.path().join("f");
        std::fs::write(&file, "x").unwrap();
        assert!(begin(&file, true).unwrap_err().contains("existing file"));
        std::os::unix::fs::symlink(tmp.path(), tmp.path().join("link")).unwrap();
        assert!(
            begin(&tmp.path().join("link"), true)
                .unwrap_err()
                .contains("symbolic link")
        );
        assert!(begin(Path::new("/"), true).is_err());
        if let Some(home) = std::env::var_os("HOME") {
            assert!(begin(Path::new(&home), true).is_err());
        }
        assert!(begin(Path::new("."), true).is_err());
        assert!(begin(Path::new(".."), true).is_err());
    }

    #[test]
    fn an_uncommitted_folder_leaves_nothing_behind_and_the_old_one_untouched() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("out");
        begin(&target, false).unwrap().commit().unwrap();
        std::fs::write(target.join("keep"), "old").unwrap();
        {
            let out = begin(&target, false).unwrap();
            std::fs::write(out.staging().join("new"), "x").unwrap();
        }
        assert_eq!(std::fs::read_to_string(target.join("keep")).unwrap(), "old");
        assert_eq!(std::fs::read_dir(tmp.path()).unwrap().count(), 1);
    }

    #[test]
    fn a_second_writer_is_told_the_folder_is_in_use() {
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("out");
        let first = begin(&target, false).unwrap();
        let e = begin(&target, false).unwrap_err();
        assert!(e.contains("in use"), "{e}");
        first.commit().unwrap();
        begin(&target, false).unwrap().commit().unwrap();
    }

    #[test]
    fn a_read_only_folder_inside_is_refused_before_anything_is_removed() {
        use std::os::unix::fs::PermissionsExt;
        let tmp = tempfile::tempdir().unwrap();
        let target = tmp.path().join("out");
        begin(&target, false).unwrap().commit().unwrap();
        let sub = target.join("sub");
        std::fs::create_dir(&sub).unwrap();
        std::fs::write(target.join("a"), "x").unwrap();
        std::fs::set_permissions(&sub, std::fs::Permissions::from_mode(0o555)).unwrap();
        let e = begin(&target, false).unwrap_err();
        std::fs::set_permissions(&sub, std::fs::Permissions::from_mode(0o755)).unwrap();
        assert!(e.contains("read-only"), "{e}");
        assert!(target.join("a").exists());
    }
}
