//! Output directories that appear whole or not at all.

use anyhow::{Context, Result};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// Prints a one-line summary of finished work on stderr when it is a terminal; scripts and
/// pipelines (stderr redirected) see only errors.
pub fn status(line: std::fmt::Arguments) {
    if std::io::stderr().is_terminal() {
        eprintln!("{line}");
    }
}

/// A progress bar of `len` steps on stderr when it is a terminal (hidden otherwise).
pub fn progress(len: u64, what: &str) -> indicatif::ProgressBar {
    if !std::io::stderr().is_terminal() {
        return indicatif::ProgressBar::hidden();
    }
    let bar = indicatif::ProgressBar::new(len);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{prefix} [{bar:40}] {pos}/{len} {elapsed_precise} (eta {eta})",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar.set_prefix(what.to_string());
    bar.enable_steady_tick(std::time::Duration::from_millis(200));
    bar
}

/// A staging folder beside the output folder: files are written there, then moved into the
/// output folder by [`Staged::commit`]. Dropped without a commit, it removes itself.
pub struct Staged {
    target: PathBuf,
    staging: PathBuf,
    committed: bool,
}

impl Staged {
    /// Prepares to write into `target`.
    pub fn new(target: &Path) -> Result<Self> {
        let name = target
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).with_context(|| {
            format!(
                "{}: cannot create the output's parent folder",
                parent.display()
            )
        })?;
        let staging = parent.join(format!(".{name}.partial-{}", std::process::id()));
        if staging.exists() {
            std::fs::remove_dir_all(&staging).ok();
        }
        std::fs::create_dir_all(&staging)
            .with_context(|| format!("{}: cannot create a staging folder", staging.display()))?;
        Ok(Self {
            target: target.to_path_buf(),
            staging,
            committed: false,
        })
    }

    /// Where to write.
    pub fn path(&self) -> &Path {
        &self.staging
    }

    /// Moves everything written into the output folder, replacing entries of the same name.
    pub fn commit(mut self) -> Result<()> {
        let ctx = |p: &Path| format!("{}: cannot move output into place", p.display());
        std::fs::create_dir_all(&self.target).with_context(|| ctx(&self.target))?;
        for entry in std::fs::read_dir(&self.staging).with_context(|| ctx(&self.staging))? {
            let entry = entry.with_context(|| ctx(&self.staging))?;
            let to = self.target.join(entry.file_name());
            if to.is_dir() {
                std::fs::remove_dir_all(&to).with_context(|| ctx(&to))?;
            } else if to.exists() {
                std::fs::remove_file(&to).with_context(|| ctx(&to))?;
            }
            std::fs::rename(entry.path(), &to).with_context(|| ctx(&to))?;
        }
        std::fs::remove_dir_all(&self.staging).ok();
        self.committed = true;
        Ok(())
    }
}

impl Drop for Staged {
    fn drop(&mut self) {
        if !self.committed {
            std::fs::remove_dir_all(&self.staging).ok();
        }
    }
}

/// An error for valid input that gave no result (exit status 1).
#[derive(Debug)]
pub struct NoResult(pub String);

impl std::fmt::Display for NoResult {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for NoResult {}

/// The run was stopped by Ctrl-C (exit status 130).
#[derive(Debug)]
pub struct Cancelled;

impl std::fmt::Display for Cancelled {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("interrupted: nothing was written")
    }
}

impl std::error::Error for Cancelled {}

/// The flag that Ctrl-C sets (the handler is installed on first use): the pipeline's stages
/// stop at their next step, and the staged output is removed.
pub fn cancel_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    use std::sync::atomic::AtomicBool;
    use std::sync::{Arc, OnceLock};
    static FLAG: OnceLock<Arc<AtomicBool>> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let set = Arc::clone(&flag);
        // without a handler (e.g. one is installed already) Ctrl-C ends the process at once,
        // and the staging folder is left behind, hidden beside the output
        let _ = ctrlc::set_handler(move || set.store(true, std::sync::atomic::Ordering::SeqCst));
        flag
    })
    .clone()
}
