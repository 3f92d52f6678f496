//! The source tree's rooms: in every crate of the workspace, no source files import each
//! other, directly or round a circle of any length (a module that needs its neighbour's item
//! and is needed back is one room split in two, or two rooms sharing a wall that belongs to a
//! third), and every file opens with a comment
//! saying what it owns.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The crates' source roots (each `lib.rs`'s directory).
const ROOTS: [&str; 5] = [
    "src",
    "driver/src",
    "driver/explicit/src",
    "driver/host/src",
    "python/src",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The module path of a file under its crate root (`""` for `lib.rs`; `None` for a binary's
/// `main.rs`, a crate of its own).
fn module_of(root: &Path, file: &Path) -> Option<String> {
    let rel = file.strip_prefix(root).unwrap().with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().to_string())
        .collect();
    match parts.last().map(String::as_str) {
        Some("main") if parts.len() == 1 => return None,
        Some("mod") | Some("lib") => {
            parts.pop();
        }
        _ => {}
    }
    Some(parts.join("::"))
}

fn parent(m: &str) -> String {
    m.rsplit_once("::")
        .map_or(String::new(), |(p, _)| p.to_string())
}

fn join(a: &str, b: &str) -> String {
    match (a.is_empty(), b.is_empty()) {
        (true, _) => b.to_string(),
        (_, true) => a.to_string(),
        _ => format!("{a}::{b}"),
    }
}

/// The code of a file without its line comments and its test module (by this project's
/// rule the last item of a file).
fn code(text: &str) -> String {
    let text = text.split("#[cfg(test)]").next().unwrap_or("");
    text.lines()
        .map(|l| l.split("//").next().unwrap_or(""))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The paths that follow `prefix` in `code` (`prefix::a::b`, and each of `prefix::{a, b::c}`),
/// where `prefix` starts a path (not the tail of a longer one).
fn paths_after(code: &str, prefix: &str) -> Vec<String> {
    paths_after_at(code, prefix)
        .into_iter()
        .map(|(_, p)| p)
        .collect()
}

/// [`paths_after`] with the byte offset of each path's `prefix`.
fn paths_after_at(code: &str, prefix: &str) -> Vec<(usize, String)> {
    let ident = |c: char| c.is_alphanumeric() || c == '_';
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(k) = code[i..].find(prefix) {
        let at = i + k;
        i = at + prefix.len();
        // Not the tail of a longer path, and not `$crate::` (a macro's own crate).
        if code[..at]
            .chars()
            .next_back()
            .is_some_and(|c| ident(c) || c == ':' || c == '$')
        {
            continue;
        }
        let rest = &code[i..];
        if let Some(group) = rest.strip_prefix('{') {
            let end = group.find('}').unwrap_or(group.len());
            out.extend(
                group[..end]
                    .split(',')
                    .map(|s| s.trim().replace(' ', ""))
                    .filter(|s| !s.is_empty())
                    .map(|s| (at, s)),
            );
        } else {
            let path: String = rest.chars().take_while(|&c| ident(c) || c == ':').collect();
            // A macro (`crate::name!`) lives at the crate's root by the language's rule,
            // whichever file defines it.
            if rest[path.len()..].starts_with('!') {
                continue;
            }
            out.push((at, path.trim_end_matches(':').to_string()));
        }
    }
    out
}

/// How many inline modules (`mod name { … }`, written inside the file) enclose each byte of
/// `code`: there `self::` and the first `super::`s name the file's own modules.
fn inline_depth(code: &str) -> Vec<u8> {
    let bytes = code.as_bytes();
    let mut depth = vec![0u8; bytes.len()];
    // The brace depth at which each open inline module started.
    let mut open: Vec<usize> = Vec::new();
    let mut braces = 0usize;
    let ident = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut i = 0;
    while i < bytes.len() {
        match bytes[i] {
            b'{' => braces += 1,
            b'}' => {
                braces = braces.saturating_sub(1);
                if open.last() == Some(&braces) {
                    open.pop();
                }
            }
            b'm' if code[i..].starts_with("mod ") && (i == 0 || !ident(bytes[i - 1])) => {
                let rest = &code[i + 4..];
                let name = rest
                    .trim_start()
                    .chars()
                    .take_while(|&c| c.is_alphanumeric() || c == '_')
                    .count();
                let after = rest.trim_start()[name..].trim_start();
                if name > 0 && after.starts_with('{') {
                    open.push(braces);
                }
            }
            _ => {}
        }
        depth[i] = open.len() as u8;
        i += 1;
    }
    depth
}

/// The longest prefix of `path` (from module `base`) that is a module of the crate.
fn resolve(base: &str, path: &str, modules: &BTreeSet<String>) -> Option<String> {
    let parts: Vec<&str> = path.split("::").filter(|p| !p.is_empty()).collect();
    (0..=parts.len())
        .rev()
        .map(|k| join(base, &parts[..k].join("::")))
        .find(|m| modules.contains(m))
}

/// Which modules of the crate at `dir` each module refers to.
fn imports(dir: &Path) -> BTreeMap<String, BTreeSet<String>> {
    let mut files = Vec::new();
    rust_files(dir, &mut files);
    let texts: BTreeMap<String, String> = files
        .iter()
        .filter_map(|f| {
            Some((
                module_of(dir, f)?,
                code(&std::fs::read_to_string(f).unwrap()),
            ))
        })
        .collect();
    let modules: BTreeSet<String> = texts.keys().cloned().collect();
    let mut edges = BTreeMap::new();
    for (m, text) in &texts {
        let mut to = BTreeSet::new();
        let depth = inline_depth(text);
        for p in paths_after(text, "crate::") {
            to.extend(resolve("", &p, &modules));
        }
        for (at, p) in paths_after_at(text, "self::") {
            if depth[at] == 0 {
                to.extend(resolve(m, &p, &modules));
            }
        }
        for (at, p) in paths_after_at(text, "super::") {
            // `super::` hops: the first `inline_depth` of them stay inside the file.
            let mut hops = 1usize;
            let mut p = p.as_str();
            while let Some(rest) = p.strip_prefix("super::") {
                hops += 1;
                p = rest;
            }
            let Some(out) = hops.checked_sub(usize::from(depth[at])).filter(|&h| h > 0) else {
                continue;
            };
            let base = (0..out).fold(m.clone(), |b, _| parent(&b));
            to.extend(resolve(&base, p, &modules));
        }
        // A child module named by its own name (`child::item`).
        for child in modules.iter().filter(|c| parent(c) == *m && !c.is_empty()) {
            let name = child.rsplit("::").next().unwrap();
            if !paths_after(text, &format!("{name}::")).is_empty() {
                to.insert(child.clone());
            }
        }
        to.remove(m);
        edges.insert(m.clone(), to);
    }
    edges
}

/// The circles of `edges`: its strongly connected components of more than one module (Tarjan),
/// each with one cycle through it written out, sorted.
fn circles(edges: &BTreeMap<String, BTreeSet<String>>) -> Vec<Vec<String>> {
    struct Walk<'a> {
        edges: &'a BTreeMap<String, BTreeSet<String>>,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        out: Vec<Vec<String>>,
    }
    impl<'a> Walk<'a> {
        fn visit(&mut self, v: &'a str) {
            let i = self.index.len();
            self.index.insert(v, i);
            self.low.insert(v, i);
            self.stack.push(v);
            self.on_stack.insert(v);
            for w in self.edges.get(v).into_iter().flatten() {
                let w = w.as_str();
                if !self.index.contains_key(w) {
                    self.visit(w);
                    let lw = self.low[w];
                    let lv = self.low.get_mut(v).unwrap();
                    *lv = (*lv).min(lw);
                } else if self.on_stack.contains(w) {
                    let iw = self.index[w];
                    let lv = self.low.get_mut(v).unwrap();
                    *lv = (*lv).min(iw);
                }
            }
            if self.low[v] == self.index[v] {
                let mut scc = Vec::new();
                while let Some(w) = self.stack.pop() {
                    self.on_stack.remove(w);
                    scc.push(w.to_string());
                    if w == v {
                        break;
                    }
                }
                if scc.len() > 1 {
                    scc.sort();
                    self.out.push(scc);
                }
            }
        }
    }
    let mut walk = Walk {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !walk.index.contains_key(v.as_str()) {
            walk.visit(v);
        }
    }
    walk.out.sort();
    walk.out
}

/// One cycle inside the circle `scc` of `edges`, from its first module back to it (by breadth
/// first: the shortest).
fn one_cycle(edges: &BTreeMap<String, BTreeSet<String>>, scc: &[String]) -> Vec<String> {
    let inside: BTreeSet<&str> = scc.iter().map(String::as_str).collect();
    let start = scc[0].as_str();
    let mut from: BTreeMap<&str, &str> = BTreeMap::new();
    let mut queue = std::collections::VecDeque::from([start]);
    while let Some(v) = queue.pop_front() {
        for w in edges.get(v).into_iter().flatten().map(String::as_str) {
            if !inside.contains(w) {
                continue;
            }
            if w == start {
                let mut path = vec![v.to_string()];
                let mut at = v;
                while at != start {
                    at = from[at];
                    path.push(at.to_string());
                }
                path.reverse();
                path.push(start.to_string());
                return path;
            }
            if !from.contains_key(w) {
                from.insert(w, v);
                queue.push_back(w);
            }
        }
    }
    scc.to_vec()
}

#[test]
fn no_source_files_import_each_other_in_a_circle() {
    let mut found = Vec::new();
    let mut counted = 0;
    for r in ROOTS {
        let dir = root().join(r);
        let edges = imports(&dir);
        counted += edges.values().map(BTreeSet::len).sum::<usize>();
        for scc in circles(&edges) {
            let cycle = one_cycle(&edges, &scc);
            found.push(format!("{r}: {}", cycle.join(" -> ")));
        }
    }
    assert!(
        counted > 100,
        "only {counted} imports found: the scan is broken"
    );
    assert!(
        found.is_empty(),
        "files that import each other, directly or round a circle:\n{}",
        found.join("\n")
    );
}

#[test]
fn the_circle_finder_sees_circles_of_any_length() {
    let graph = |pairs: &[(&str, &str)]| {
        let mut g: BTreeMap<String, BTreeSet<String>> = BTreeMap::new();
        for (a, b) in pairs {
            g.entry(a.to_string()).or_default().insert(b.to_string());
            g.entry(b.to_string()).or_default();
        }
        g
    };
    let three = graph(&[("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")]);
    assert_eq!(circles(&three), [["a", "b", "c"]]);
    assert_eq!(one_cycle(&three, &circles(&three)[0]), ["a", "b", "c", "a"]);
    let two = graph(&[("x", "y"), ("y", "x")]);
    assert_eq!(one_cycle(&two, &circles(&two)[0]), ["x", "y", "x"]);
    let chain = graph(&[("a", "b"), ("b", "c"), ("a", "c")]);
    assert!(circles(&chain).is_empty());
}

#[test]
fn the_scan_sees_each_kind_of_path() {
    let code = "use crate::{a, b::c};\nuse super::d::E;\nfn f() { g::h(); x::crate::no(); crate::m!(); $crate::n(); }\n";
    assert_eq!(paths_after(code, "crate::"), ["a", "b::c"]);
    assert_eq!(paths_after(code, "super::"), ["d::E"]);
    let modules: BTreeSet<String> = ["", "a", "a::d", "b"].map(String::from).into();
    assert_eq!(resolve("a", "d::E", &modules).as_deref(), Some("a::d"));
    assert_eq!(resolve("", "b::c", &modules).as_deref(), Some("b"));
    assert_eq!(parent("a::d"), "a");
    let inline = "use super::x;\nmod imp {\n    use super::Pair;\n}\nfn g() {}\n";
    let depth = inline_depth(inline);
    let at: Vec<u8> = paths_after_at(inline, "super::")
        .iter()
        .map(|(at, _)| depth[*at])
        .collect();
    assert_eq!(at, [0, 1]);
    assert_eq!(depth[inline.find("fn g").unwrap()], 0);
}

#[test]
fn every_source_file_is_in_the_architecture_page() {
    let page = std::fs::read_to_string(root().join("docs/architecture.md")).unwrap();
    let mut missing = Vec::new();
    for r in ROOTS {
        let mut files = Vec::new();
        rust_files(&root().join(r), &mut files);
        for f in files {
            let rel = f.strip_prefix(root()).unwrap().display().to_string();
            if !page.contains(&format!("`{rel}`")) {
                missing.push(rel);
            }
        }
    }
    assert!(
        missing.is_empty(),
        "docs/architecture.md does not say what these files hold:\n{}",
        missing.join("\n")
    );
}

#[test]
fn every_source_file_says_what_it_owns() {
    let mut silent = Vec::new();
    for r in ROOTS
        .iter()
        .copied()
        .chain(["tests", "benches", "driver/tests", "driver/benches"])
    {
        let mut files = Vec::new();
        rust_files(&root().join(r), &mut files);
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            let first = text.lines().next().unwrap_or("");
            if !first.starts_with("//!") {
                silent.push(f.display().to_string());
            }
        }
    }
    assert!(
        silent.is_empty(),
        "files without an opening //! comment:\n{}",
        silent.join("\n")
    );
}
