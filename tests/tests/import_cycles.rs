//! No file-level import cycles in any crate (issue 16 item 1): within a crate's `src/`, a file
//! that names `crate::a` depends on module `a`'s file (or `crate::a::b` on `a/b.rs` when that
//! is a file); comment lines and `#[cfg(test)]` modules at the end of a file do not count. The
//! dependency graph between the files must have no cycle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Module path (`a`, `a::b`) → the source text of its file, outside comments and tests.
fn modules(src: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).expect("read src dir") {
            let p = e.expect("dir entry").path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().and_then(|x| x.to_str()) != Some("rs") {
                continue;
            }
            let rel = p.strip_prefix(src).expect("under src").with_extension("");
            let mut name = rel.to_string_lossy().replace('/', "::");
            name = name.trim_end_matches("::mod").to_string();
            if name == "main" || name == "lib" {
                name = "crate".into();
            }
            let text = std::fs::read_to_string(&p).expect("read source");
            out.insert(name, code_of(&text));
        }
    }
    out
}

/// A file's text without its comment lines and its trailing `#[cfg(test)]` module.
fn code_of(text: &str) -> String {
    let code = text.split("#[cfg(test)]").next().unwrap_or("");
    let lines: Vec<&str> = code
        .lines()
        .filter(|l| !l.trim_start().starts_with("//"))
        .collect();
    lines.join("\n")
}

/// Edges file → files it names through `crate::`.
fn edges(mods: &BTreeMap<String, String>) -> BTreeMap<&str, BTreeSet<&str>> {
    let mut g: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for (name, code) in mods {
        let deps = g.entry(name.as_str()).or_default();
        for (i, _) in code.match_indices("crate::") {
            let rest = &code[i + 7..];
            let path: String = rest
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_' || *c == ':')
                .collect();
            let parts: Vec<&str> = path.split("::").filter(|s| !s.is_empty()).collect();
            // the longest prefix that is a file of the crate
            let target = (1..=parts.len().min(2))
                .rev()
                .map(|k| parts[..k].join("::"))
                .find_map(|p| mods.get_key_value(&p).map(|(k, _)| k.as_str()));
            if let Some(t) = target {
                if t != name && !name.starts_with(&format!("{t}::")) {
                    deps.insert(t);
                }
            }
        }
    }
    g
}

/// A cycle of the graph, if any (depth-first search with colours).
fn find_cycle<'a>(g: &BTreeMap<&'a str, BTreeSet<&'a str>>) -> Option<Vec<&'a str>> {
    fn visit<'a>(
        n: &'a str,
        g: &BTreeMap<&'a str, BTreeSet<&'a str>>,
        state: &mut BTreeMap<&'a str, u8>,
        path: &mut Vec<&'a str>,
    ) -> Option<Vec<&'a str>> {
        state.insert(n, 1);
        path.push(n);
        for &m in g.get(n).into_iter().flatten() {
            match state.get(m).copied().unwrap_or(0) {
                1 => {
                    let at = path.iter().position(|&p| p == m).unwrap_or(0);
                    let mut c = path[at..].to_vec();
                    c.push(m);
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(m, g, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(n, 2);
        None
    }
    let mut state = BTreeMap::new();
    for &n in g.keys() {
        if state.get(n).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(n, g, &mut state, &mut Vec::new()) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn no_crate_has_a_file_level_import_cycle() {
    let root = tests::root();
    let crates = [
        "proto",
        "coupler",
        "particles",
        "ns-solver",
        "md-solver",
        "dpd-solver",
        "tests",
    ];
    for c in crates {
        let mods = modules(&root.join(c).join("src"));
        assert!(!mods.is_empty(), "{c}: no sources found");
        if let Some(cycle) = find_cycle(&edges(&mods)) {
            panic!("{c}: file-level import cycle {}", cycle.join(" → "));
        }
    }
}

#[test]
fn the_check_finds_a_cycle() {
    let files = |c: &str| -> BTreeMap<String, String> {
        [
            ("a", "use crate::b::X;"),
            ("b", "fn f() { crate::c::g() }"),
            ("c", c),
            ("d", "use crate::a::Y;"),
        ]
        .into_iter()
        .map(|(n, t)| (n.to_string(), code_of(t)))
        .collect()
    };
    let closed = files("use crate::a::Y;");
    assert_eq!(find_cycle(&edges(&closed)), Some(vec!["a", "b", "c", "a"]));
    let tested = "fn g() {}\n#[cfg(test)]\nmod tests { use crate::a::Y; }";
    for c in ["// crate::a only in a comment\nfn g() {}", tested] {
        assert_eq!(find_cycle(&edges(&files(c))), None, "{c}");
    }
}
