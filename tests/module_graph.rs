//! No two modules of a crate import each other (issue 27): a module that needs another's types
//! and is needed by it means the shared types belong in a leaf module. The graph is read from
//! the sources: every `crate::a::b` (or `dual_arm_env::a::b` in the env crate) path outside
//! comments and `#[cfg(test)]` code, resolved to the longest module prefix that exists.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Path, PathBuf};

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// `a/b.rs` and `a/b/mod.rs` → `a::b`; `lib.rs`, `main.rs` → the crate root `""`.
fn module_name(root: &Path, file: &Path) -> String {
    let rel = file.strip_prefix(root).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .iter()
        .map(|p| p.to_string_lossy().into_owned())
        .collect();
    if matches!(
        parts.last().map(String::as_str),
        Some("mod" | "lib" | "main")
    ) {
        parts.pop();
    }
    parts.join("::")
}

/// The module paths named after `prefix::` in `code`.
fn paths_after(code: &str, prefix: &str) -> Vec<Vec<String>> {
    let needle = format!("{prefix}::");
    let mut out = Vec::new();
    for (i, _) in code.match_indices(&needle) {
        let before = code[..i].chars().next_back();
        if before.is_some_and(|c| c.is_alphanumeric() || c == '_') {
            continue;
        }
        let rest = &code[i + needle.len()..];
        let end = rest
            .find(|c: char| !(c.is_alphanumeric() || c == '_' || c == ':'))
            .unwrap_or(rest.len());
        let path: Vec<String> = rest[..end]
            .split("::")
            .take_while(|s| s.starts_with(|c: char| c.is_ascii_lowercase()))
            .map(str::to_owned)
            .collect();
        out.push(path);
    }
    out
}

/// Each module's imports of the crate's other modules.
fn module_graph(root: &Path, crate_name: &str) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(root, &mut files);
    let sources: Vec<(String, String)> = files
        .iter()
        .filter(|f| !f.components().any(|c| c.as_os_str() == "bin"))
        .map(|f| {
            let text = fs::read_to_string(f).unwrap();
            let text = text.split("#[cfg(test)]").next().unwrap_or("");
            let code: Vec<&str> = text
                .lines()
                .filter(|l| !l.trim_start().starts_with("//"))
                .collect();
            (module_name(root, f), code.join("\n"))
        })
        .collect();
    let names: BTreeSet<&str> = sources.iter().map(|(n, _)| n.as_str()).collect();
    let mut graph = BTreeMap::new();
    for (name, code) in &sources {
        let mut deps = BTreeSet::new();
        for prefix in ["crate", crate_name] {
            for path in paths_after(code, prefix) {
                if let Some(module) = (1..=path.len())
                    .rev()
                    .map(|k| path[..k].join("::"))
                    .find(|m| names.contains(m.as_str()))
                    && module != *name
                {
                    deps.insert(module);
                }
            }
        }
        graph.insert(name.clone(), deps);
    }
    graph
}

fn pairs_importing_each_other(root: &Path, crate_name: &str) -> Vec<(String, String)> {
    let graph = module_graph(root, crate_name);
    let mut pairs = Vec::new();
    for (a, deps) in &graph {
        for b in deps {
            if a < b && graph.get(b).is_some_and(|d| d.contains(a)) {
                pairs.push((a.clone(), b.clone()));
            }
        }
    }
    pairs
}

#[test]
fn no_two_modules_import_each_other() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    for (dir, crate_name) in [("src", "dual_arm_sac"), ("env/src", "dual_arm_env")] {
        let pairs = pairs_importing_each_other(&root.join(dir), crate_name);
        assert!(pairs.is_empty(), "{dir}: {pairs:?}");
    }
}

#[test]
fn the_reader_finds_a_pair_that_imports_each_other() {
    // The check itself, on a two-module crate written here: it must see the pair.
    let dir = std::env::temp_dir().join(format!("module-graph-{}", std::process::id()));
    fs::create_dir_all(dir.join("a")).unwrap();
    fs::write(dir.join("lib.rs"), "pub mod a;\npub mod b;\n").unwrap();
    fs::write(dir.join("a/mod.rs"), "use crate::b::Thing;\n").unwrap();
    fs::write(
        dir.join("b.rs"),
        "// crate::c in a comment is no import\nuse crate::a;\n#[cfg(test)]\nuse crate::c;\n",
    )
    .unwrap();
    let pairs = pairs_importing_each_other(&dir, "x");
    fs::remove_dir_all(&dir).unwrap();
    assert_eq!(pairs, vec![("a".to_owned(), "b".to_owned())]);
}
