//! The reference (`docs/reference.md`) against the program: every key of `breakage mill
//! --print-default` and `breakage point --print-default` (set, or named in a comment) is in
//! its tables and every key of its tables is in the default scene; a default the table gives
//! as a value is the scene's; and each command's `--help` flags are the reference's.

use std::collections::{BTreeMap, BTreeSet};
use std::process::Command;

fn run(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_breakage"))
        .args(args)
        .output()
        .unwrap();
    assert!(out.status.success(), "{args:?}: {out:?}");
    String::from_utf8(out.stdout).unwrap()
}

fn reference() -> String {
    std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/../docs/reference.md")).unwrap()
}

/// The lines of the part of `doc` under the heading `title` (to the next heading of its
/// level or above).
fn section<'d>(doc: &'d str, title: &str) -> Vec<&'d str> {
    let level = title.chars().take_while(|&c| c == '#').count();
    let mut lines = doc.lines().skip_while(|l| *l != title);
    assert!(lines.next().is_some(), "docs/reference.md has no {title:?}");
    lines
        .take_while(|l| {
            let n = l.chars().take_while(|&c| c == '#').count();
            n == 0 || n > level
        })
        .collect()
}

/// The table rows of `lines`: the first cell's code spans, and the second cell.
fn rows(lines: &[&str]) -> Vec<(Vec<String>, String)> {
    lines
        .iter()
        .filter(|l| l.starts_with("| `"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            let names = cells[1]
                .split('`')
                .skip(1)
                .step_by(2)
                .map(String::from)
                .collect();
            (names, cells.get(2).copied().unwrap_or("").to_string())
        })
        .collect()
}

/// A default scene's keys, as `section.key` (`key` at the top): those it sets, with their
/// values, and those it names in a comment (`# key = ...`, under `[section]` or
/// `# [section]`).
fn scene_keys(scene: &str) -> (BTreeMap<String, toml::Value>, BTreeSet<String>) {
    let table: toml::Table = toml::from_str(scene).unwrap();
    let mut set = BTreeMap::new();
    for (k, v) in &table {
        match v {
            toml::Value::Table(t) => {
                for (kk, vv) in t {
                    set.insert(format!("{k}.{kk}"), vv.clone());
                }
            }
            toml::Value::Array(a) if a.iter().all(toml::Value::is_table) => {
                for t in a.iter().filter_map(toml::Value::as_table) {
                    for (kk, vv) in t {
                        set.insert(format!("{k}.{kk}"), vv.clone());
                    }
                }
            }
            _ => {
                set.insert(k.clone(), v.clone());
            }
        }
    }
    let mut commented = BTreeSet::new();
    let mut current = String::new();
    for line in scene.lines() {
        let (body, is_comment) = match line.trim_start().strip_prefix('#') {
            Some(rest) => (rest.trim(), true),
            None => (line.trim(), false),
        };
        if body.starts_with('[') {
            current = body
                .trim_start_matches('[')
                .split(']')
                .next()
                .unwrap()
                .to_string();
            continue;
        }
        if !is_comment {
            continue;
        }
        let Some((key, _)) = body.split_once('=') else {
            continue;
        };
        let key = key.trim();
        if !key.is_empty() && key.chars().all(|c| c.is_alphanumeric() || c == '_') {
            commented.insert(if current.is_empty() {
                key.to_string()
            } else {
                format!("{current}.{key}")
            });
        }
    }
    (set, commented)
}

fn check_scene(command: &str, title: &str, at_least: usize) {
    let scene = run(&[command, "--print-default"]);
    let (set, commented) = scene_keys(&scene);
    let doc = reference();
    let documented = rows(&section(&doc, title));
    let names: BTreeSet<String> = documented.iter().flat_map(|r| r.0.clone()).collect();
    let in_scene: BTreeSet<String> = set.keys().cloned().chain(commented).collect();
    let undocumented: Vec<_> = in_scene.difference(&names).collect();
    let unknown: Vec<_> = names.difference(&in_scene).collect();
    assert!(
        undocumented.is_empty(),
        "`breakage {command} --print-default` has keys docs/reference.md does not document: {undocumented:?}"
    );
    assert!(
        unknown.is_empty(),
        "docs/reference.md documents keys `breakage {command} --print-default` does not have: {unknown:?}"
    );
    // A default the table writes as a TOML value is the scene's.
    let mut compared = 0;
    for (keys, default) in &documented {
        let Ok(t) = toml::from_str::<toml::Table>(&format!("v = {default}")) else {
            continue;
        };
        for k in keys {
            if let Some(v) = set.get(k) {
                assert_eq!(
                    &t["v"], v,
                    "docs/reference.md gives {k} the default {default}, the scene {v}"
                );
                compared += 1;
            }
        }
    }
    assert!(
        compared >= at_least,
        "{command}: only {compared} defaults compared"
    );
}

#[test]
fn the_mill_scene_keys_are_the_reference_s() {
    check_scene("mill", "## Mill scene keys", 50);
}

#[test]
fn the_point_scene_keys_are_the_reference_s() {
    check_scene("point", "## Point scene keys", 2);
}

#[test]
fn every_flag_of_every_command_is_in_the_reference() {
    let doc = reference();
    for command in ["mill", "sweep", "sensitivity", "budget", "point", "fit"] {
        let help = run(&[command, "--help"]);
        let flags: BTreeSet<String> = help
            .lines()
            .filter_map(|l| {
                let l = l.trim_start();
                let l = l.strip_prefix("-h, ").unwrap_or(l);
                let flag: String = l
                    .strip_prefix("--")?
                    .chars()
                    .take_while(|c| c.is_alphanumeric() || *c == '-')
                    .collect();
                Some(format!("--{flag}"))
            })
            .filter(|f| f != "--help")
            .collect();
        assert!(flags.len() >= 3, "{command}: {flags:?} from\n{help}");
        let documented: BTreeSet<String> = rows(&section(&doc, &format!("### breakage {command}")))
            .into_iter()
            .flat_map(|r| r.0)
            .filter_map(|n| Some(n.split_whitespace().next()?.to_string()))
            .filter(|n| n.starts_with("--"))
            .collect();
        assert_eq!(
            flags, documented,
            "`breakage {command} --help` against docs/reference.md"
        );
    }
}

/// The README's headline table is the default run's budget (`docs/budget/budget.md`, written
/// by `breakage budget --readme`), not typed: the block between the README's markers is that
/// file's table, line for line.
#[test]
fn the_readme_headline_is_the_default_runs_budget() {
    use breakage_driver::mill::budget::{README_BEGIN, README_END};
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let a = readme
        .find(README_BEGIN)
        .expect("the README's budget block")
        + README_BEGIN.len();
    let b = a + readme[a..].find(README_END).expect("the block's end");
    let block: Vec<&str> = readme[a..b].lines().filter(|l| !l.is_empty()).collect();
    let budget = std::fs::read_to_string(root.join("docs/budget/budget.md")).unwrap();
    let table: Vec<&str> = budget.lines().filter(|l| l.starts_with('|')).collect();
    assert!(table.len() >= 8, "{budget}");
    assert_eq!(block, table, "README.md against docs/budget/budget.md");
}
