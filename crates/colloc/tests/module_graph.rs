//! No import cycle inside colloc: the file-level graph of `src/` — which file uses an item
//! defined in which — is acyclic, unit tests included.
//!
//! Edges come from every path in code (comments and string literals stripped; `mod x;`
//! declarations are not edges) that starts with `crate::`, `super::`, `self::` or a child
//! module of the file, resolved to the file that defines the item: the longest module prefix,
//! then through `pub use` re-exports (explicit and glob) to the defining module. Code from the
//! first `#[cfg(test)]` on is the file's inline `mod tests`. At `1603d67` (before the
//! restructure) it finds `problem → condensed → problem`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Module = Vec<String>;

struct File {
    /// Code outside and inside the inline test module.
    code: [String; 2],
    defs: BTreeSet<String>,
    reexports: BTreeMap<String, Vec<String>>,
    globs: Vec<Vec<String>>,
    children: BTreeSet<String>,
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Code without comments and with empty string literals, split at the first `#[cfg(test)]`.
fn strip(text: &str) -> [String; 2] {
    let mut out = [String::new(), String::new()];
    let mut part = 0;
    for line in text.lines() {
        if line.trim_start().starts_with("#[cfg(test)]") {
            part = 1;
        }
        let mut s = String::new();
        let mut chars = line.chars().peekable();
        let mut in_str = false;
        while let Some(c) = chars.next() {
            if in_str {
                if c == '\\' {
                    chars.next();
                } else if c == '"' {
                    in_str = false;
                    s.push('"');
                }
            } else if c == '"' {
                in_str = true;
                s.push('"');
            } else if c == '/' && chars.peek() == Some(&'/') {
                break;
            } else {
                s.push(c);
            }
        }
        out[part].push_str(&s);
        out[part].push('\n');
    }
    out
}

/// Identifiers following `keyword` (e.g. `struct`, `mod`).
fn after_keyword(code: &str, keyword: &str) -> Vec<String> {
    let mut v = vec![];
    let words: Vec<&str> = code.split(|c: char| !is_ident(c)).filter(|w| !w.is_empty()).collect();
    for w in words.windows(2) {
        if w[0] == keyword {
            v.push(w[1].to_string());
        }
    }
    v
}

/// The `use` trees of `code` flattened to paths, with whether each is a `pub` re-export.
fn use_paths(code: &str) -> Vec<(bool, Vec<String>)> {
    let mut out = vec![];
    let mut rest = code;
    while let Some(i) = rest.find("use ") {
        let before = &rest[..i];
        let boundary = before.chars().last().is_none_or(|c| !is_ident(c));
        let Some(end) = rest[i..].find(';') else { break };
        let tree: String = rest[i + 4..i + end].chars().filter(|c| !c.is_whitespace()).collect();
        let public = before.trim_end().ends_with("pub") || before.trim_end().ends_with("pub(crate)");
        if boundary {
            flatten("", &tree, &mut |p| out.push((public, p)));
        }
        rest = &rest[i + end..];
    }
    out
}

fn flatten(prefix: &str, tree: &str, out: &mut dyn FnMut(Vec<String>)) {
    if let Some(open) = tree.find('{') {
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        let (mut depth, mut start) = (0, 0);
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    flatten(&format!("{prefix}{}", &tree[..open]), &inner[start..i], out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        if start < inner.len() {
            flatten(&format!("{prefix}{}", &tree[..open]), &inner[start..], out);
        }
    } else if !tree.is_empty() {
        let path = format!("{prefix}{}", tree.split("as").next().unwrap_or(tree));
        out(path.split("::").filter(|s| !s.is_empty()).map(String::from).collect());
    }
}

/// Paths in code starting with `crate`, `super`, `self` or one of `children`.
fn inline_paths(code: &str, children: &BTreeSet<String>) -> Vec<Vec<String>> {
    let mut out = vec![];
    let chars: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        if is_ident(chars[i]) && (i == 0 || !is_ident(chars[i - 1]) && chars[i - 1] != ':') {
            let mut segs = vec![];
            let mut j = i;
            loop {
                let s = j;
                while j < chars.len() && is_ident(chars[j]) {
                    j += 1;
                }
                segs.push(chars[s..j].iter().collect::<String>());
                if j + 2 < chars.len() && chars[j] == ':' && chars[j + 1] == ':' && is_ident(chars[j + 2]) {
                    j += 2;
                } else {
                    break;
                }
            }
            let head = segs[0].as_str();
            if segs.len() > 1 && (["crate", "super", "self"].contains(&head) || children.contains(head)) {
                out.push(segs);
            }
            i = j;
        } else {
            i += 1;
        }
    }
    out
}

fn absolute(at: &Module, segs: &[String], children: &BTreeSet<String>) -> Module {
    match segs[0].as_str() {
        "crate" => segs[1..].to_vec(),
        "super" | "self" => {
            let mut base = at.clone();
            let mut k = 0;
            while k < segs.len() && (segs[k] == "super" || segs[k] == "self") {
                if segs[k] == "super" {
                    base.pop();
                }
                k += 1;
            }
            base.extend_from_slice(&segs[k..]);
            base
        }
        c if children.contains(c) => [at.as_slice(), segs].concat(),
        _ => vec![],
    }
}

fn resolve(files: &BTreeMap<Module, File>, path: &[String], depth: usize) -> Module {
    let i = (0..=path.len()).rev().find(|&i| files.contains_key(&path[..i])).unwrap_or(0);
    let (module, rest) = (path[..i].to_vec(), &path[i..]);
    let f = &files[&module];
    if rest.is_empty() || depth > 8 || f.defs.contains(&rest[0]) {
        return module;
    }
    if let Some(target) = f.reexports.get(&rest[0]) {
        let to = [absolute(&module, target, &f.children), rest[1..].to_vec()].concat();
        return resolve(files, &to, depth + 1);
    }
    for g in &f.globs {
        let base = absolute(&module, g, &f.children);
        let r = resolve(files, &[base.clone(), rest.to_vec()].concat(), depth + 1);
        if r != base || files.get(&r).is_some_and(|f| f.defs.contains(&rest[0])) {
            return r;
        }
    }
    module
}

#[test]
fn no_import_cycle() {
    // `MODULE_GRAPH_SRC=dir` checks another tree (e.g. an older commit's `src/`)
    let src = std::env::var_os("MODULE_GRAPH_SRC")
        .map(std::path::PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    let mut files = BTreeMap::new();
    let mut stack = vec![src.clone()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == "rs") {
                let rel = p.strip_prefix(&src).unwrap().with_extension("");
                let mut m: Module = rel.iter().map(|s| s.to_string_lossy().into_owned()).collect();
                if m == ["lib"] || m.last().is_some_and(|l| l == "mod") {
                    m.pop();
                }
                let code = strip(&std::fs::read_to_string(&p).unwrap());
                let all = format!("{}{}", code[0], code[1]);
                let mut defs = BTreeSet::new();
                for k in ["struct", "enum", "trait", "fn", "type", "const", "static", "mod"] {
                    defs.extend(after_keyword(&code[0], k));
                }
                let children: BTreeSet<String> = all
                    .lines()
                    .filter(|l| l.trim_end().ends_with(';'))
                    .flat_map(|l| after_keyword(l, "mod"))
                    .collect();
                let (mut reexports, mut globs) = (BTreeMap::new(), vec![]);
                for (public, path) in use_paths(&code[0]) {
                    if !public {
                        continue;
                    }
                    match path.last().map(String::as_str) {
                        Some("*") => globs.push(path[..path.len() - 1].to_vec()),
                        Some(name) => {
                            reexports.insert(name.to_string(), path.clone());
                        }
                        None => {}
                    }
                }
                files.insert(m, File { code, defs, reexports, globs, children });
            }
        }
    }
    let mut graph: BTreeMap<Module, BTreeSet<Module>> = BTreeMap::new();
    for (m, f) in &files {
        let tests = [m.clone(), vec!["tests".into()]].concat();
        for (part, at) in [(0, m), (1, &tests)] {
            let code = &f.code[part];
            let paths = use_paths(code).into_iter().map(|(_, p)| p).chain(inline_paths(code, &f.children));
            for p in paths {
                let p: Vec<String> = p.into_iter().filter(|s| s != "*").collect();
                if p.is_empty() {
                    continue;
                }
                let abs = absolute(at, &p, &f.children);
                if abs.is_empty() && !["crate", "super", "self"].contains(&p[0].as_str()) {
                    continue; // another crate
                }
                let target = resolve(&files, &abs, 0);
                if target != *m {
                    graph.entry(m.clone()).or_default().insert(target);
                }
            }
        }
    }
    let name = |m: &Module| ["crate".to_string()].iter().chain(m).cloned().collect::<Vec<_>>().join("::");
    for (m, to) in &graph {
        println!("{} -> {}", name(m), to.iter().map(name).collect::<Vec<_>>().join(", "));
    }
    // depth-first search for a back edge
    fn visit(
        m: &Module,
        graph: &BTreeMap<Module, BTreeSet<Module>>,
        state: &mut BTreeMap<Module, u8>,
        path: &mut Vec<Module>,
    ) -> Option<Vec<Module>> {
        state.insert(m.clone(), 1);
        path.push(m.clone());
        for t in graph.get(m).into_iter().flatten() {
            match state.get(t) {
                Some(1) => {
                    let i = path.iter().position(|p| p == t).unwrap_or(0);
                    return Some([&path[i..], std::slice::from_ref(t)].concat());
                }
                None => {
                    if let Some(c) = visit(t, graph, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(m.clone(), 2);
        None
    }
    let mut state = BTreeMap::new();
    assert!(files.len() > 10 && graph.len() > 10, "parsed too little: {} files", files.len());
    for m in files.keys() {
        if !state.contains_key(m) {
            if let Some(c) = visit(m, &graph, &mut state, &mut vec![]) {
                panic!("import cycle: {}", c.iter().map(name).collect::<Vec<_>>().join(" -> "));
            }
        }
    }
}
