//! The library's layers (docs/design.md, "Layers"), read from the source:
//! which top-level module of `src/` names which (`crate::x`, or `super::`
//! paths that leave a module's folder).
//!
//! - no cycle among the top-level modules;
//! - `stage` (the executables' work: files, progress, pictures) is imported by
//!   no library module, and `plot` only by `stage`: no physics module draws;
//! - `io` (schemas, records, run directories) and `config` sit below the
//!   physics: they import neither physics, `plot` nor `stage`.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Graph = BTreeMap<String, BTreeSet<String>>;

fn rust_files(dir: &Path, out: &mut Vec<std::path::PathBuf>) {
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            rust_files(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

/// The source without its unit-test modules (a test may use anything).
fn without_tests(text: &str) -> &str {
    text.find("#[cfg(test)]\nmod tests").map(|i| &text[..i]).unwrap_or(text)
}

fn module_graph(src: &Path) -> Graph {
    let mut modules = BTreeSet::new();
    for e in std::fs::read_dir(src).unwrap() {
        let p = e.unwrap().path();
        let name = p.file_stem().unwrap().to_str().unwrap().to_string();
        if name != "lib" && (p.is_dir() || p.extension().is_some_and(|x| x == "rs")) {
            modules.insert(name);
        }
    }
    let mut g = Graph::new();
    for m in &modules {
        let mut files = vec![];
        let dir = src.join(m);
        if dir.is_dir() {
            rust_files(&dir, &mut files);
        } else {
            files.push(src.join(format!("{m}.rs")));
        }
        let deps = g.entry(m.clone()).or_default();
        for f in files {
            let text = std::fs::read_to_string(&f).unwrap();
            let text = without_tests(&text);
            // depth of the file below the module's folder, for `super::` paths
            let depth = f.strip_prefix(src).unwrap().components().count() - 1 - usize::from(f.file_name().is_some_and(|n| n == "mod.rs"));
            for (i, _) in text.match_indices("crate::") {
                let name: String = text[i + 7..].chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
                if &name != m && modules.contains(&name) {
                    deps.insert(name);
                }
            }
            for (i, _) in text.match_indices("super::") {
                // count the chain of `super::`; a chain longer than the depth leaves the module
                if text[..i].ends_with("super::") {
                    continue;
                }
                let mut ups = 0;
                let mut rest = &text[i..];
                while let Some(r) = rest.strip_prefix("super::") {
                    ups += 1;
                    rest = r;
                }
                if ups > depth {
                    let name: String = rest.chars().take_while(|c| c.is_ascii_alphanumeric() || *c == '_').collect();
                    if &name != m && modules.contains(&name) {
                        deps.insert(name);
                    }
                }
            }
        }
    }
    g
}

/// A cycle of the graph, if there is one (depth-first search).
fn find_cycle(g: &Graph) -> Option<Vec<String>> {
    fn visit(v: &str, g: &Graph, state: &mut BTreeMap<String, u8>, path: &mut Vec<String>) -> Option<Vec<String>> {
        state.insert(v.to_string(), 1);
        path.push(v.to_string());
        for w in g.get(v).into_iter().flatten() {
            match state.get(w.as_str()).copied().unwrap_or(0) {
                1 => {
                    let start = path.iter().position(|p| p == w).unwrap();
                    let mut c = path[start..].to_vec();
                    c.push(w.clone());
                    return Some(c);
                }
                0 => {
                    if let Some(c) = visit(w, g, state, path) {
                        return Some(c);
                    }
                }
                _ => {}
            }
        }
        path.pop();
        state.insert(v.to_string(), 2);
        None
    }
    let mut state = BTreeMap::new();
    for v in g.keys() {
        if state.get(v.as_str()).copied().unwrap_or(0) == 0 {
            if let Some(c) = visit(v, g, &mut state, &mut vec![]) {
                return Some(c);
            }
        }
    }
    None
}

#[test]
fn the_cycle_finder_finds_a_planted_cycle() {
    let mut g = Graph::new();
    for (a, b) in [("config", "io"), ("io", "plot"), ("plot", "config"), ("stage", "plot")] {
        g.entry(a.into()).or_default().insert(b.into());
    }
    let c = find_cycle(&g).expect("a cycle");
    assert_eq!(c.first(), c.last());
    assert_eq!(c.len(), 4);
    g.get_mut("plot").unwrap().clear();
    assert_eq!(find_cycle(&g), None);
}

#[test]
fn the_library_modules_form_layers() {
    let g = module_graph(&Path::new(env!("CARGO_MANIFEST_DIR")).join("src"));
    assert!(g.len() > 15 && g["stage"].contains("entry") && g["entry"].contains("dem"), "the reader sees the imports: {g:?}");
    assert_eq!(find_cycle(&g), None, "an import cycle among the top-level modules");
    for (m, deps) in &g {
        if m != "stage" {
            assert!(!deps.contains("stage"), "{m} imports stage");
        }
        if m != "stage" && m != "plot" {
            assert!(!deps.contains("plot"), "{m} draws (imports plot); pictures are drawn by stage");
        }
    }
    let low: BTreeSet<&str> = ["config", "error", "geometry", "time", "constants"].into();
    for m in ["io", "config"] {
        let above: Vec<&String> = g[m].iter().filter(|d| !low.contains(d.as_str())).collect();
        assert!(above.is_empty(), "{m} imports {above:?}");
    }
}
