//! Replacing a directory atomically: checkpoints and deployment bundles are written into a fresh
//! sibling directory and swapped in by rename, so the target always holds either the old or the
//! new complete set of files and nothing is left behind on error.

use std::fs;
use std::path::Path;

/// Fills a fresh sibling of `dir` with `fill`, then renames it into place (the old `dir`, if any,
/// is moved aside first and put back if the final rename fails). `io` turns an OS error on a path
/// into the caller's error type.
pub(crate) fn replace_dir<E>(
    dir: &Path,
    fill: impl FnOnce(&Path) -> Result<(), E>,
    io: impl Fn(&Path, std::io::Error) -> E,
) -> Result<(), E> {
    let name = dir
        .file_name()
        .map_or_else(|| "dir".into(), |n| n.to_string_lossy().into_owned());
    let parent = dir
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    fs::create_dir_all(parent).map_err(|e| io(parent, e))?;
    let tmp = parent.join(format!(".{name}.tmp-{}", std::process::id()));
    let old = parent.join(format!(".{name}.old-{}", std::process::id()));
    let _ = fs::remove_dir_all(&tmp);
    fs::create_dir(&tmp).map_err(|e| io(&tmp, e))?;
    if let Err(e) = fill(&tmp) {
        let _ = fs::remove_dir_all(&tmp);
        return Err(e);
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
    let _ = fs::remove_dir_all(&old);
    Ok(())
}
