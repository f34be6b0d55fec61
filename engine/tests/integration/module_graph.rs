//! The engine's modules import one way: no cycle among the top-level modules of `engine/src`,
//! and none among the modules inside `render/`. Read from the sources: every `crate::…`,
//! `super::…` and `self::…` path in code (comments, doc links and the `#[cfg(test)]` module at
//! the end of a file are not code the engine is built from), resolved to the module it names.
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// Where an edge was seen, for the failure message.
type Edges = BTreeMap<String, BTreeMap<String, String>>;

fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    let mut paths: Vec<PathBuf> = entries.filter_map(|e| e.ok().map(|e| e.path())).collect();
    paths.sort();
    for path in paths {
        if path.is_dir() {
            sources(&path, out);
        } else if path.extension().is_some_and(|e| e == "rs") {
            out.push(path);
        }
    }
}

/// The module a file defines: `render/mod.rs` → `[render]`, `render/passes/sky.rs` →
/// `[render, passes, sky]`.
fn module_of(src: &Path, file: &Path) -> Vec<String> {
    let rel = file.strip_prefix(src).unwrap_or(file).with_extension("");
    let mut parts: Vec<String> = rel
        .components()
        .map(|c| c.as_os_str().to_string_lossy().into_owned())
        .collect();
    if parts.last().is_some_and(|p| p == "mod" || p == "lib") {
        parts.pop();
    }
    parts
}

/// The file's code: comments cut, and the test module that ends a file dropped.
fn code_of(text: &str) -> Vec<(usize, String)> {
    let mut lines = Vec::new();
    let all: Vec<&str> = text.lines().collect();
    for (i, line) in all.iter().enumerate() {
        let trimmed = line.trim_start();
        if trimmed.starts_with("#[cfg(test)]")
            && all
                .get(i + 1)
                .is_some_and(|next| next.trim_start().starts_with("mod "))
        {
            break;
        }
        let code = line.find("//").map_or(*line, |at| &line[..at]);
        lines.push((i + 1, code.to_owned()));
    }
    lines
}

/// Every path in `code` that starts with `crate`, `super` or `self`, with brace groups
/// expanded one level (`crate::{a::X, b}` gives `crate::a::X` and `crate::b`).
fn paths_in(code: &str) -> Vec<Vec<String>> {
    let bytes: Vec<char> = code.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let starts_word = i == 0 || !(bytes[i - 1].is_alphanumeric() || bytes[i - 1] == '_');
        if !starts_word {
            i += 1;
            continue;
        }
        let rest: String = bytes[i..].iter().collect();
        let Some(root) = ["crate::", "super::", "self::"]
            .into_iter()
            .find(|r| rest.starts_with(r))
        else {
            i += 1;
            continue;
        };
        let mut prefix = vec![root.trim_end_matches("::").to_owned()];
        let mut j = i + root.len();
        loop {
            let start = j;
            while j < bytes.len() && (bytes[j].is_alphanumeric() || bytes[j] == '_') {
                j += 1;
            }
            if j > start {
                prefix.push(bytes[start..j].iter().collect());
                if bytes.get(j) == Some(&':') && bytes.get(j + 1) == Some(&':') {
                    j += 2;
                    continue;
                }
                out.push(prefix.clone());
                break;
            }
            if bytes.get(j) == Some(&'{') {
                // One item per top-level comma inside the braces.
                let mut depth = 0;
                let mut item = String::new();
                let mut items = Vec::new();
                while j < bytes.len() {
                    let c = bytes[j];
                    j += 1;
                    match c {
                        '{' if depth == 0 => depth = 1,
                        '{' => {
                            depth += 1;
                            item.push(c);
                        }
                        '}' if depth == 1 => {
                            items.push(std::mem::take(&mut item));
                            break;
                        }
                        '}' => {
                            depth -= 1;
                            item.push(c);
                        }
                        ',' if depth == 1 => items.push(std::mem::take(&mut item)),
                        _ => item.push(c),
                    }
                }
                for item in items {
                    let mut path = prefix.clone();
                    path.extend(
                        item.trim()
                            .split("::")
                            .map(|s| {
                                s.chars()
                                    .take_while(|c| c.is_alphanumeric() || *c == '_')
                                    .collect::<String>()
                            })
                            .take_while(|s| !s.is_empty()),
                    );
                    if path.len() > prefix.len() {
                        out.push(path);
                    }
                }
            } else if prefix.len() > 1 {
                out.push(prefix.clone());
            }
            break;
        }
        i = j.max(i + 1);
    }
    out
}

/// The absolute module path `path` names from inside module `module` (a file's own module).
fn resolve(module: &[String], path: &[String]) -> Option<Vec<String>> {
    let mut at: Vec<String> = module.to_vec();
    let mut rest = path;
    match rest.first().map(String::as_str) {
        Some("crate") => {
            at.clear();
            rest = &rest[1..];
        }
        Some("self") => rest = &rest[1..],
        Some("super") => {
            while rest.first().is_some_and(|p| p == "super") {
                at.pop()?;
                rest = &rest[1..];
            }
        }
        _ => return None,
    }
    at.extend(rest.iter().cloned());
    Some(at)
}

/// The strongly connected components of more than one module (Tarjan).
fn cycles(edges: &Edges) -> Vec<Vec<String>> {
    struct State<'a> {
        edges: &'a Edges,
        index: BTreeMap<&'a str, usize>,
        low: BTreeMap<&'a str, usize>,
        stack: Vec<&'a str>,
        on_stack: BTreeSet<&'a str>,
        found: Vec<Vec<String>>,
    }
    fn visit<'a>(s: &mut State<'a>, v: &'a str) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        s.on_stack.insert(v);
        if let Some(targets) = s.edges.get(v) {
            for w in targets.keys() {
                let w = w.as_str();
                if !s.index.contains_key(w) {
                    visit(s, w);
                    let low = s.low[v].min(s.low[w]);
                    s.low.insert(v, low);
                } else if s.on_stack.contains(w) {
                    let low = s.low[v].min(s.index[w]);
                    s.low.insert(v, low);
                }
            }
        }
        if s.low[v] == s.index[v] {
            let mut component = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on_stack.remove(w);
                component.push(w.to_owned());
                if w == v {
                    break;
                }
            }
            if component.len() > 1 {
                component.sort();
                s.found.push(component);
            }
        }
    }
    let mut s = State {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on_stack: BTreeSet::new(),
        found: Vec::new(),
    };
    let nodes: Vec<&str> = edges.keys().map(String::as_str).collect();
    for v in nodes {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    s.found
}

fn describe(edges: &Edges, component: &[String]) -> String {
    let mut lines = Vec::new();
    for from in component {
        for (to, at) in edges.get(from).into_iter().flatten() {
            if component.contains(to) {
                lines.push(format!("  {from} -> {to} ({at})"));
            }
        }
    }
    lines.join("\n")
}

/// The import graphs: between top-level modules, and between the modules inside `render/`.
fn graphs() -> (Edges, Edges) {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut files = Vec::new();
    sources(&src, &mut files);
    assert!(
        files.len() > 50,
        "found the engine's sources in {}",
        src.display()
    );
    let top_modules: BTreeSet<String> = files
        .iter()
        .filter_map(|f| module_of(&src, f).first().cloned())
        .collect();
    let render_modules: BTreeSet<String> = files
        .iter()
        .map(|f| module_of(&src, f))
        .filter(|m| m.len() >= 2 && m[0] == "render")
        .map(|m| m[1].clone())
        .collect();
    let (mut top, mut render) = (Edges::new(), Edges::new());
    for file in &files {
        let module = module_of(&src, file);
        let Some(first) = module.first() else {
            continue;
        };
        if first == "bin" || file.file_name().is_some_and(|n| n == "tests.rs") {
            continue;
        }
        let text = std::fs::read_to_string(file).unwrap_or_default();
        let rel = file
            .strip_prefix(&src)
            .unwrap_or(file)
            .display()
            .to_string();
        for (line, code) in code_of(&text) {
            for path in paths_in(&code) {
                let Some(target) = resolve(&module, &path) else {
                    continue;
                };
                let at = format!("{rel}:{line}");
                if let Some(to) = target
                    .first()
                    .filter(|t| top_modules.contains(*t) && *t != first)
                {
                    top.entry(first.clone())
                        .or_default()
                        .entry(to.clone())
                        .or_insert(at.clone());
                }
                // Inside render: from a submodule's file to another submodule (render/mod.rs
                // only declares and re-exports its children).
                if first == "render" && module.len() >= 2 && target.len() >= 2 {
                    let (from, to) = (&module[1], &target[1]);
                    if target[0] == "render" && from != to && render_modules.contains(to) {
                        render
                            .entry(from.clone())
                            .or_default()
                            .entry(to.clone())
                            .or_insert(at);
                    }
                }
            }
        }
    }
    (top, render)
}

#[test]
fn paths_are_read_through_brace_groups_and_supers() {
    let paths = paths_in("use crate::{app::App, render::{Mesh, Material}}; super::super::x::y();");
    let as_text: Vec<String> = paths.iter().map(|p| p.join("::")).collect();
    assert_eq!(
        as_text,
        ["crate::app::App", "crate::render", "super::super::x::y"],
        "one path per group item, nested groups by their first module"
    );
    let module = ["render".to_owned(), "passes".to_owned(), "sky".to_owned()];
    assert_eq!(
        resolve(&module, &paths[2]).map(|p| p.join("::")),
        Some("render::x::y".to_owned())
    );
    let mut edges = Edges::new();
    edges
        .entry("a".into())
        .or_default()
        .insert("b".into(), "x".into());
    edges
        .entry("b".into())
        .or_default()
        .insert("a".into(), "y".into());
    edges
        .entry("c".into())
        .or_default()
        .insert("a".into(), "z".into());
    assert_eq!(cycles(&edges), [vec!["a".to_owned(), "b".to_owned()]]);
}

#[test]
fn engine_modules_import_one_way() {
    let (top, render) = graphs();
    assert!(
        top.get("render").is_some_and(|t| t.contains_key("assets")),
        "the graph sees render's imports of assets: {top:?}"
    );
    let mut failures = Vec::new();
    for component in cycles(&top) {
        failures.push(format!(
            "top-level modules {component:?} import each other:\n{}",
            describe(&top, &component)
        ));
    }
    for component in cycles(&render) {
        failures.push(format!(
            "render's modules {component:?} import each other:\n{}",
            describe(&render, &component)
        ));
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
