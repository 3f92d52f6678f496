//! The documentation holds together: every relative link and picture in the repository's
//! Markdown files resolves (the file exists, and an anchor names a heading of it, as GitHub
//! makes them), no page points outside the repository for its specification, the licence
//! and citation files are there, and a figure several pages quote is the one the generated
//! docs/figures.json holds.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Every Markdown file of the repository (build output and hidden directories left out).
fn markdown_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if p.is_dir() {
            if !(name.starts_with('.') || name == "target" || name == "node_modules") {
                markdown_files(&p, out);
            }
        } else if name.ends_with(".md") {
            out.push(p);
        }
    }
}

/// Every Markdown file of the repository.
fn markdown() -> Vec<PathBuf> {
    let mut files = Vec::new();
    markdown_files(&root(), &mut files);
    files
}

/// The text without fenced code blocks and inline code spans, where brackets are not links.
fn prose(text: &str) -> String {
    let mut out = String::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
            out.push('\n');
            continue;
        }
        if fenced {
            out.push('\n');
            continue;
        }
        let mut in_code = false;
        for c in line.chars() {
            if c == '`' {
                in_code = !in_code;
            } else if !in_code {
                out.push(c);
            }
        }
        out.push('\n');
    }
    out
}

/// The targets of the inline links and pictures `[text](target)` / `![alt](target)`.
fn links(text: &str) -> Vec<String> {
    let text = prose(text);
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(k) = text[i..].find("](") {
        let start = i + k + 2;
        // The target ends at the matching parenthesis (targets may hold none of their own).
        let Some(end) = text[start..].find(')') else {
            break;
        };
        let target = text[start..start + end].trim();
        // A link's text is on the same line: skip `](` that closes no `[`.
        let line_start = text[..i + k].rfind('\n').map_or(0, |n| n + 1);
        if text[line_start..i + k].contains('[') && !target.contains(char::is_whitespace) {
            out.push(target.to_string());
        }
        i = start;
    }
    out
}

/// GitHub's anchors of a Markdown file's headings: lower case, punctuation dropped but for
/// `-` and `_`, spaces as `-`, a repeated anchor numbered `-1`, `-2`, ...
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen = BTreeSet::new();
    let mut fenced = false;
    for line in text.lines() {
        if line.trim_start().starts_with("```") {
            fenced = !fenced;
        }
        if fenced || !line.starts_with('#') {
            continue;
        }
        let title = line.trim_start_matches('#');
        if !title.starts_with(' ') {
            continue;
        }
        let slug: String = title
            .trim()
            .to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric() || *c == ' ' || *c == '-' || *c == '_')
            .map(|c| if c == ' ' { '-' } else { c })
            .collect();
        let mut s = slug.clone();
        let mut n = 0;
        while seen.contains(&s) {
            n += 1;
            s = format!("{slug}-{n}");
        }
        seen.insert(s);
    }
    seen
}

#[test]
fn every_relative_link_and_picture_resolves() {
    let files = markdown();
    assert!(files.len() > 15, "{files:?}");
    let mut broken = Vec::new();
    let mut checked = 0;
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for target in links(&text) {
            if target.contains("://") || target.starts_with("mailto:") {
                continue;
            }
            let (path, anchor) = match target.split_once('#') {
                Some((p, a)) => (p, Some(a)),
                None => (target.as_str(), None),
            };
            let file = if path.is_empty() {
                f.clone()
            } else {
                f.parent().unwrap().join(path)
            };
            checked += 1;
            if !file.exists() {
                broken.push(format!("{}: {target} (no such file)", f.display()));
                continue;
            }
            if (path.ends_with(".svg") || path.ends_with(".png"))
                && std::fs::metadata(&file).unwrap().len() == 0
            {
                broken.push(format!("{}: {target} (an empty picture)", f.display()));
            }
            if let Some(a) = anchor {
                let there = std::fs::read_to_string(&file).unwrap_or_default();
                if !anchors(&there).contains(a) {
                    broken.push(format!("{}: {target} (no such heading)", f.display()));
                }
            }
        }
    }
    assert!(checked > 100, "only {checked} links found");
    assert!(broken.is_empty(), "broken links:\n{}", broken.join("\n"));
}

#[test]
fn the_anchor_rule_is_githubs() {
    let a = anchors(
        "# The model\n## The default scene's results\n## PROPS\n## PROPS\n\
         ### Mesh refinement (`cargo bench --bench mill_refinement`)\n```\n# not a heading\n```\n",
    );
    for s in [
        "the-model",
        "the-default-scenes-results",
        "props",
        "props-1",
        "mesh-refinement-cargo-bench---bench-mill_refinement",
    ] {
        assert!(a.contains(s), "{s} not in {a:?}");
    }
    assert!(!a.contains("not-a-heading"));
    assert_eq!(
        links("see [a](b.md) and ![c](d.svg), `[e](f.md)` in code\n"),
        ["b.md", "d.svg"]
    );
}

#[test]
fn the_repository_holds_its_own_specification() {
    let files = markdown();
    for f in &files {
        let text = std::fs::read_to_string(f).unwrap();
        for bad in ["../shared/", "MODEL.md", "MILL.md", "ABAQUS.md"] {
            assert!(
                !text.contains(bad),
                "{} points outside the repository: {bad}",
                f.display()
            );
        }
    }
    let model = std::fs::read_to_string(root().join("docs/model.md")).unwrap();
    for part in [
        "## Free energy",
        "## Yield function",
        "## Flow rules",
        "## Grain size distributions",
        "## Non-local breakage",
        "## PROPS",
        "## STATEV",
    ] {
        assert!(model.contains(part), "docs/model.md has no {part}");
    }
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    assert!(
        readme.lines().count() <= 250,
        "the README is the front page: {} lines",
        readme.lines().count()
    );
}

#[test]
fn the_licence_and_the_citation_are_there() {
    let mit = std::fs::read_to_string(root().join("LICENSE-MIT")).unwrap();
    assert!(mit.contains("Permission is hereby granted, free of charge"));
    let apache = std::fs::read_to_string(root().join("LICENSE-APACHE")).unwrap();
    assert!(apache.contains("Apache License") && apache.contains("Version 2.0"));
    let cargo = std::fs::read_to_string(root().join("Cargo.toml")).unwrap();
    assert!(cargo.contains("license = \"MIT OR Apache-2.0\""));
    let cff = std::fs::read_to_string(root().join("CITATION.cff")).unwrap();
    for key in [
        "cff-version: 1.2.0",
        "message:",
        "title:",
        "authors:",
        "license:",
        "references:",
    ] {
        assert!(
            cff.lines().any(|l| l.starts_with(key)),
            "CITATION.cff has no {key}"
        );
    }
    let version = cargo
        .lines()
        .find_map(|l| l.strip_prefix("version = "))
        .unwrap()
        .trim_matches('"');
    assert!(
        cff.contains(&format!("version: {version}")),
        "CITATION.cff's version is not the crate's {version}"
    );
}

/// Every `<!--fig:KEY-->VALUE` of every page (outside code): the page, KEY, VALUE as written.
fn quoted_figures() -> Vec<(PathBuf, String, String)> {
    let mut out = Vec::new();
    for f in markdown() {
        // A quote in a code span is the notation named, not a figure.
        let text = prose(&std::fs::read_to_string(&f).unwrap());
        let mut rest = text.as_str();
        while let Some(i) = rest.find("<!--fig:") {
            rest = &rest[i + "<!--fig:".len()..];
            let Some(end) = rest.find("-->") else { break };
            let key = rest[..end].trim().to_string();
            let after = &rest[end + 3..];
            let value: String = after
                .chars()
                .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | ',' | '-' | 'e'))
                .collect();
            out.push((
                f.clone(),
                key,
                value.trim_end_matches(['.', ',', '-', 'e']).to_string(),
            ));
        }
    }
    out
}

/// Whether `written` is `value` rounded as written (its decimals; thousands commas allowed).
fn agrees(written: &str, value: f64) -> bool {
    let plain = written.replace(',', "");
    let Ok(w) = plain.parse::<f64>() else {
        return false;
    };
    let decimals = plain.split_once('.').map_or(0, |(_, d)| d.len()) as i32;
    (w - value).abs() <= 0.5 * 10f64.powi(-decimals) * (1.0 + 1e-9)
}

/// A figure several pages quote is the one docs/figures.json holds (written by
/// scripts/figures.py from the runs' summary.json): each quote, `<!--fig:KEY-->VALUE`, is the
/// file's value at KEY rounded as the page writes it.
#[test]
fn every_quoted_figure_is_the_generated_files() {
    let path = root().join("docs/figures.json");
    let doc: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
    let quotes = quoted_figures();
    assert!(
        quotes.len() >= 10,
        "only {} quoted figures found",
        quotes.len()
    );
    let mut wrong = Vec::new();
    for (page, key, written) in &quotes {
        let v = key.split('.').fold(&doc, |v, k| &v[k]);
        let page = page.strip_prefix(root()).unwrap().display();
        match v.as_f64() {
            Some(x) if agrees(written, x) => {}
            Some(x) => wrong.push(format!(
                "{page}: {key} is written {written}, the file has {x}"
            )),
            None => wrong.push(format!(
                "{page}: {key} is not a number in docs/figures.json"
            )),
        }
    }
    assert!(
        wrong.is_empty(),
        "pages that disagree with docs/figures.json:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_figure_check_rounds_as_the_page_writes() {
    assert!(agrees("257", 256.6) && agrees("256.6", 256.61) && agrees("198,705", 198705.0));
    assert!(!agrees("256", 256.6) && !agrees("1.55", 1.5449) && !agrees("x", 1.0));
}
