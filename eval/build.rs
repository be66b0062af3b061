//! Records the source tree's git commit at build time as `TURBID_GIT_COMMIT` (with `-dirty` when
//! tracked files differ from it; `unknown` without git or a repository), so `results.json` names
//! the commit the binary was built from, not the one of the folder it happens to run in. A
//! build from a source archive can set `TURBID_GIT_COMMIT` itself.

use std::path::{Path, PathBuf};
use std::process::Command;

fn git(root: &Path, args: &[&str]) -> Option<String> {
    Command::new("git")
        .arg("--no-optional-locks")
        .args(args)
        .current_dir(root)
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
}

/// Watches `path` for the next build; a path that does not exist would make every build run
/// this script again, so those are left out.
fn watch(path: &Path) {
    if path.exists() {
        println!("cargo:rerun-if-changed={}", path.display());
    }
}

fn main() {
    println!("cargo:rerun-if-env-changed=TURBID_GIT_COMMIT");
    if let Ok(given) = std::env::var("TURBID_GIT_COMMIT") {
        println!("cargo:rustc-env=TURBID_GIT_COMMIT={given}");
        return;
    }
    let manifest = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").unwrap_or_else(|_| ".".into()));
    let root = manifest.parent().unwrap_or(&manifest).to_path_buf();
    let commit = match git(&root, &["rev-parse", "HEAD"]) {
        Some(c) if !c.is_empty() => {
            let dirty = git(&root, &["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
            if dirty { format!("{c}-dirty") } else { c }
        }
        _ => "unknown".into(),
    };
    println!("cargo:rustc-env=TURBID_GIT_COMMIT={commit}");
    // Run again when HEAD moves (a commit, a checkout), the index changes (a file added) or a
    // tracked file changes; files the tree does not track (the build folder, reports written
    // beside the sources) are not watched, or every build would run again.
    if let Some(d) = git(&root, &["rev-parse", "--absolute-git-dir"]) {
        let d = PathBuf::from(d);
        watch(&d.join("HEAD"));
        watch(&d.join("index"));
    }
    // The branch's ref (a worktree's refs live in the common folder), not every branch's.
    if let (Some(common), Some(head)) = (
        git(&root, &["rev-parse", "--git-common-dir"]),
        git(&root, &["symbolic-ref", "-q", "HEAD"]),
    ) {
        let common = root.join(common);
        watch(&common.join(head));
        watch(&common.join("packed-refs"));
    }
    for file in git(&root, &["ls-files"]).unwrap_or_default().lines() {
        watch(&root.join(file));
    }
}
