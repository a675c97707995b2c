//! The files a command writes, made atomic.
//!
//! Every output is checked before any work starts and staged under a unique
//! temporary name in its own directory (so the final rename never crosses a
//! file system). Only when the whole command has succeeded does
//! [`Outputs::commit`] rename each one onto its target; until then the targets
//! are untouched, and dropping an uncommitted [`Outputs`] removes what it
//! staged (and any directory it created that is still empty). Concurrent runs
//! on the same targets therefore each leave either their own complete file or
//! another run's, never a mixture; the last rename wins.
//!
//! Refused up front, before a byte is written:
//! - an output that is also an input (the same file: same device and inode, so
//!   hard links and `./x` vs `x` count too),
//! - the same target named twice,
//! - a target that exists and is not a regular file (a FIFO would block the
//!   writer forever, a device would swallow the output); it is only looked at
//!   (`stat`), never opened,
//! - a target whose directory does not exist.
//!
//! A run killed by a signal can leave a staged `.NAME.PID.N.tmp` file beside
//! its target; it never replaces the target.

use std::fs::{File, Metadata, OpenOptions};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

use anyhow::{bail, Context, Result};

/// Identity of a file: same device and inode on Unix (the canonical path
/// elsewhere), so two names of one file compare equal.
#[derive(Debug, Clone, PartialEq, Eq)]
struct FileId(#[cfg(unix)] (u64, u64), #[cfg(not(unix))] PathBuf);

impl FileId {
    fn of(path: &Path, meta: &Metadata) -> FileId {
        #[cfg(unix)]
        {
            use std::os::unix::fs::MetadataExt as _;
            let _ = path;
            FileId((meta.dev(), meta.ino()))
        }
        #[cfg(not(unix))]
        {
            let _ = meta;
            FileId(std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf()))
        }
    }
}

#[derive(Debug)]
struct Staged {
    target: PathBuf,
    temp: PathBuf,
}

/// The outputs of one command: checked against its inputs, staged, and
/// renamed into place by [`Outputs::commit`]; see the module documentation.
#[derive(Debug, Default)]
pub struct Outputs {
    inputs: Vec<(String, FileId)>,
    /// Targets checked so far, by their directory's identity and file name.
    targets: Vec<(FileId, std::ffi::OsString, PathBuf)>,
    staged: Vec<Staged>,
    created_dirs: Vec<PathBuf>,
    committed: bool,
}

/// Distinguishes temporary names of one process (the process id tells processes apart).
static SEQ: AtomicU64 = AtomicU64::new(0);

impl Outputs {
    /// No inputs, nothing staged.
    pub fn new() -> Self {
        Self::default()
    }

    /// Records an input file, which no output may be. `what` names it in the
    /// error (`--cloud`, `the scene's urdf`). A missing input is skipped: its
    /// reader reports it.
    pub fn input(&mut self, what: &str, path: &Path) {
        if let Ok(meta) = std::fs::metadata(path) {
            let id = FileId::of(path, &meta);
            if !self.inputs.iter().any(|(_, i)| *i == id) {
                self.inputs.push((what.to_string(), id));
            }
        }
    }

    /// Checks `target` as an output without writing anything: its directory
    /// exists, it is not named twice, and if it exists it is a regular file
    /// that is none of the inputs.
    ///
    /// # Errors
    /// Naming the path and why it is refused.
    pub fn check(&mut self, target: &Path) -> Result<()> {
        let (dir_id, name) = self.check_file(target)?;
        if let Some((_, _, first)) = self
            .targets
            .iter()
            .find(|(d, n, _)| *d == dir_id && *n == name)
        {
            if first.as_os_str() != target.as_os_str() {
                bail!(
                    "{} and {} are the same output file",
                    target.display(),
                    first.display()
                );
            }
            bail!("{} is named as two outputs", target.display());
        }
        self.targets.push((dir_id, name, target.to_path_buf()));
        Ok(())
    }

    /// The checks of [`Outputs::check`] but the one for twins; returns the
    /// identity of the target's directory and its file name.
    fn check_file(&self, target: &Path) -> Result<(FileId, std::ffi::OsString)> {
        let shown = target.display();
        let name = target
            .file_name()
            .with_context(|| format!("{shown}: an output must name a file"))?;
        let dir = dir_of(target);
        let dir_meta = std::fs::metadata(&dir)
            .with_context(|| format!("{shown}: the directory {} does not exist", dir.display()))?;
        if !dir_meta.is_dir() {
            bail!("{shown}: {} is not a directory", dir.display());
        }
        match std::fs::metadata(target) {
            Ok(meta) => {
                if !meta.is_file() {
                    bail!(
                        "{shown} is {}, not a regular file: refused as an output",
                        goalgrasp::io::file_kind(&meta.file_type())
                    );
                }
                let id = FileId::of(target, &meta);
                if let Some((what, _)) = self.inputs.iter().find(|(_, i)| *i == id) {
                    bail!("{shown} is also an input ({what}): refused as an output, it would overwrite it");
                }
            }
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(e).with_context(|| shown.to_string()),
        }
        Ok((FileId::of(&dir, &dir_meta), name.to_os_string()))
    }

    /// Creates `dir` (and its parents) if missing; a directory created here is
    /// removed again if the command fails and it is still empty.
    ///
    /// # Errors
    /// If it cannot be created.
    pub fn create_dir(&mut self, dir: &Path) -> Result<()> {
        // Record each missing ancestor, deepest last, to remove them deepest first.
        let mut missing = Vec::new();
        let mut d = Some(dir);
        while let Some(p) = d.filter(|p| !p.as_os_str().is_empty() && !p.exists()) {
            missing.push(p.to_path_buf());
            d = p.parent();
        }
        std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
        self.created_dirs.extend(missing.into_iter().rev());
        Ok(())
    }

    /// Checks `target` (unless [`Outputs::check`] already did) and creates a new,
    /// empty temporary file beside it; returns its path, which the caller
    /// writes. The target itself is written only by [`Outputs::commit`].
    ///
    /// # Errors
    /// As [`Outputs::check`], or if the temporary file cannot be created.
    pub fn stage(&mut self, target: &Path) -> Result<PathBuf> {
        // Checked again: inputs recorded since the first check count too.
        if self.targets.iter().any(|(_, _, t)| t == target) {
            self.check_file(target)?;
        } else {
            self.check(target)?;
        }
        let dir = dir_of(target);
        let name = target.file_name().unwrap_or_default().to_string_lossy();
        // Stay well under the usual 255-byte name limit whatever the target's name.
        let stem: String = name.chars().take(100).collect();
        loop {
            let n = SEQ.fetch_add(1, Ordering::Relaxed);
            let temp = dir.join(format!(".{stem}.{}.{n}.tmp", std::process::id()));
            match OpenOptions::new().write(true).create_new(true).open(&temp) {
                Ok(_) => {
                    self.staged.push(Staged {
                        target: target.to_path_buf(),
                        temp: temp.clone(),
                    });
                    return Ok(temp);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => {
                    return Err(e).with_context(|| {
                        format!("{}: cannot create a file beside it", target.display())
                    })
                }
            }
        }
    }

    /// Flushes every staged file to disk and renames it onto its target, in
    /// the order staged. Each rename is atomic; should one fail (rare: the
    /// directories were checked), the files renamed before it stay in place
    /// and the rest are removed.
    ///
    /// # Errors
    /// Naming the target that could not be written.
    pub fn commit(mut self) -> Result<()> {
        for s in &self.staged {
            // A target that became a FIFO or a directory since the check is still refused.
            if let Ok(meta) = std::fs::metadata(&s.target) {
                if !meta.is_file() {
                    bail!(
                        "{} is {}, not a regular file: refused as an output",
                        s.target.display(),
                        goalgrasp::io::file_kind(&meta.file_type())
                    );
                }
            }
            File::open(&s.temp)
                .and_then(|f| f.sync_all())
                .with_context(|| format!("writing {}", s.target.display()))?;
        }
        let staged = std::mem::take(&mut self.staged);
        let mut rest = staged.into_iter();
        for s in rest.by_ref() {
            if let Err(e) = std::fs::rename(&s.temp, &s.target) {
                let _ = std::fs::remove_file(&s.temp);
                self.staged = rest.collect();
                return Err(e).with_context(|| format!("writing {}", s.target.display()));
            }
        }
        self.committed = true;
        Ok(())
    }
}

impl Drop for Outputs {
    fn drop(&mut self) {
        for s in &self.staged {
            let _ = std::fs::remove_file(&s.temp);
        }
        if !self.committed {
            for d in self.created_dirs.iter().rev() {
                // Only an empty directory goes: `remove_dir` refuses the others.
                let _ = std::fs::remove_dir(d);
            }
        }
    }
}

/// The directory a target lives in (`.` for a bare file name).
fn dir_of(target: &Path) -> PathBuf {
    match target.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("goalgrasp-output-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn a_dropped_stage_leaves_nothing_and_a_commit_replaces_the_target() {
        let d = tmp("stage");
        let target = d.join("out.txt");
        std::fs::write(&target, "old").unwrap();
        {
            let mut o = Outputs::new();
            let t = o.stage(&target).unwrap();
            std::fs::write(&t, "new").unwrap();
        }
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "old");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        let mut o = Outputs::new();
        let t = o.stage(&target).unwrap();
        std::fs::write(&t, "new").unwrap();
        o.commit().unwrap();
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "new");
        assert_eq!(std::fs::read_dir(&d).unwrap().count(), 1);
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn inputs_twins_and_missing_directories_are_refused() {
        let d = tmp("refuse");
        let input = d.join("in.mcap");
        std::fs::write(&input, "x").unwrap();
        let mut o = Outputs::new();
        o.input("--cloud", &input);
        let e = o.check(&d.join("./in.mcap")).unwrap_err().to_string();
        assert!(e.contains("is also an input (--cloud)"), "{e}");
        o.check(&d.join("a.png")).unwrap();
        let e = o.check(&d.join("./a.png")).unwrap_err().to_string();
        assert!(e.contains("same output file"), "{e}");
        let e = o.check(&d.join("nodir/p.png")).unwrap_err().to_string();
        assert!(e.contains("does not exist"), "{e}");
        let e = o.check(&d).unwrap_err().to_string();
        assert!(e.contains("a directory"), "{e}");
        let _ = std::fs::remove_dir_all(&d);
    }

    #[test]
    fn a_created_directory_goes_again_on_failure() {
        let d = tmp("dirs");
        let out = d.join("a/b");
        {
            let mut o = Outputs::new();
            o.create_dir(&out).unwrap();
            o.stage(&out.join("x")).unwrap();
        }
        assert!(!d.join("a").exists());
        let _ = std::fs::remove_dir_all(&d);
    }
}
