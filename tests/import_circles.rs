//! No import circles between files (issue 11): in every crate of the workspace, the
//! graph whose nodes are the source files and whose edges are "file A names an item
//! of file B" has no cycle, so each file can be read after the files it uses.
//!
//! What counts as A naming B, read from the text of `src/` (tests excluded: a
//! `#[cfg(test)]` module, inline or its own file, is left out, as are comments and
//! string literals):
//! - a `use` of a path (`crate::`, `super::`, `self::` or a child module's name)
//!   that resolves into B's module, or an inline path like `crate::a::b::f()`;
//! - the path is followed through the modules as far as they go; the first
//!   segment that is no module is an item of that module's file, unless that file
//!   only re-exports it (`pub use x::Item`), in which case the re-export is followed
//!   to the file that defines it;
//! - declaring a module (`mod x;`) is not an edge: the declaring file does not use
//!   the child's items by that.
//!
//! On failure the message lists each circle's files and, for each file, which file
//! it names on the circle and by what path.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// A module of one crate: its path segments (`["run", "link"]`) and its file.
#[derive(Debug)]
struct Module {
    file: PathBuf,
    /// Child modules declared in it (not test modules).
    children: BTreeSet<String>,
    /// `pub use` re-exports: item name -> the path it re-exports (absolute segments
    /// after resolution is done lazily; kept as written with the file's context).
    reexports: BTreeMap<String, Vec<String>>,
    /// Glob re-exports (`pub use x::*`), as written.
    glob_reexports: Vec<Vec<String>>,
    /// Every path the file names (each as written, split at `::`).
    paths: Vec<Vec<String>>,
}

/// Removes comments, string and char literals (their content only), and every
/// item under `#[cfg(test)]` (up to its closing brace or semicolon).
fn strip(text: &str) -> String {
    let b = text.as_bytes();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            let mut depth = 0;
            while i < b.len() {
                if b[i..].starts_with(b"/*") {
                    depth += 1;
                    i += 2;
                } else if b[i..].starts_with(b"*/") {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if b[i] == b'r' && (b[i..].starts_with(b"r\"") || b[i..].starts_with(b"r#")) {
            // Raw string: r"..." or r#"..."#.
            let mut j = i + 1;
            let mut hashes = 0;
            while j < b.len() && b[j] == b'#' {
                hashes += 1;
                j += 1;
            }
            if j < b.len() && b[j] == b'"' {
                let close: Vec<u8> = std::iter::once(b'"')
                    .chain(std::iter::repeat_n(b'#', hashes))
                    .collect();
                j += 1;
                while j < b.len() && !b[j..].starts_with(&close) {
                    j += 1;
                }
                i = (j + close.len()).min(b.len());
                out.push_str("\"\"");
            } else {
                out.push('r');
                i += 1;
            }
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                if b[i] == b'\\' {
                    i += 1;
                }
                i += 1;
            }
            i += 1;
            out.push_str("\"\"");
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || b[i + 1] == b'\\') {
            // A char literal ('x' or '\n'); a lifetime ('a) is left alone.
            let mut j = i + 1;
            if b[j] == b'\\' {
                j += 2;
            } else {
                j += 1;
            }
            while j < b.len() && b[j] != b'\'' {
                j += 1;
            }
            i = j + 1;
            out.push_str("' '");
        } else {
            let ch = text[i..].chars().next().unwrap_or(' ');
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    remove_cfg_test(&out)
}

/// Removes each `#[cfg(test)]` attribute and the item after it.
fn remove_cfg_test(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(at) = rest.find("#[cfg(test)]") {
        out.push_str(&rest[..at]);
        let after = &rest[at + "#[cfg(test)]".len()..];
        // The item ends at the first `;` before any `{`, or at the brace matching
        // the first `{`.
        let b = after.as_bytes();
        let mut i = 0;
        let mut depth = 0usize;
        while i < b.len() {
            match b[i] {
                b';' if depth == 0 => {
                    i += 1;
                    break;
                }
                b'{' => depth += 1,
                b'}' => {
                    depth = depth.saturating_sub(1);
                    if depth == 0 {
                        i += 1;
                        break;
                    }
                }
                _ => {}
            }
            i += 1;
        }
        rest = &after[i.min(after.len())..];
    }
    out.push_str(rest);
    out
}

fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// The paths of a use tree (`a::{b, c::d as e, self}`), each with the name it binds.
fn use_paths(tree: &str, prefix: &[String], out: &mut Vec<(Vec<String>, String)>) {
    let tree = tree.trim();
    if tree.is_empty() {
        return;
    }
    if let Some(open) = tree.find('{') {
        let head: Vec<String> = split_path(&tree[..open]);
        let mut base = prefix.to_vec();
        base.extend(head);
        let inner = &tree[open + 1..tree.rfind('}').unwrap_or(tree.len())];
        // Split the group at top-level commas.
        let (mut depth, mut start) = (0, 0);
        for (i, c) in inner.char_indices() {
            match c {
                '{' => depth += 1,
                '}' => depth -= 1,
                ',' if depth == 0 => {
                    use_paths(&inner[start..i], &base, out);
                    start = i + 1;
                }
                _ => {}
            }
        }
        use_paths(&inner[start..], &base, out);
        return;
    }
    let (path, alias) = match tree.split_once(" as ") {
        Some((p, a)) => (p, Some(a.trim().to_owned())),
        None => (tree, None),
    };
    let mut full = prefix.to_vec();
    let segs = split_path(path);
    if segs == ["self"] {
        let name = alias.unwrap_or_else(|| full.last().cloned().unwrap_or_default());
        out.push((full, name));
        return;
    }
    full.extend(segs);
    let name = alias.unwrap_or_else(|| full.last().cloned().unwrap_or_default());
    out.push((full, name));
}

fn split_path(p: &str) -> Vec<String> {
    p.split("::")
        .map(|s| s.trim().trim_start_matches("r#").to_owned())
        .filter(|s| !s.is_empty())
        .collect()
}

/// Every `use` declaration of `text`: (is `pub`, the tree after `use`).
fn use_decls(text: &str) -> Vec<(bool, String)> {
    let mut out = Vec::new();
    let b = text.as_bytes();
    let mut i = 0;
    while let Some(at) = text[i..].find("use ") {
        let at = i + at;
        let boundary = at == 0 || !is_ident(b[at - 1] as char);
        i = at + 4;
        if !boundary {
            continue;
        }
        let before = text[..at].trim_end();
        let public = before.ends_with("pub") || before.ends_with(')') && before.contains("pub(");
        // A statement-level use starts a line (after `pub` / `pub(crate)`).
        let line_start = before.rfind('\n').map_or(0, |n| n + 1);
        let lead = text[line_start..at].trim();
        if !(lead.is_empty() || lead.starts_with("pub")) {
            continue;
        }
        let Some(end) = text[i..].find(';') else {
            break;
        };
        out.push((public, text[i..i + end].to_owned()));
        i += end + 1;
    }
    out
}

/// `text` without its `use` declarations.
fn without_uses(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    for (_, tree) in use_decls(text) {
        if let Some(at) = rest.find(tree.as_str()) {
            let start = rest[..at].rfind("use").unwrap_or(at);
            out.push_str(&rest[..start]);
            rest = &rest[at + tree.len()..];
        }
    }
    out.push_str(rest);
    out
}

/// Whether `text` has `name` as a whole identifier.
fn names_ident(text: &str, name: &str) -> bool {
    text.match_indices(name).any(|(i, _)| {
        let before = text[..i].chars().next_back();
        let after = text[i + name.len()..].chars().next();
        !before.is_some_and(is_ident) && !after.is_some_and(is_ident)
    })
}

/// Inline paths starting with `crate`, `super` or `self`, or with a name in
/// `firsts` (child modules, modules brought in by `use`).
fn inline_paths(text: &str, firsts: &BTreeSet<String>) -> Vec<Vec<String>> {
    let mut out = Vec::new();
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let mut k = 0;
    while k < chars.len() {
        let (i, c) = chars[k];
        let prev_ok = k == 0 || {
            let p = chars[k - 1].1;
            !is_ident(p) && p != ':'
        };
        if is_ident_start(c) && prev_ok {
            let mut j = k;
            while j < chars.len() && is_ident(chars[j].1) {
                j += 1;
            }
            let end = chars.get(j).map_or(text.len(), |x| x.0);
            let word = &text[i..end];
            if (matches!(word, "crate" | "super" | "self") || firsts.contains(word))
                && text[end..].starts_with("::")
            {
                // Take the whole path.
                let mut e = end;
                loop {
                    let rest = &text[e..];
                    if !rest.starts_with("::") {
                        break;
                    }
                    let seg: String = rest[2..].chars().take_while(|c| is_ident(*c)).collect();
                    if seg.is_empty() {
                        break;
                    }
                    e += 2 + seg.len();
                }
                out.push(split_path(&text[i..e]));
                while k < chars.len() && chars[k].0 < e {
                    k += 1;
                }
                continue;
            }
            k = j;
            continue;
        }
        k += 1;
    }
    out
}

/// Child module declarations of `text` (`mod x;`, `pub mod x;`; test ones are
/// already stripped).
fn mod_decls(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for line in text.lines() {
        let l = line.trim();
        let l = l
            .strip_prefix("pub(crate) ")
            .or_else(|| l.strip_prefix("pub "))
            .unwrap_or(l);
        if let Some(rest) = l.strip_prefix("mod ")
            && let Some(name) = rest.strip_suffix(';')
        {
            out.push(name.trim().to_owned());
        }
    }
    out
}

/// A crate's modules, from `root` (`src/lib.rs` or `src/main.rs`).
fn read_crate(root: &Path) -> BTreeMap<Vec<String>, Module> {
    let mut mods = BTreeMap::new();
    let mut todo = vec![(Vec::<String>::new(), root.to_path_buf())];
    while let Some((path, file)) = todo.pop() {
        let text = strip(&std::fs::read_to_string(&file).unwrap_or_default());
        let dir = match file.file_name().and_then(|n| n.to_str()) {
            Some("lib.rs" | "main.rs" | "mod.rs") => file.parent().map(Path::to_path_buf),
            _ => file
                .parent()
                .map(|p| p.join(file.file_stem().unwrap_or_default())),
        }
        .unwrap_or_default();
        let children: BTreeSet<String> = mod_decls(&text).into_iter().collect();
        for c in &children {
            let a = dir.join(format!("{c}.rs"));
            let b = dir.join(c).join("mod.rs");
            let f = if a.is_file() { a } else { b };
            let mut p = path.clone();
            p.push(c.clone());
            todo.push((p, f));
        }
        let mut paths = Vec::new();
        let mut reexports = BTreeMap::new();
        let mut glob_reexports = Vec::new();
        let mut used_names: BTreeSet<String> = children.clone();
        let mut aliases: BTreeMap<String, Vec<String>> = BTreeMap::new();
        let code = without_uses(&text);
        for (public, tree) in use_decls(&text) {
            let mut list = Vec::new();
            use_paths(&tree, &[], &mut list);
            for (p, name) in list {
                // A re-export is a facade, not a use of the item by this file's
                // code, unless the code names it too.
                let facade_only = public && name != "*" && !names_ident(&code, &name);
                if public {
                    if name == "*" {
                        let mut g = p.clone();
                        g.pop();
                        glob_reexports.push(g);
                    } else {
                        reexports.insert(name.clone(), p.clone());
                    }
                }
                used_names.insert(name.clone());
                aliases.insert(name, p.clone());
                if !facade_only {
                    paths.push(p.into_iter().filter(|s| s != "*").collect());
                }
            }
        }
        for p in inline_paths(&text, &used_names) {
            if p.len() < 2 {
                continue; // the head of a use tree (`crate::{a, b}`), read above
            }
            // `x::f()` after `use crate::a::x;` names `crate::a::x::f`.
            match aliases.get(&p[0]) {
                Some(full) if !matches!(p[0].as_str(), "crate" | "super" | "self") => {
                    let mut q = full.clone();
                    q.extend(p[1..].iter().cloned());
                    paths.push(q);
                }
                _ => paths.push(p),
            }
        }
        mods.insert(
            path,
            Module {
                file,
                children,
                reexports,
                glob_reexports,
                paths,
            },
        );
    }
    mods
}

/// The file a path named in module `at` resolves to, following re-exports.
fn resolve(
    mods: &BTreeMap<Vec<String>, Module>,
    at: &[String],
    path: &[String],
    depth: usize,
) -> Option<PathBuf> {
    if depth > 16 || path.is_empty() {
        return None;
    }
    let mut cur: Vec<String> = match path[0].as_str() {
        "crate" => Vec::new(),
        "super" => at[..at.len().saturating_sub(1)].to_vec(),
        "self" => at.to_vec(),
        first if mods.get(at).is_some_and(|m| m.children.contains(first)) => {
            let mut c = at.to_vec();
            c.push(first.to_owned());
            c
        }
        _ => return None, // another crate or a local name
    };
    let mut rest = &path[1..];
    while let Some(seg) = rest.first() {
        match seg.as_str() {
            "super" => {
                cur.pop();
            }
            "self" => {}
            s if mods.get(&cur).is_some_and(|m| m.children.contains(s)) => cur.push(s.to_owned()),
            _ => break,
        }
        rest = &rest[1..];
    }
    let m = mods.get(&cur)?;
    if let Some(item) = rest.first() {
        if let Some(target) = m.reexports.get(item) {
            let mut p = target.clone();
            p.extend(rest[1..].iter().cloned());
            if let Some(f) = resolve(mods, &cur, &p, depth + 1) {
                return Some(f);
            }
        }
        for g in &m.glob_reexports {
            let mut p = g.clone();
            p.extend(rest.iter().cloned());
            if let Some(f) = resolve(mods, &cur, &p, depth + 1)
                && f != m.file
            {
                return Some(f);
            }
        }
    }
    Some(m.file.clone())
}

/// Strongly connected components with more than one file (Tarjan).
fn circles(edges: &BTreeMap<PathBuf, BTreeMap<PathBuf, String>>) -> Vec<Vec<PathBuf>> {
    struct T<'a> {
        edges: &'a BTreeMap<PathBuf, BTreeMap<PathBuf, String>>,
        index: BTreeMap<&'a PathBuf, usize>,
        low: BTreeMap<&'a PathBuf, usize>,
        stack: Vec<&'a PathBuf>,
        on: BTreeSet<&'a PathBuf>,
        n: usize,
        out: Vec<Vec<PathBuf>>,
    }
    fn visit<'a>(t: &mut T<'a>, v: &'a PathBuf) {
        t.index.insert(v, t.n);
        t.low.insert(v, t.n);
        t.n += 1;
        t.stack.push(v);
        t.on.insert(v);
        if let Some(next) = t.edges.get(v) {
            for w in next.keys() {
                if !t.index.contains_key(w) {
                    visit(t, w);
                    let lw = t.low[w];
                    let lv = t.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(lw);
                } else if t.on.contains(w) {
                    let iw = t.index[w];
                    let lv = t.low.get_mut(v).expect("visited");
                    *lv = (*lv).min(iw);
                }
            }
        }
        if t.low[v] == t.index[v] {
            let mut scc = Vec::new();
            while let Some(w) = t.stack.pop() {
                t.on.remove(w);
                scc.push(w.clone());
                if w == v {
                    break;
                }
            }
            if scc.len() > 1 {
                scc.sort();
                t.out.push(scc);
            }
        }
    }
    let mut t = T {
        edges,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        n: 0,
        out: Vec::new(),
    };
    for v in edges.keys() {
        if !t.index.contains_key(v) {
            visit(&mut t, v);
        }
    }
    t.out
}

/// The workspace's member crates (the `members` list of the root `Cargo.toml`).
fn members(root: &Path) -> Vec<PathBuf> {
    let text = std::fs::read_to_string(root.join("Cargo.toml")).expect("Cargo.toml");
    let line = text
        .lines()
        .find(|l| l.trim_start().starts_with("members"))
        .expect("a members line");
    line.split('"')
        .skip(1)
        .step_by(2)
        .filter(|m| *m != ".")
        .map(|m| root.join(m))
        .collect()
}

/// Circles left to their owner, each with why. The test fails when a circle not
/// listed appears, and when a listed one is gone (so the list stays true).
const KNOWN: &[(&[&str], &str)] = &[];

#[test]
fn no_file_imports_in_a_circle() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut report = Vec::new();
    let mut seen_known = BTreeSet::new();
    let mut files = 0;
    for krate in members(root) {
        for entry in ["src/lib.rs", "src/main.rs"] {
            let file = krate.join(entry);
            if !file.is_file() {
                continue;
            }
            let mods = read_crate(&file);
            files += mods.len();
            let mut edges: BTreeMap<PathBuf, BTreeMap<PathBuf, String>> = BTreeMap::new();
            for (at, m) in &mods {
                let from = edges.entry(m.file.clone()).or_default();
                for p in &m.paths {
                    if let Some(to) = resolve(&mods, at, p, 0)
                        && to != m.file
                    {
                        from.entry(to).or_insert_with(|| p.join("::"));
                    }
                }
            }
            for c in circles(&edges) {
                let rel = |p: &Path| p.strip_prefix(root).unwrap_or(p).display().to_string();
                let names: Vec<String> = c.iter().map(|f| rel(f)).collect();
                if let Some(k) = KNOWN
                    .iter()
                    .position(|(files, _)| *files == names.as_slice())
                {
                    seen_known.insert(k);
                    continue;
                }
                let mut text = String::from("circle:");
                for f in &c {
                    for (to, via) in &edges[f] {
                        if c.contains(to) {
                            let rel =
                                |p: &Path| p.strip_prefix(root).unwrap_or(p).display().to_string();
                            text.push_str(&format!("\n  {} -> {} ({via})", rel(f), rel(to)));
                        }
                    }
                }
                report.push(text);
            }
        }
    }
    assert!(
        files > 50,
        "read only {files} files: is the workspace layout as expected?"
    );
    assert!(report.is_empty(), "{}", report.join("\n"));
}

#[test]
fn the_checker_sees_a_circle_and_follows_reexports() {
    let dir = std::env::temp_dir().join(format!("pursuit-circles-{}", std::process::id()));
    let src = dir.join("src");
    std::fs::create_dir_all(&src).expect("dir");
    let write = |name: &str, text: &str| std::fs::write(src.join(name), text).expect("write");
    write(
        "lib.rs",
        "pub mod a;\npub mod b;\nmod c;\npub use c::Thing;\n",
    );
    write(
        "a.rs",
        "use crate::b::g;\n// use crate::c::Thing;\npub fn f() { g() }\n",
    );
    write(
        "b.rs",
        "pub fn g() { crate::a::f(); let _ = \"crate::c::x\"; }\n",
    );
    write(
        "c.rs",
        "pub struct Thing;\n#[cfg(test)]\nmod tests { use crate::a::f; }\n",
    );
    let mods = read_crate(&src.join("lib.rs"));
    let mut edges: BTreeMap<PathBuf, BTreeMap<PathBuf, String>> = BTreeMap::new();
    for (at, m) in &mods {
        for p in &m.paths {
            if let Some(to) = resolve(&mods, at, p, 0)
                && to != m.file
            {
                edges
                    .entry(m.file.clone())
                    .or_default()
                    .insert(to, p.join("::"));
            }
        }
    }
    let found = circles(&edges);
    assert_eq!(found, vec![vec![src.join("a.rs"), src.join("b.rs")]]);
    // The re-export `crate::Thing` resolves to c.rs, not lib.rs.
    let thing = resolve(&mods, &[], &["crate".into(), "Thing".into()], 0);
    assert_eq!(thing, Some(src.join("c.rs")));
    // Comments, strings and test modules name nothing.
    assert!(edges.get(&src.join("c.rs")).is_none_or(|e| e.is_empty()));
    assert!(!edges[&src.join("a.rs")].contains_key(&src.join("c.rs")));
    let _ = std::fs::remove_dir_all(&dir);
}
