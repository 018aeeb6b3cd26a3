//! Architecture checks on the library's source, read as text (std only, no compiler involved).
//!
//! The library is meant to be a one-way data flow, scene -> engine -> protocol -> measurement (stress) -> response
//! -> outputs (elastic fits, files, studies, benchmarks): a scene is built, the engine steps it, a protocol drives it
//! to equilibrium, the stress measurement reads the settled layer, the response layer turns measurements into
//! response functions, and the outputs only consume. Two properties keep that flow one-way; both are checked over
//! `src/**/*.rs` minus the binary (`src/main.rs`, `src/cli/**`, `src/bin/**`):
//!
//! 1. **No import cycle between files.** Every `use crate::...` / `super::...` / `self::...` path (nested braces,
//!    `self`, `as`, globs, `pub use` re-exports included), every inline `crate::a::b::Item` / `$crate::...` path,
//!    and every path through a declared child module or a `use`d name is resolved to the file defining the longest
//!    module prefix it names (`crate::Item` alone is `lib.rs`). `mod x;` declarations are not edges; comments,
//!    string literals and `#[cfg(test)] mod ... { }` blocks are ignored. A parent `mod.rs` re-exporting a child that
//!    uses the parent's items is a cycle too. Each cycle is reported as `a.rs -> b.rs -> a.rs` with the paths behind
//!    its edges.
//! 2. **Folder layering.** [`LAYERS`] ranks top-level folders (or flat `name.rs` files) from lowest to highest; a
//!    file may only reference files of its own rank or lower. Names not in the table (e.g. `lib.rs`) are exempt.
//!    Violations fail the test when [`ENFORCE_LAYERS`] is set, or the env var `ARCH_ENFORCE_LAYERS` (`1`/`0`)
//!    says so; otherwise they are only printed.
//!
//! The checker itself is tested on small fake trees at the bottom of this file, so it is known to be able to fail.

use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::path::Path;
use std::{env, fs};

/// Top-level library folders (or flat `name.rs` files), lowest layer first.
const LAYERS: &[&str] = &["elastic", "engine", "scene", "stress", "protocol", "response", "io", "study", "bench"];

/// Whether a layering violation fails the test; the env var `ARCH_ENFORCE_LAYERS` (`0` or `1`) overrides it.
const ENFORCE_LAYERS: bool = true;

/// File-level dependency graph: file -> (referenced file -> first path text that referenced it). Paths are
/// relative to `src/` with `/` separators.
type Graph = BTreeMap<String, BTreeMap<String, String>>;

/// Replaces comments, string and char literals by spaces (newlines kept), leaving lifetimes alone.
fn strip(src: &str) -> String {
    let c: Vec<char> = src.chars().collect();
    let at = |i: usize| c.get(i).copied().unwrap_or('\0');
    let find = |from: usize, pat: &[char]| (from..c.len()).find(|&j| c[j..].starts_with(pat)).unwrap_or(c.len());
    let word = |i: usize| i > 0 && (c[i - 1].is_alphanumeric() || c[i - 1] == '_');
    let (mut out, mut i) = (String::with_capacity(src.len()), 0);
    while i < c.len() {
        let start = i;
        let hashes = c[i + 1..].iter().take_while(|&&ch| ch == '#').count();
        if c[i] == '/' && at(i + 1) == '/' {
            i = find(i, &['\n']);
        } else if c[i] == '/' && at(i + 1) == '*' {
            let mut depth = 0;
            while i < c.len() {
                depth += i32::from(c[i..].starts_with(&['/', '*'])) - i32::from(c[i..].starts_with(&['*', '/']));
                i += if c[i..].starts_with(&['/', '*']) || c[i..].starts_with(&['*', '/']) { 2 } else { 1 };
                if depth == 0 {
                    break;
                }
            }
        } else if c[i] == 'r' && at(i + 1 + hashes) == '"' && (!word(i) || (c[i - 1] == 'b' && !word(i - 1))) {
            let close: Vec<char> = std::iter::once('"').chain(std::iter::repeat_n('#', hashes)).collect();
            i = find(i + hashes + 2, &close) + close.len();
        } else if c[i] == '"' {
            i += 1;
            while i < c.len() && c[i] != '"' {
                i += if c[i] == '\\' { 2 } else { 1 };
            }
            i += 1;
        } else if c[i] == '\'' && at(i + 1) == '\\' {
            i = find(i + 3, &['\'']) + 1;
        } else if c[i] == '\'' && at(i + 2) == '\'' && at(i + 1) != '\'' {
            i += 3;
        } else {
            out.push(c[i]);
            i += 1;
            continue;
        }
        out.extend(c[start..i.min(c.len())].iter().map(|&ch| if ch == '\n' { '\n' } else { ' ' }));
    }
    out
}

/// Splits stripped source into identifier (`$crate` included), `::` and single-character tokens.
fn tokens(src: &str) -> Vec<String> {
    let c: Vec<char> = src.chars().collect();
    let ident = |ch: char| ch.is_alphanumeric() || ch == '_';
    let (mut out, mut i) = (Vec::new(), 0);
    while i < c.len() {
        let start = i;
        if c[i].is_whitespace() {
            i += 1;
            continue;
        } else if ident(c[i]) || (c[i] == '$' && c.get(i + 1).is_some_and(|&ch| ident(ch))) {
            i += 1;
            while i < c.len() && ident(c[i]) {
                i += 1;
            }
        } else if c[i] == ':' && c.get(i + 1) == Some(&':') {
            i += 2;
        } else {
            i += 1;
        }
        out.push(c[start..i].iter().collect());
    }
    out
}

/// Drops every `#[cfg(test)] mod name { ... }` block from the token stream.
fn drop_test_modules(toks: Vec<String>) -> Vec<String> {
    const HEAD: [&str; 10] = ["#", "[", "cfg", "(", "test", ")", "]", "mod", "", "{"];
    let (mut out, mut i) = (Vec::new(), 0);
    while i < toks.len() {
        if toks.len() - i >= HEAD.len() && HEAD.iter().zip(&toks[i..]).all(|(h, t)| h.is_empty() || h == t) {
            let mut depth = 0;
            for (j, t) in toks.iter().enumerate().skip(i + HEAD.len() - 1) {
                depth += (t == "{") as i32 - (t == "}") as i32;
                if depth == 0 {
                    i = j + 1;
                    break;
                }
            }
            if depth != 0 {
                break;
            }
        } else {
            out.push(toks[i].clone());
            i += 1;
        }
    }
    out
}

fn is_ident(t: &str) -> bool {
    t.starts_with(|ch: char| ch.is_alphabetic() || ch == '_' || ch == '$')
}

/// Parses one use tree at `toks[pos..]` below `prefix`, pushing (full path, name it binds) pairs; returns the
/// position after the tree, or `None` if this is not a use tree (e.g. `+ use<'a>` precise capturing).
fn use_tree(toks: &[String], mut pos: usize, prefix: &[String], out: &mut Vec<(Vec<String>, String)>) -> Option<usize> {
    let mut path = prefix.to_vec();
    loop {
        let tok = toks.get(pos)?.as_str();
        if tok == "{" {
            pos += 1;
            while toks.get(pos)? != "}" {
                pos = use_tree(toks, pos, &path, out)?;
                if toks.get(pos)? == "," {
                    pos += 1;
                }
            }
            return Some(pos + 1);
        } else if tok == "*" {
            out.push((path, String::new()));
            return Some(pos + 1);
        } else if !is_ident(tok) {
            return None;
        }
        if tok != "self" || path.is_empty() {
            path.push(tok.to_string());
        }
        pos += 1;
        if toks.get(pos).is_some_and(|t| t == "::") {
            pos += 1;
            continue;
        }
        let mut name = path.last().cloned().unwrap_or_default();
        if toks.get(pos).is_some_and(|t| t == "as") {
            name = toks.get(pos + 1)?.clone();
            pos += 2;
        }
        out.push((path, name));
        return Some(pos);
    }
}

/// Module path of a file: `a/b.rs` and `a/b/mod.rs` are `[a, b]`, `lib.rs` is `[]`.
fn module_of(file: &str) -> Vec<String> {
    let stem = file.trim_end_matches(".rs").trim_end_matches("/mod");
    if stem == "lib" { Vec::new() } else { stem.split('/').map(String::from).collect() }
}

/// The file defining the longest module prefix of the absolute path `abs` (`lib.rs` if none).
fn locate(abs: &[String], files: &BTreeSet<String>) -> String {
    (1..=abs.len())
        .rev()
        .flat_map(|k| [format!("{}.rs", abs[..k].join("/")), format!("{}/mod.rs", abs[..k].join("/"))])
        .find(|f| files.contains(f))
        .unwrap_or_else(|| "lib.rs".to_string())
}

/// Referenced files of one library file, each with the first path text naming it.
fn references(file: &str, src: &str, files: &BTreeSet<String>) -> BTreeMap<String, String> {
    let toks = drop_test_modules(tokens(&strip(src)));
    let here = module_of(file);
    let children: BTreeSet<&str> =
        toks.windows(3).filter(|w| w[0] == "mod" && w[2] == ";").map(|w| w[1].as_str()).collect();
    let mut aliases: BTreeMap<String, Vec<String>> = BTreeMap::new();
    // Absolute module path of a path, if it starts inside this crate.
    let absolute = |segs: &[String], aliases: &BTreeMap<String, Vec<String>>| -> Option<Vec<String>> {
        let (mut abs, rest) = match segs.first()?.as_str() {
            "crate" | "$crate" => (Vec::new(), &segs[1..]),
            "self" => (here.clone(), &segs[1..]),
            "super" => (here.clone(), segs),
            name if children.contains(name) => (here.clone(), segs),
            name => (aliases.get(name)?.clone(), &segs[1..]),
        };
        let supers = rest.iter().take_while(|s| *s == "super").count();
        abs.truncate(abs.len().checked_sub(supers)?);
        abs.extend(rest[supers..].iter().cloned());
        Some(abs)
    };
    let mut refs = BTreeMap::new();
    let mut add = |abs: Vec<String>, text: &[String]| {
        let target = locate(&abs, files);
        if target != file {
            refs.entry(target).or_insert_with(|| text.join("::"));
        }
    };
    let mut i = 0;
    while i < toks.len() {
        let prev = if i == 0 { "" } else { toks[i - 1].as_str() };
        if toks[i] == "use" && prev != "::" {
            let mut trees = Vec::new();
            if let Some(end) = use_tree(&toks, i + 1, &[], &mut trees) {
                for (path, name) in trees {
                    if let Some(abs) = absolute(&path, &aliases) {
                        if !name.is_empty() && name != "_" {
                            aliases.insert(name, abs.clone());
                        }
                        add(abs, &path);
                    }
                }
                i = end;
                continue;
            }
        } else if is_ident(&toks[i]) && toks.get(i + 1).is_some_and(|t| t == "::") && !matches!(prev, "::" | "." | "in")
        {
            let mut segs = vec![toks[i].clone()];
            while toks.get(i + 1).is_some_and(|t| t == "::") && toks.get(i + 2).is_some_and(|t| is_ident(t)) {
                segs.push(toks[i + 2].clone());
                i += 2;
            }
            if let Some(abs) = absolute(&segs, &aliases) {
                add(abs, &segs);
            }
        }
        i += 1;
    }
    refs
}

/// Library files under `src` (relative, `/`-separated), the binary's `main.rs`, `cli/` and `bin/` excluded.
fn library_files(src: &Path) -> BTreeMap<String, String> {
    let mut files = BTreeMap::new();
    let mut dirs = vec![src.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        let entries = fs::read_dir(&dir).unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display()));
        for path in entries.map(|e| e.unwrap_or_else(|e| panic!("cannot list {}: {e}", dir.display())).path()) {
            let rel = path.strip_prefix(src).expect("entry below src").to_string_lossy().replace('\\', "/");
            if path.is_dir() && rel != "cli" && rel != "bin" {
                dirs.push(path);
            } else if rel.ends_with(".rs") && rel != "main.rs" && !path.is_dir() {
                let text = fs::read_to_string(&path).unwrap_or_else(|e| panic!("cannot read {}: {e}", path.display()));
                files.insert(rel, text);
            }
        }
    }
    files
}

/// The file-level dependency graph of the library under `src`.
fn graph(src: &Path) -> Graph {
    let sources = library_files(src);
    let names: BTreeSet<String> = sources.keys().cloned().collect();
    sources.iter().map(|(file, text)| (file.clone(), references(file, text, &names))).collect()
}

/// Files reachable from `from` along the edges (`forward`) or against them.
fn reach<'g>(g: &'g Graph, from: &'g str, forward: bool) -> BTreeSet<&'g str> {
    let (mut seen, mut queue) = (BTreeSet::from([from]), VecDeque::from([from]));
    while let Some(f) = queue.pop_front() {
        let next: Vec<&str> = if forward {
            g.get(f).map(|t| t.keys().map(String::as_str).collect()).unwrap_or_default()
        } else {
            g.iter().filter(|(_, t)| t.contains_key(f)).map(|(k, _)| k.as_str()).collect()
        };
        for n in next {
            if seen.insert(n) {
                queue.push_back(n);
            }
        }
    }
    seen
}

/// Every cycle of the graph, as one shortest cycle through each file of each strongly connected component
/// (rotated to start at its smallest file, deduplicated), e.g. `["a.rs", "b.rs", "a.rs"]`.
fn cycles(g: &Graph) -> Vec<Vec<String>> {
    let mut found = BTreeSet::new();
    for start in g.keys() {
        let component: BTreeSet<&str> = reach(g, start, true).intersection(&reach(g, start, false)).copied().collect();
        // Shortest path start -> ... -> start inside the component.
        let (mut parent, mut queue) = (BTreeMap::<&str, &str>::new(), VecDeque::from([start.as_str()]));
        'bfs: while let Some(f) = queue.pop_front() {
            for n in g[f].keys().map(String::as_str).filter(|n| component.contains(n)) {
                if n == start {
                    let mut cycle = vec![f];
                    while let Some(&p) = parent.get(cycle[cycle.len() - 1]) {
                        cycle.push(p);
                    }
                    cycle.reverse();
                    let min = (0..cycle.len()).min_by_key(|&k| cycle[k]).unwrap_or(0);
                    cycle.rotate_left(min);
                    cycle.push(cycle[0]);
                    found.insert(cycle.into_iter().map(String::from).collect::<Vec<_>>());
                    break 'bfs;
                }
                if n != start && !parent.contains_key(n) {
                    parent.insert(n, f);
                    queue.push_back(n);
                }
            }
        }
    }
    found.into_iter().collect()
}

/// One line per cycle, followed by the path text behind each of its edges.
fn cycle_report(g: &Graph, cycles: &[Vec<String>]) -> String {
    let mut out = String::new();
    for c in cycles {
        out += &format!("  {}\n", c.join(" -> "));
        for w in c.windows(2) {
            out += &format!("      {} uses {}\n", w[0], g[&w[0]][&w[1]]);
        }
    }
    out
}

/// Layer rank of a file: the index in [`LAYERS`] of its top-level folder or flat file name.
fn rank(file: &str) -> Option<usize> {
    let top = file.split('/').next().unwrap_or(file).trim_end_matches(".rs");
    LAYERS.iter().position(|&l| l == top)
}

/// Every edge from a file to a file of a strictly higher layer, as `from -> to (rank i -> rank j) via path`.
fn layer_violations(g: &Graph) -> Vec<String> {
    let mut out = Vec::new();
    for (from, targets) in g {
        for (to, text) in targets {
            if let (Some(i), Some(j)) = (rank(from), rank(to))
                && i < j
            {
                out.push(format!("{from} -> {to} (rank {i} -> rank {j}) via {text}"));
            }
        }
    }
    out
}

/// The `src/` directory of the crate under test.
fn src_dir() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("src")
}

#[test]
fn no_import_cycle_between_library_files() {
    let g = graph(&src_dir());
    let found = cycles(&g);
    assert!(
        found.is_empty(),
        "{} import cycle(s) between library files (paths relative to src/); every cycle must be broken so data \
         flows one way:\n{}",
        found.len(),
        cycle_report(&g, &found)
    );
}

#[test]
fn folders_only_reference_lower_layers() {
    let violations = layer_violations(&graph(&src_dir()));
    if violations.is_empty() {
        return;
    }
    let report = format!(
        "{} reference(s) from a lower layer to a higher one (LAYERS = {LAYERS:?}):\n  {}",
        violations.len(),
        violations.join("\n  ")
    );
    let enforce = env::var("ARCH_ENFORCE_LAYERS").map(|v| v != "0").unwrap_or(ENFORCE_LAYERS);
    assert!(!enforce, "{report}");
    eprintln!("warning (not enforced): {report}");
}

/// Writes `files` into a fresh directory under the system temp dir, returns its path.
fn fake_tree(name: &str, files: &[(&str, &str)]) -> std::path::PathBuf {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    let root = env::temp_dir().join(format!("granresp-arch-{name}-{}-{nanos}", std::process::id()));
    for (path, text) in files {
        let path = root.join(path);
        fs::create_dir_all(path.parent().expect("file has a parent")).expect("create fake tree");
        fs::write(path, text).expect("write fake tree");
    }
    root
}

#[test]
fn checker_finds_a_known_cycle() {
    let root = fake_tree(
        "cycle",
        &[
            ("lib.rs", "pub mod a;\npub mod b;\npub mod c;\n"),
            ("a.rs", "use crate::b;\npub struct X;\npub fn f() { b::g() }\n"),
            ("b.rs", "pub fn g() { let _ = crate::a::X; }\n"),
            ("c.rs", "use crate::{a::X, b::g};\n"),
            ("main.rs", "use granresp::a;\n"),
        ],
    );
    let g = graph(&root);
    let _ = fs::remove_dir_all(&root);
    assert_eq!(cycles(&g), vec![vec!["a.rs".to_string(), "b.rs".into(), "a.rs".into()]], "graph: {g:?}");
}

#[test]
fn checker_accepts_an_acyclic_tree() {
    let root = fake_tree(
        "acyclic",
        &[
            ("lib.rs", "//! see crate::m\npub mod a;\npub mod m;\npub use m::Y;\n"),
            (
                "a.rs",
                "/// Unlike crate::m, this is low.\npub struct X;\n/* crate::m::Y */\nconst S: &str = \"crate::m\";\n",
            ),
            ("m/mod.rs", "pub mod y;\npub mod z;\npub use y::{Y, self as why};\npub(crate) use crate::a::X as Ex;\n"),
            (
                "m/y.rs",
                "use super::z::{Z, nested::{self, Deep}};\npub struct Y;\nconst R: &str = r#\"super::super::m\"#;\n",
            ),
            ("m/z.rs", "use crate::a::*;\npub struct Z<'a>(&'a X);\npub mod nested { pub struct Deep; }\n"),
            (
                "m/w.rs",
                "fn t() { let c = '\"'; let q = '\\''; let _ = super::y::Y; }\n\
                 #[cfg(test)]\nmod tests {\n    use crate::m::*;\n}\n",
            ),
        ],
    );
    let g = graph(&root);
    let _ = fs::remove_dir_all(&root);
    assert!(cycles(&g).is_empty(), "unexpected cycles {:?} in {g:?}", cycles(&g));
    let edges: Vec<(&str, &str)> =
        g.iter().flat_map(|(f, t)| t.keys().map(move |k| (f.as_str(), k.as_str()))).collect();
    let expected = [
        ("lib.rs", "m/mod.rs"),
        ("m/mod.rs", "a.rs"),
        ("m/mod.rs", "m/y.rs"),
        ("m/w.rs", "m/y.rs"),
        ("m/y.rs", "m/z.rs"),
        ("m/z.rs", "a.rs"),
    ];
    assert_eq!(edges, expected);
}
