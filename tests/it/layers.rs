//! The library's layers: every top-level module imports only modules on a
//! lower layer of the list in `ARCHITECTURE.md` (section "Layers", the one
//! place the order is declared), no two source files import each other
//! (directly or round a longer loop), and no top-level module depends on one
//! that depends back on it. Known exceptions are the entries of [`ALLOWED`],
//! each naming the issue that removes it; an entry nothing uses any more is
//! an error too, so the list only shrinks.
//!
//! Imports are read from the source text: every `crate::…`, `super::…` and
//! `self::…` path outside comments and `#[cfg(test)]` modules, including the
//! items of a `{…}` group, resolved to the file that defines it (through a
//! `mod.rs`'s `pub use child::Item` re-exports). Test-only files (`tests.rs`)
//! are left out: tests may reach anywhere.

use petgraph::algo::tarjan_scc;
use petgraph::graph::DiGraph;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

type Files = BTreeMap<String, String>;

/// Imports that break the declared order today: (importing top-level
/// module, imported file, why and which issue removes it).
const ALLOWED: &[(&str, &str, &str)] = &[];

/// The layers declared in the "## Layers" section of `ARCHITECTURE.md`,
/// bottom first: each numbered line (`3. `scenario` — …`) is one layer, its
/// modules the backquoted names before the dash.
fn declared_layers(markdown: &str) -> Vec<Vec<String>> {
    let section = markdown
        .split("\n## ")
        .find(|s| s.starts_with("Layers"))
        .expect("ARCHITECTURE.md has a `## Layers` section");
    section
        .lines()
        .filter_map(|l| {
            let (n, rest) = l.split_once(". ")?;
            n.trim().parse::<u32>().ok()?;
            let names = rest.split(" — ").next().unwrap_or(rest);
            Some(
                names
                    .split('`')
                    .skip(1)
                    .step_by(2)
                    .map(String::from)
                    .collect(),
            )
        })
        .collect()
}

/// The imports that reach a top-level module on the same or a higher layer
/// (peers on one layer are independent), each as "from → to: why", except
/// those `allowed`; then the modules no layer names, and the allowed entries
/// that no import uses.
fn layer_violations(
    edges: &BTreeSet<(String, String)>,
    layers: &[Vec<String>],
    modules: &BTreeSet<String>,
    allowed: &[(&str, &str, &str)],
) -> Vec<String> {
    let layer_of = |m: &str| layers.iter().position(|l| l.iter().any(|n| n == m));
    let mut out = Vec::new();
    for m in modules {
        if layer_of(m).is_none() {
            out.push(format!("module `{m}` is on no declared layer"));
        }
    }
    let mut used = BTreeSet::new();
    for (a, b) in edges {
        let (ta, tb) = (top(a), top(b));
        let (Some(la), Some(lb)) = (layer_of(&ta), layer_of(&tb)) else {
            continue;
        };
        if ta == tb || la > lb {
            continue;
        }
        if let Some(i) = allowed.iter().position(|(m, f, _)| *m == ta && f == b) {
            used.insert(i);
            continue;
        }
        let how = if la == lb {
            "a peer on layer"
        } else {
            "above, on layer"
        };
        out.push(format!("{a} → {b}: `{tb}` is {how} {}", lb + 1));
    }
    for (i, (m, f, why)) in allowed.iter().enumerate() {
        if !used.contains(&i) {
            out.push(format!(
                "allowed `{m}` → {f} ({why}) is no longer used: remove it"
            ));
        }
    }
    out
}

/// Every `.rs` file of the library under `dir`, keyed by its path relative to `src/`.
fn library_files(src: &Path) -> Files {
    fn walk(dir: &Path, src: &Path, out: &mut Files) {
        let mut entries: Vec<_> = std::fs::read_dir(dir)
            .expect("read src")
            .map(|e| e.expect("entry").path())
            .collect();
        entries.sort();
        for p in entries {
            let rel = p
                .strip_prefix(src)
                .expect("under src")
                .to_string_lossy()
                .replace('\\', "/");
            if p.is_dir() {
                if rel != "bin" {
                    walk(&p, src, out);
                }
            } else if rel.ends_with(".rs") {
                out.insert(rel, std::fs::read_to_string(&p).expect("read source"));
            }
        }
    }
    let mut out = Files::new();
    walk(src, src, &mut out);
    out
}

/// The module path of a file: `world/layout.rs` → `world::layout`, `world/mod.rs` → `world`.
fn module_of(file: &str) -> Vec<String> {
    let mut parts: Vec<String> = file
        .trim_end_matches(".rs")
        .split('/')
        .map(String::from)
        .collect();
    if matches!(parts.last().map(String::as_str), Some("mod" | "lib")) {
        parts.pop();
    }
    parts
}

/// The text that counts: no `//` comments, nothing from an inline
/// `#[cfg(test)] mod tests {` on (a `mod tests;` declaration only names
/// `tests.rs`, which is left out by its name, and code may follow it).
fn code(text: &str) -> String {
    let body = text
        .find("#[cfg(test)]\nmod tests {")
        .map_or(text, |i| &text[..i]);
    body.lines()
        .map(|l| l.find("//").map_or(l, |i| &l[..i]))
        .collect::<Vec<_>>()
        .join("\n")
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The top-level items of a `{a, b::c, d as e}` group, by first segment.
fn group_items(group: &str) -> Vec<String> {
    let (mut depth, mut item, mut out) = (0, String::new(), Vec::new());
    for c in group.chars() {
        match c {
            '{' => depth += 1,
            '}' => depth -= 1,
            ',' if depth == 0 => out.push(std::mem::take(&mut item)),
            _ if depth == 0 => item.push(c),
            _ => {}
        }
    }
    out.push(item);
    out.into_iter()
        .filter_map(|i| {
            let first = i.trim().split("::").next()?.split(' ').next()?.to_string();
            (!first.is_empty() && first != "self").then_some(first)
        })
        .collect()
}

/// Every `crate::`, `super::` and `self::` path in `text`, as absolute
/// module paths (a group gives one path per item).
fn paths(text: &str, me: &[String]) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let bytes: Vec<char> = text.chars().collect();
    let mut i = 0;
    while i < bytes.len() {
        let rest: String = bytes[i..bytes.len().min(i + 8)].iter().collect();
        let head = ["crate::", "super::", "self::"]
            .into_iter()
            .find(|h| rest.starts_with(h));
        let boundary = i == 0 || !is_ident(bytes[i - 1]);
        let Some(head) = head.filter(|_| boundary) else {
            i += 1;
            continue;
        };
        let mut base: Vec<String> = match head {
            "crate::" => Vec::new(),
            "super::" => me[..me.len().saturating_sub(1)].to_vec(),
            _ => me.to_vec(),
        };
        i += head.len();
        let mut group = None;
        loop {
            let start = i;
            while i < bytes.len() && is_ident(bytes[i]) {
                i += 1;
            }
            let seg: String = bytes[start..i].iter().collect();
            if seg == "super" {
                base.pop();
            } else if !seg.is_empty() {
                base.push(seg);
            }
            if bytes[i..].starts_with(&[':', ':', '{']) {
                let open = i + 2;
                let (mut depth, mut j) = (0, open);
                while j < bytes.len() {
                    match bytes[j] {
                        '{' => depth += 1,
                        '}' => {
                            depth -= 1;
                            if depth == 0 {
                                break;
                            }
                        }
                        _ => {}
                    }
                    j += 1;
                }
                group = Some(bytes[open + 1..j].iter().collect::<String>());
                i = j;
                break;
            } else if bytes[i..].starts_with(&[':', ':'])
                && i + 2 < bytes.len()
                && is_ident(bytes[i + 2])
            {
                i += 2;
            } else {
                break;
            }
        }
        match group {
            Some(g) => out.extend(group_items(&g).into_iter().map(|item| {
                let mut p = base.clone();
                p.push(item);
                p
            })),
            None => out.push(base),
        }
    }
    out
}

/// The file that defines the item a path names, following `pub use child::Item`
/// re-exports in `mod.rs` files.
fn resolve(
    files: &Files,
    by_module: &BTreeMap<Vec<String>, String>,
    segs: &[String],
) -> Option<String> {
    for k in (1..=segs.len()).rev() {
        let Some(file) = by_module.get(&segs[..k]) else {
            continue;
        };
        if k < segs.len() && file.ends_with("mod.rs") {
            let item = &segs[k];
            let text = code(&files[file]);
            for line in text
                .lines()
                .map(str::trim)
                .filter(|l| l.starts_with("pub use "))
            {
                let path = line
                    .trim_start_matches("pub use ")
                    .trim_start_matches("self::");
                let Some((child, items)) = path.split_once("::") else {
                    continue;
                };
                let names = group_items(
                    items
                        .trim_end_matches(';')
                        .trim_start_matches('{')
                        .trim_end_matches('}'),
                );
                let renamed = items
                    .split([',', '{', '}', ';'])
                    .any(|i| i.trim().ends_with(&format!(" as {item}")));
                if names.contains(item) || renamed {
                    let mut next = segs[..k].to_vec();
                    next.push(child.to_string());
                    next.extend_from_slice(&segs[k + 1..]);
                    if by_module.contains_key(&next[..k + 1]) {
                        return resolve(files, by_module, &next);
                    }
                }
            }
        }
        return Some(file.clone());
    }
    None
}

/// The import edges between files (test-only files left out).
fn edges(files: &Files) -> BTreeSet<(String, String)> {
    let by_module: BTreeMap<Vec<String>, String> =
        files.keys().map(|f| (module_of(f), f.clone())).collect();
    let mut out = BTreeSet::new();
    for (file, text) in files.iter().filter(|(f, _)| !f.ends_with("tests.rs")) {
        for p in paths(&code(text), &module_of(file)) {
            if let Some(to) = resolve(files, &by_module, &p)
                && to != *file
                && to != "lib.rs"
                && !to.ends_with("tests.rs")
            {
                out.insert((file.clone(), to));
            }
        }
    }
    out
}

/// The strongly connected groups of more than one node, each with its edges.
fn cycles(edges: &BTreeSet<(String, String)>) -> Vec<Vec<(String, String)>> {
    let mut g = DiGraph::<String, ()>::new();
    let mut index = BTreeMap::new();
    for (a, b) in edges {
        for n in [a, b] {
            index
                .entry(n.clone())
                .or_insert_with(|| g.add_node(n.clone()));
        }
        g.add_edge(index[a], index[b], ());
    }
    tarjan_scc(&g)
        .into_iter()
        .filter(|c| c.len() > 1)
        .map(|c| {
            let names: BTreeSet<&String> = c.iter().map(|n| &g[*n]).collect();
            edges
                .iter()
                .filter(|(a, b)| names.contains(a) && names.contains(b))
                .cloned()
                .collect()
        })
        .collect()
}

/// The top-level module a file belongs to: `world/layout.rs` → `world`, `env.rs` → `env`.
fn top(file: &str) -> String {
    file.split('/')
        .next()
        .unwrap_or(file)
        .trim_end_matches(".rs")
        .to_string()
}

fn top_level(edges: &BTreeSet<(String, String)>) -> BTreeSet<(String, String)> {
    edges
        .iter()
        .map(|(a, b)| (top(a), top(b)))
        .filter(|(a, b)| a != b)
        .collect()
}

#[test]
fn no_file_or_module_imports_round_a_loop() {
    let files = library_files(&super::root().join("src"));
    let e = edges(&files);
    assert!(
        e.len() > 100,
        "the import scan found only {} edges",
        e.len()
    );
    let file_cycles = cycles(&e);
    assert!(
        file_cycles.is_empty(),
        "files importing each other: {file_cycles:#?}"
    );
    let module_cycles = cycles(&top_level(&e));
    assert!(
        module_cycles.is_empty(),
        "modules depending on each other: {module_cycles:#?}"
    );
}

#[test]
fn every_module_imports_only_lower_layers() {
    let root = super::root();
    let files = library_files(&root.join("src"));
    let markdown = std::fs::read_to_string(root.join("ARCHITECTURE.md")).expect("ARCHITECTURE.md");
    let layers = declared_layers(&markdown);
    assert!(layers.len() >= 5, "declared layers: {layers:?}");
    let modules: BTreeSet<String> = files
        .keys()
        .map(|f| top(f))
        .filter(|m| m != "lib")
        .collect();
    let bad = layer_violations(&edges(&files), &layers, &modules, ALLOWED);
    assert!(
        bad.is_empty(),
        "imports against the layers of ARCHITECTURE.md:\n{}",
        bad.join("\n")
    );
}

#[test]
fn the_layer_check_catches_upward_and_peer_imports() {
    let md = "# A\n\n## Layers\n\n1. `low` — data\n2. `mid`, `peer` — mechanics\n3. `top`\n\n## Next\n4. `not_a_layer`\n";
    let layers = declared_layers(md);
    assert_eq!(layers, [vec!["low"], vec!["mid", "peer"], vec!["top"]]);
    let files: Files = [
        ("lib.rs", ""),
        ("low/mod.rs", "use crate::mid::Thing;\n"),
        ("mid/mod.rs", "use crate::peer::x;\nuse crate::low::y;\n"),
        ("peer/mod.rs", ""),
        (
            "top.rs",
            "#[cfg(test)]\nmod tests;\nuse crate::{mid::z, peer::w};\n#[cfg(test)]\nmod tests {\nuse crate::top::t;\n}\n",
        ),
        ("stray.rs", ""),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let modules: BTreeSet<String> = files
        .keys()
        .map(|f| top(f))
        .filter(|m| m != "lib")
        .collect();
    let e = edges(&files);
    let bad = layer_violations(&e, &layers, &modules, &[]);
    assert_eq!(
        bad,
        [
            "module `stray` is on no declared layer",
            "low/mod.rs → mid/mod.rs: `mid` is above, on layer 2",
            "mid/mod.rs → peer/mod.rs: `peer` is a peer on layer 2",
        ]
    );
    let allowed = [
        ("mid", "peer/mod.rs", "planted"),
        ("top", "low/mod.rs", "stale"),
    ];
    let bad = layer_violations(&e, &layers, &modules, &allowed);
    assert_eq!(bad.len(), 3, "{bad:?}");
    assert!(
        bad[2].contains("`top` → low/mod.rs (stale) is no longer used"),
        "{bad:?}"
    );
}

#[test]
fn the_scan_finds_loops_through_groups_supers_and_reexports() {
    let files: Files = [
        ("lib.rs", "pub mod a;\npub mod b;\n"),
        (
            "a/mod.rs",
            "mod inner;\npub use inner::{Thing, Other as Renamed};\n",
        ),
        (
            "a/inner.rs",
            "use crate::b::{self, helper::{x, y}};\n// use crate::c::Nothing;\n",
        ),
        ("b/mod.rs", "pub mod helper;\n"),
        (
            "b/helper.rs",
            "fn f() { let _ = super::super::a::Renamed; }\n",
        ),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v.to_string()))
    .collect();
    let e = edges(&files);
    assert!(
        e.contains(&("a/inner.rs".into(), "b/helper.rs".into())),
        "{e:?}"
    );
    assert!(
        e.contains(&("b/helper.rs".into(), "a/inner.rs".into())),
        "{e:?}"
    );
    assert_eq!(cycles(&e).len(), 1);
    assert_eq!(cycles(&top_level(&e)).len(), 1);
}
