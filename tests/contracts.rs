//! docs/contracts.md against the code: every subcommand, frame channel, sidecar key and manifest
//! key the file names exists, and every one the program has is named there.

mod common;

use std::collections::BTreeSet;
use std::path::Path;
use std::process::Command;

fn turbid() -> Command {
    Command::new(env!("CARGO_BIN_EXE_turbid"))
}

fn contracts() -> String {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("docs/contracts.md");
    std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// The section of the file under the heading `## title`, up to the next `## `.
fn section<'a>(text: &'a str, title: &str) -> &'a str {
    let start = text
        .find(&format!("\n## {title}\n"))
        .unwrap_or_else(|| panic!("docs/contracts.md has no section '{title}'"));
    let rest = &text[start + title.len() + 5..];
    &rest[..rest.find("\n## ").unwrap_or(rest.len())]
}

/// The tables of a section, each as its rows (header and rule included).
fn tables(section: &str) -> Vec<Vec<&str>> {
    let mut out: Vec<Vec<&str>> = Vec::new();
    let mut previous_was_row = false;
    for line in section.lines() {
        let row = line.starts_with('|');
        if row && !previous_was_row {
            out.push(Vec::new());
        }
        if row {
            out.last_mut().expect("a table").push(line);
        }
        previous_was_row = row;
    }
    out
}

/// The backquoted names in column `column` of a table's rows (a cell may hold several,
/// comma-separated).
fn names(rows: &[&str], column: usize) -> BTreeSet<String> {
    rows.iter()
        .filter_map(|l| l.split('|').nth(column + 1))
        .flat_map(|c| c.split(',').map(str::trim).collect::<Vec<_>>())
        .filter_map(|c| {
            c.strip_prefix('`')
                .and_then(|c| c.strip_suffix('`'))
                .map(str::to_string)
        })
        .collect()
}

fn object_keys(path: &Path) -> BTreeSet<String> {
    let v: serde_json::Value = serde_json::from_slice(&std::fs::read(path).expect("written")).expect("JSON");
    v.as_object().expect("an object").keys().cloned().collect()
}

#[test]
fn every_subcommand_is_in_the_contract_and_only_those() {
    let help = turbid().arg("--help").output().expect("turbid runs");
    let help = String::from_utf8_lossy(&help.stdout).into_owned();
    let listed: BTreeSet<String> = help
        .split("Commands:")
        .nth(1)
        .expect("a command list")
        .split("Options:")
        .next()
        .unwrap_or("")
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|c| *c != "help")
        .map(str::to_string)
        .collect();
    let text = contracts();
    let cli = section(&text, "Command line");
    let documented: BTreeSet<String> = cli
        .lines()
        .filter(|l| l.starts_with("| `turbid "))
        .filter_map(|l| l["| `turbid ".len()..].split([' ', '`']).next())
        .map(str::to_string)
        .collect();
    assert_eq!(
        documented, listed,
        "docs/contracts.md's commands against `turbid --help`"
    );
}

#[test]
fn frame_layers_sidecar_and_manifest_keys_match_the_contract() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::write(dir.path().join("base.toml"), common::tiny_scene([8, 6], 1, 2, 4)).expect("scene");
    std::fs::write(dir.path().join("spec.toml"), common::tiny_spec(1, 7, false)).expect("spec");
    let out = dir.path().join("set");
    let run = turbid()
        .args(["dataset", "spec.toml", "--out"])
        .arg(&out)
        .current_dir(dir.path())
        .output()
        .expect("turbid runs");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let text = contracts();

    // The EXR's channels, from the file itself.
    let frame = std::fs::read_dir(&out)
        .expect("dataset folder")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|e| e == "exr"))
        .expect("a frame");
    let image = turbid_core::Image::read(&frame).expect("EXR reads");
    let channels: BTreeSet<String> = image.channel_names().iter().cloned().collect();
    let frame_tables = tables(section(&text, "A rendered frame"));
    let [layers, sidecar_table] = &frame_tables[..] else {
        panic!("'A rendered frame' must hold two tables: the layers and the sidecar's keys");
    };
    assert_eq!(names(layers, 1), channels, "the frame's layers");

    // The sidecar's and the manifest's top-level keys.
    let sidecar = object_keys(&frame.with_extension("json"));
    assert_eq!(names(sidecar_table, 0), sidecar, "the sidecar's keys");
    let manifest = object_keys(&out.join("manifest.json"));
    let manifest_named = names(&tables(section(&text, "A dataset"))[0], 0);
    for key in &manifest {
        assert!(
            manifest_named.contains(key),
            "manifest key '{key}' is not in docs/contracts.md"
        );
    }
    for key in &manifest_named {
        // `shard` is written by sharded runs only.
        assert!(
            manifest.contains(key) || key == "shard",
            "docs/contracts.md names manifest key '{key}'"
        );
    }
}
