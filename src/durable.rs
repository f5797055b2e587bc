//! Durable writes: every file a run, a checkpoint, a bundle or a report leaves is written whole
//! or not at all, and survives a power cut once the call returns. A file is written to a
//! temporary sibling, `fsync`ed, renamed into place, and its folder `fsync`ed (without the first
//! `fsync` a renamed file can be empty after a crash; without the last the rename itself can be
//! lost). A directory is filled as a fresh sibling, every file and folder in it `fsync`ed, then
//! swapped in by rename.

use std::fs::{self, File};
use std::io::Write as _;
use std::path::{Path, PathBuf};

/// `fsync` of the file or folder at `path`.
pub(crate) fn sync_path(path: &Path) -> std::io::Result<()> {
    File::open(path)?.sync_all()
}

/// `fsync` of every file and folder under `dir`, `dir` included (contents first).
pub(crate) fn sync_tree(dir: &Path) -> std::io::Result<()> {
    for entry in fs::read_dir(dir)? {
        let entry = entry?;
        if entry.file_type()?.is_dir() {
            sync_tree(&entry.path())?;
        } else {
            sync_path(&entry.path())?;
        }
    }
    sync_path(dir)
}

/// The folder a path lives in (`.` for a bare file name).
fn parent_of(path: &Path) -> &Path {
    path.parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."))
}

/// Writes `bytes` to `path` durably: a temporary sibling, `fsync`, rename, `fsync` of the folder.
/// On error the temporary file is removed and `path` is as it was.
pub(crate) fn write_file(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path
        .file_name()
        .map_or_else(|| "file".into(), |n| n.to_string_lossy().into_owned());
    let tmp = parent_of(path).join(format!(".{name}.tmp-{}", std::process::id()));
    let written = (|| {
        let mut file = File::create(&tmp)?;
        file.write_all(bytes)?;
        file.sync_all()
    })();
    finish_rename(&tmp, path, written)
}

/// Renames the durable file at `tmp` (written by a caller, not yet synced) to `path` and syncs the
/// folder; for writers that fill a temporary file themselves (plots, CSV rewrites).
pub(crate) fn rename_into_place(tmp: &Path, path: &Path) -> std::io::Result<()> {
    let synced = sync_path(tmp);
    finish_rename(tmp, path, synced)
}

fn finish_rename(tmp: &Path, path: &Path, written: std::io::Result<()>) -> std::io::Result<()> {
    let result = written
        .and_then(|()| fs::rename(tmp, path))
        .and_then(|()| sync_path(parent_of(path)));
    if result.is_err() {
        let _ = fs::remove_file(tmp);
    }
    result
}

/// The temporary and the set-aside siblings [`replace_dir`] uses for `dir` in this process.
fn dir_siblings(dir: &Path) -> (PathBuf, PathBuf, String) {
    let name = dir
        .file_name()
        .map_or_else(|| "dir".into(), |n| n.to_string_lossy().into_owned());
    let parent = parent_of(dir);
    let pid = std::process::id();
    (
        parent.join(format!(".{name}.tmp-{pid}")),
        parent.join(format!(".{name}.old-{pid}")),
        name,
    )
}

/// Puts back a directory that a process killed inside [`replace_dir`] left aside: where `dir` is
/// missing and a `.{name}.old-*` sibling exists (the previous complete version, moved aside just
/// before the new one was to be renamed in), it is renamed back; `.{name}.tmp-*` siblings are
/// removed. Only `dir`'s own siblings: other writers may be filling theirs in the same folder.
/// Returns whether `dir` exists afterwards.
pub(crate) fn recover_dir(dir: &Path) -> std::io::Result<bool> {
    let name = dir
        .file_name()
        .map_or_else(|| "dir".into(), |n| n.to_string_lossy().into_owned());
    recover(parent_of(dir), Some(&name))?;
    Ok(dir.exists())
}

/// Cleans up after writers killed inside `folder`: every `.{name}.old-*` is put back as `name`
/// where `name` is missing (else removed, the newer version being complete), and every
/// `.{name}.tmp-*` (an incomplete file or directory) is removed. For a folder no one else writes
/// into (a run directory on resume); a folder that does not exist is left alone.
pub(crate) fn recover_folder(folder: &Path) -> std::io::Result<()> {
    recover(folder, None)
}

/// [`recover_folder`], restricted to the siblings of `only` where given.
fn recover(folder: &Path, only: Option<&str>) -> std::io::Result<()> {
    if !folder.is_dir() {
        return Ok(());
    }
    let remove = |path: &Path| {
        if path.is_dir() {
            fs::remove_dir_all(path)
        } else {
            fs::remove_file(path)
        }
    };
    let mut changed = false;
    for entry in fs::read_dir(folder)? {
        let entry = entry?;
        let file_name = entry.file_name().to_string_lossy().into_owned();
        let Some(rest) = file_name.strip_prefix('.') else {
            continue;
        };
        let (name, old) = if let Some((name, _)) = rest.rsplit_once(".old-") {
            (name, true)
        } else if let Some((name, _)) = rest.rsplit_once(".tmp-") {
            (name, false)
        } else {
            continue;
        };
        if only.is_some_and(|only| only != name) {
            continue;
        }
        let original = folder.join(name);
        if old && !original.exists() {
            fs::rename(entry.path(), &original)?;
        } else {
            remove(&entry.path())?;
        }
        changed = true;
    }
    if changed {
        sync_path(folder)?;
    }
    Ok(())
}

/// Fills a fresh sibling of `dir` with `fill`, syncs it, then renames it into place (the old `dir`,
/// if any, is moved aside first and put back if the final rename fails; after a crash between the
/// two renames [`recover_dir`] puts it back). `io` turns an OS error on a path into the caller's
/// error type.
pub(crate) fn replace_dir<E>(
    dir: &Path,
    fill: impl FnOnce(&Path) -> Result<(), E>,
    io: impl Fn(&Path, std::io::Error) -> E,
) -> Result<(), E> {
    let parent = parent_of(dir);
    fs::create_dir_all(parent).map_err(|e| io(parent, e))?;
    recover_dir(dir).map_err(|e| io(dir, e))?;
    let (tmp, old, _) = dir_siblings(dir);
    let _ = fs::remove_dir_all(&tmp);
    fs::create_dir(&tmp).map_err(|e| io(&tmp, e))?;
    if let Err(e) = fill(&tmp) {
        let _ = fs::remove_dir_all(&tmp);
        return Err(e);
    }
    if let Err(e) = sync_tree(&tmp) {
        let _ = fs::remove_dir_all(&tmp);
        return Err(io(&tmp, e));
    }
    if dir.exists()
        && let Err(e) = fs::rename(dir, &old)
    {
        let _ = fs::remove_dir_all(&tmp);
        return Err(io(dir, e));
    }
    if let Err(e) = fs::rename(&tmp, dir) {
        let _ = fs::rename(&old, dir);
        let _ = fs::remove_dir_all(&tmp);
        return Err(io(dir, e));
    }
    sync_path(parent).map_err(|e| io(parent, e))?;
    let _ = fs::remove_dir_all(&old);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("durable-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_file_is_replaced_whole_and_no_temporary_is_left() {
        let dir = scratch("file");
        let path = dir.join("a.json");
        write_file(&path, b"first").unwrap();
        write_file(&path, b"second").unwrap();
        assert_eq!(fs::read(&path).unwrap(), b"second");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        // A folder that does not exist: an error, and nothing written.
        assert!(write_file(&dir.join("none/a.json"), b"x").is_err());
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_directory_set_aside_by_a_killed_writer_is_put_back() {
        let dir = scratch("recover");
        let target = dir.join("checkpoint");
        // As left by a process killed between its two renames: the old version aside, the new
        // one complete in its temporary sibling, no `checkpoint`.
        fs::create_dir_all(dir.join(".checkpoint.old-4242")).unwrap();
        fs::write(dir.join(".checkpoint.old-4242/state.json"), b"old").unwrap();
        fs::create_dir_all(dir.join(".checkpoint.tmp-4242")).unwrap();
        assert!(recover_dir(&target).unwrap());
        assert_eq!(fs::read(target.join("state.json")).unwrap(), b"old");
        assert_eq!(
            fs::read_dir(&dir).unwrap().count(),
            1,
            "only checkpoint/ is left"
        );
        // replace_dir recovers before writing, and a failed fill leaves the old version.
        let failed: Result<(), std::io::Error> =
            replace_dir(&target, |_| Err(std::io::Error::other("fill")), |_, e| e);
        assert!(failed.is_err());
        assert_eq!(fs::read(target.join("state.json")).unwrap(), b"old");
        replace_dir(
            &target,
            |tmp| fs::write(tmp.join("state.json"), b"new"),
            |_, e| e,
        )
        .unwrap();
        assert_eq!(fs::read(target.join("state.json")).unwrap(), b"new");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 1);
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn writers_into_one_folder_leave_each_other_alone() {
        let dir = scratch("concurrent");
        // A stale temporary of another name, as a concurrent writer would have it mid-fill.
        fs::create_dir_all(dir.join(".other.tmp-1")).unwrap();
        std::thread::scope(|s| {
            for name in ["right", "left"] {
                let target = dir.join(name);
                s.spawn(move || {
                    for i in 0..200 {
                        replace_dir(
                            &target,
                            |tmp| fs::write(tmp.join("agent.json"), i.to_string()),
                            |_, e| e,
                        )
                        .unwrap();
                    }
                });
            }
        });
        for name in ["right", "left"] {
            assert_eq!(fs::read(dir.join(name).join("agent.json")).unwrap(), b"199");
        }
        assert!(
            dir.join(".other.tmp-1").exists(),
            "another name's temporary is kept"
        );
        recover_folder(&dir).unwrap();
        assert_eq!(
            fs::read_dir(&dir).unwrap().count(),
            2,
            "recover_folder sweeps it"
        );
        fs::remove_dir_all(&dir).unwrap();
    }
}
