//! Atomic file output: a file the package writes (report, table, plot, image, recording)
//! appears under its name complete or not at all, and the file it replaces stays untouched
//! until then.
//!
//! The content goes to a temporary file with a unique name in the destination's directory (a
//! rename within one file system is atomic, and concurrent writers never share a temporary
//! file), reaches the disk, and is renamed over the destination; the directory is synced too,
//! so the rename itself survives a power cut. A failed write removes its temporary file.
//! Recordings keep the fixed name `FILE.partial` while they are written, since recovery reads
//! it after a crash, and end through [`finish_partial`].

use std::ffi::OsString;
use std::fs::{self, File};
use std::io::{self, BufWriter, Write};
use std::path::Path;

/// Writes `contents` to `path` atomically.
pub fn write(path: &Path, contents: &[u8]) -> io::Result<()> {
    write_with(path, |out| out.write_all(contents))
}

/// Writes what `fill` writes into its (buffered) output to `path` atomically. On an error of
/// `fill` or of the file system, `path` is as it was and no temporary file is left.
pub fn write_with<E: From<io::Error>>(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> Result<(), E>,
) -> Result<(), E> {
    // `report.json.XXXXXX.tmp`: a file left by a killed process says what it was.
    let mut prefix = OsString::from(path.file_name().unwrap_or_default());
    prefix.push(".");
    let mut builder = tempfile::Builder::new();
    builder.prefix(&prefix).suffix(".tmp");
    // Temporary files are private (0600); the finished file gets the mode `File::create`
    // gives (0666 less the umask).
    #[cfg(unix)]
    builder.permissions(std::os::unix::fs::PermissionsExt::from_mode(0o666));
    let mut temp = builder.tempfile_in(directory(path))?;
    let mut out = BufWriter::new(&mut temp);
    fill(&mut out)?;
    out.flush()?;
    drop(out);
    temp.as_file().sync_all()?;
    temp.persist(path).map_err(|e| e.error)?;
    sync_directory(path)?;
    Ok(())
}

/// Renames `partial`, written through `file`, to `path` once its data are on the disk: the
/// end of a file that keeps a fixed temporary name while it is written. On an error,
/// `partial` stays where it is.
pub fn finish_partial(file: &File, partial: &Path, path: &Path) -> io::Result<()> {
    file.sync_all()?;
    fs::rename(partial, path)?;
    sync_directory(path)
}

/// The directory `path` is in (`.` for a bare file name).
fn directory(path: &Path) -> &Path {
    match path.parent() {
        Some(dir) if !dir.as_os_str().is_empty() => dir,
        _ => Path::new("."),
    }
}

/// Makes the renaming of `path` durable (on Unix; elsewhere a directory cannot be synced).
fn sync_directory(path: &Path) -> io::Result<()> {
    if cfg!(unix) {
        File::open(directory(path))?.sync_all()?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The names in `dir`, sorted.
    fn names(dir: &Path) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .map(|entry| entry.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }

    #[test]
    fn a_write_replaces_the_file_and_leaves_nothing_else() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("report.json");
        fs::write(&path, "old").unwrap();
        write(&path, b"new").unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "new");
        assert_eq!(names(dir.path()), ["report.json"]);
    }

    #[test]
    fn a_failed_write_leaves_the_old_file_untouched_and_no_temporary_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("report.json");
        fs::write(&path, "old").unwrap();
        let failed = write_with(&path, |out| {
            out.write_all(&[b'x'; 100_000])?;
            Err(io::Error::other("the encoder failed"))
        });
        assert_eq!(failed.unwrap_err().to_string(), "the encoder failed");
        assert_eq!(fs::read_to_string(&path).unwrap(), "old");
        assert_eq!(names(dir.path()), ["report.json"]);
    }

    #[test]
    fn a_failed_rename_leaves_no_temporary_file() {
        // A non-empty directory cannot be replaced by a file.
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("out");
        fs::create_dir(&path).unwrap();
        fs::write(path.join("kept"), "kept").unwrap();
        assert!(write(&path, b"new").is_err());
        assert_eq!(names(dir.path()), ["out"]);
        assert_eq!(names(&path), ["kept"]);
    }

    #[test]
    fn a_partial_file_is_renamed_when_finished_and_kept_when_that_fails() {
        let dir = tempfile::tempdir().unwrap();
        let (partial, path) = (
            dir.path().join("run.mcap.partial"),
            dir.path().join("run.mcap"),
        );
        let file = File::create(&partial).unwrap();
        (&file).write_all(b"data").unwrap();
        fs::create_dir(&path).unwrap();
        fs::write(path.join("kept"), "kept").unwrap();
        assert!(finish_partial(&file, &partial, &path).is_err());
        assert_eq!(fs::read_to_string(&partial).unwrap(), "data");
        fs::remove_dir_all(&path).unwrap();
        finish_partial(&file, &partial, &path).unwrap();
        assert_eq!(fs::read_to_string(&path).unwrap(), "data");
        assert_eq!(names(dir.path()), ["run.mcap"]);
    }

    #[cfg(unix)]
    #[test]
    fn a_written_file_gets_the_mode_of_a_created_one() {
        use std::os::unix::fs::PermissionsExt;
        let dir = tempfile::tempdir().unwrap();
        let (created, written) = (dir.path().join("created"), dir.path().join("written"));
        File::create(&created).unwrap();
        write(&written, b"").unwrap();
        let mode = |path: &Path| fs::metadata(path).unwrap().permissions().mode();
        assert_eq!(mode(&written), mode(&created));
    }
}
