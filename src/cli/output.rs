//! Output paths checked before any work starts: the directory exists and takes files, the
//! extension names the format written, and an existing file is replaced only with `--force`.
//! A run that would fail to save its result fails in its first millisecond instead.

use std::path::Path;

use clap::Args;

use super::Failure;

/// `--force`: the permission to replace output files that already exist.
#[derive(Args, Clone, Copy, Debug)]
pub(crate) struct Overwrite {
    /// Replace output files that already exist (without it they are left alone).
    #[arg(long)]
    pub(crate) force: bool,
}

/// Checks that `path`, given to `flag`, can be written: its extension is one of `extensions`
/// (without the dot, lowercase), its directory exists and takes files, and it does not exist
/// yet unless `force` is on.
pub(crate) fn check_file(
    flag: &str,
    path: &Path,
    extensions: &[&str],
    force: Overwrite,
) -> Result<(), Failure> {
    let bad = |why: String| Failure::Usage(format!("{flag} {}: {why}", path.display()));
    let extension = path.extension().map(|e| e.to_string_lossy().to_lowercase());
    if !extension.is_some_and(|e| extensions.contains(&e.as_str())) {
        let names: Vec<String> = extensions.iter().map(|e| format!(".{e}")).collect();
        return Err(bad(format!("expected a {} file", names.join(" or "))));
    }
    check_directory(flag, path, parent(path))?;
    check_absent(flag, path, force)
}

/// [`check_file`] for an MCAP recording, which is written as `FILE.partial` first: a
/// `.partial` left by a killed run is recoverable data and is not replaced without `force`
/// either.
pub(crate) fn check_recording(flag: &str, path: &Path, force: Overwrite) -> Result<(), Failure> {
    check_file(flag, path, &["mcap"], force)?;
    check_absent(flag, &scaffolding::recording::partial_path(path), force)
}

/// Checks that `dir`, given to `flag`, can receive `files`: it is a writable directory or can
/// be created with its missing parents in its nearest existing ancestor (as cleanrl's and
/// TensorBoard's run directories are), and none of `files` exists in it unless `force` is on.
pub(crate) fn check_dir(
    flag: &str,
    dir: &Path,
    files: &[&str],
    force: Overwrite,
) -> Result<(), Failure> {
    if dir.is_dir() {
        check_directory(flag, dir, dir)?;
        for file in files {
            check_absent(flag, &dir.join(file), force)?;
        }
        Ok(())
    } else if dir.exists() {
        Err(Failure::Usage(format!(
            "{flag} {}: not a directory",
            dir.display()
        )))
    } else {
        // A relative path's last ancestor is "", which does not exist: the working directory.
        let ancestor = dir.ancestors().skip(1).find(|a| a.exists());
        let ancestor = ancestor.unwrap_or(Path::new("."));
        check_directory(flag, dir, ancestor)
    }
}

/// The directory `path` is in (`.` for a bare name).
fn parent(path: &Path) -> &Path {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    }
}

/// `dir` exists and a file can be created in it (tried with an unnamed temporary file, which
/// asks the file system itself rather than guessing from permission bits).
fn check_directory(flag: &str, path: &Path, dir: &Path) -> Result<(), Failure> {
    let bad = |why: String| Failure::Usage(format!("{flag} {}: {why}", path.display()));
    if dir.exists() && !dir.is_dir() {
        return Err(bad(format!("{} is not a directory", dir.display())));
    }
    if !dir.is_dir() {
        return Err(bad(format!(
            "the directory {} does not exist",
            dir.display()
        )));
    }
    tempfile::tempfile_in(dir)
        .map(drop)
        .map_err(|e| bad(format!("cannot write in {}: {e}", dir.display())))
}

fn check_absent(flag: &str, path: &Path, force: Overwrite) -> Result<(), Failure> {
    if path.is_dir() {
        return Err(Failure::Usage(format!(
            "{flag} {}: is a directory",
            path.display()
        )));
    }
    if path.exists() && !force.force {
        return Err(Failure::Usage(format!(
            "{flag} {}: exists (--force replaces it)",
            path.display()
        )));
    }
    Ok(())
}
