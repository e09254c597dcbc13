//! The project's own rules, checked like any other test: formatting, clippy with warnings as
//! errors, the API docs without warnings (broken or private links), the layering rule that engine-free crates never pull in Bevy, and no ring of modules
//! importing each other inside any crate, and every error type's blame asked by the CLI.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

use std::path::{Path, PathBuf};
use std::process::Command;

/// Capability crates that must build without the engine. Every crate under `plugins/` must be
/// listed here or in `ENGINE_CRATES`, so a new crate is classified when it is added.
const ENGINE_FREE: &[&str] = &[
    "editor",
    "furniture",
    "fuzz",
    "inference",
    "manhattan",
    "lighting",
    "pano",
    "removal",
    "room",
    "scene",
    "synth",
    "xr",
];
const ENGINE_CRATES: &[&str] = &[
    "editor_bevy",
    "furniture_bevy",
    "inference_bevy",
    "lighting_bevy",
    "pano_bevy",
    "render",
    "room_bevy",
    "scene_bevy",
    "sg_material",
    "xr_bevy",
];

fn workspace() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn cargo() -> Command {
    let mut cmd = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    cmd.current_dir(workspace());
    cmd
}

fn run(cmd: &mut Command) -> (bool, String) {
    let out = cmd.output().expect("cargo runs");
    let text = format!(
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    (out.status.success(), text)
}

#[test]
fn every_plugin_crate_is_classified() {
    let mut found: Vec<String> = std::fs::read_dir(workspace().join("plugins"))
        .unwrap()
        .filter_map(|e| {
            let e = e.ok()?;
            e.path()
                .join("Cargo.toml")
                .is_file()
                .then(|| e.file_name().to_string_lossy().into_owned())
        })
        .collect();
    found.sort();
    let mut listed: Vec<String> = ENGINE_FREE
        .iter()
        .chain(ENGINE_CRATES)
        .map(|s| s.to_string())
        .collect();
    listed.sort();
    assert_eq!(found, listed, "classify new crates in tests/hygiene.rs");
}

/// The crates a package depends on at run time, one name per line.
fn normal_dependencies(krate: &str) -> String {
    let (ok, tree) = run(cargo().args(["tree", "-e", "normal", "--prefix", "none", "-p", krate]));
    assert!(ok, "cargo tree -p {krate} failed: {tree}");
    assert!(tree.lines().any(|l| l.starts_with(krate)), "{tree}");
    tree
}

fn engine_lines(tree: &str) -> Vec<&str> {
    tree.lines()
        .filter(|l| l.starts_with("bevy") || l.starts_with("wgpu"))
        .collect()
}

#[test]
fn engine_free_crates_do_not_depend_on_bevy() {
    for krate in ENGINE_FREE {
        let tree = normal_dependencies(krate);
        let engine = engine_lines(&tree);
        assert!(
            engine.is_empty(),
            "{krate} depends on the engine: {engine:?}"
        );
    }
    // The same check sees the engine where it is: it would not pass by seeing nothing.
    for krate in ENGINE_CRATES {
        let tree = normal_dependencies(krate);
        assert!(
            !engine_lines(&tree).is_empty(),
            "{krate} should list bevy:\n{tree}"
        );
    }
}

#[test]
fn code_is_formatted() {
    let (ok, text) = run(cargo().args(["fmt", "--all", "--check"]));
    assert!(ok, "run `cargo fmt --all`:\n{text}");
}

/// A target folder of its own for a check that builds (`name` inside the usual one), so it never
/// waits for the lock of the build that runs the tests.
fn side_target(name: &str) -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target"))
        .join(name)
}

#[test]
fn clippy_finds_nothing() {
    let (ok, text) = run(cargo()
        .args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--features",
            "pano/fixtures",
            "--target-dir",
        ])
        .arg(side_target("clippy"))
        .args(["--", "-D", "warnings"]));
    assert!(ok, "clippy:\n{text}");
}

#[test]
fn docs_build_without_warnings() {
    let (ok, text) = run(cargo()
        .env("RUSTDOCFLAGS", "-D warnings")
        .args([
            "doc",
            "--workspace",
            "--no-deps",
            "--locked",
            "--target-dir",
        ])
        .arg(side_target("doc")));
    assert!(ok, "cargo doc:\n{text}");
}

/// No crate's modules import each other in a ring: a module may use its ancestors' and its
/// descendants' items (the crate root's shared types, a submodule's helpers), and any other
/// module only where that one needs nothing of it, directly or through others. Read from the
/// sources: every `crate::` and `super::` path outside comments and test code, resolved to the
/// deepest module it names.
#[test]
fn no_crate_has_a_module_cycle() {
    let mut sources: Vec<(String, PathBuf)> = std::fs::read_dir(workspace().join("plugins"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("src").is_dir())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                p.join("src"),
            )
        })
        .collect();
    sources.push(("vispi".into(), workspace().join("src")));
    sources.sort();
    let mut rings = Vec::new();
    for (krate, src) in &sources {
        let graph = module_graph(src);
        assert!(!graph.is_empty(), "{krate}: no modules read in {src:?}");
        if let Some(ring) = find_ring(&graph) {
            rings.push(format!("{krate}: {}", ring.join(" → ")));
        }
    }
    assert!(rings.is_empty(), "modules in a ring:\n{}", rings.join("\n"));
    // The rule finds what it is for, and leaves test code out.
    let graph = graph_of(
        [
            ("a", "use crate::b::B;"),
            ("b", "fn f() { crate::c::{self, C}; }"),
            ("c", "use super::{a::A, d};"),
            ("d", "use crate::a::A; // crate::b"),
            ("e", "use crate::f::F;"),
            (
                "f",
                "pub struct F;\n#[cfg(test)]\nmod tests {\n    use crate::e::E;\n}",
            ),
            // A test module declared behind another attribute: g::t ↔ h is no ring.
            (
                "g",
                "#[cfg(test)]\n#[allow(unused, reason = \"a test\")]\nmod t;",
            ),
            ("g::t", "use crate::h::H;"),
            ("h", "use crate::g::t::T;"),
        ]
        .iter()
        .map(|(m, text)| (m.split("::").map(str::to_owned).collect(), text.to_string()))
        .collect(),
    );
    assert_eq!(find_ring(&graph).unwrap().join(" → "), "a → b → c → a");
    assert!(graph[&vec!["f".to_string()]].is_empty());
    assert!(!graph.contains_key(&vec!["g".to_string(), "t".to_string()]));
}

type Module = Vec<String>;
/// Each module and the other modules it uses.
type Graph = std::collections::BTreeMap<Module, std::collections::BTreeSet<Module>>;

/// Every `.rs` file below `dir`.
fn rust_files(dir: &Path) -> Vec<PathBuf> {
    let mut files = Vec::new();
    let mut dirs = vec![dir.to_owned()];
    while let Some(dir) = dirs.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                dirs.push(path);
            } else if path.extension().is_some_and(|e| e == "rs") {
                files.push(path);
            }
        }
    }
    files
}

/// Every `impl … Blame for T` in the workspace has `T` in the CLI's table (`src/cli.rs`,
/// `BLAMED`): an error type left out would exit with 1 for the user's own mistakes.
#[test]
fn every_error_type_that_blames_is_asked() {
    let cli = std::fs::read_to_string(workspace().join("src/cli.rs")).unwrap();
    let listed = &cli[..cli.find("type Blamer").unwrap()];
    let mut found = Vec::new();
    for path in [workspace().join("src"), workspace().join("plugins")]
        .iter()
        .flat_map(|dir| rust_files(dir))
    {
        let text = std::fs::read_to_string(&path).unwrap();
        for line in text.lines().filter(|l| l.starts_with("impl ")) {
            if let Some(rest) = line.split("Blame for ").nth(1) {
                found.push((rest.trim_end_matches(" {").to_owned(), path.clone()));
            }
        }
    }
    assert!(found.len() >= 11, "the search found {found:?}");
    for (ty, path) in found {
        assert!(
            listed.contains(&format!("::{ty}>")),
            "{ty} ({}) blames but is not in BLAMED",
            path.display()
        );
    }
}

/// Each module of the crate at `src` and the other modules it uses (test code left out).
fn module_graph(src: &Path) -> Graph {
    let bins = src.join("bin");
    let modules = rust_files(src)
        .iter()
        .filter(|path| !path.starts_with(&bins))
        .map(|path| {
            let rel = path.strip_prefix(src).unwrap().with_extension("");
            let mut module: Module = rel
                .iter()
                .map(|s| s.to_string_lossy().into_owned())
                .collect();
            if module.last().is_some_and(|m| m == "mod") || module == ["lib"] || module == ["main"]
            {
                module.pop();
            }
            (module, std::fs::read_to_string(path).unwrap())
        })
        .collect();
    graph_of(modules)
}

fn graph_of(modules: Vec<(Module, String)>) -> Graph {
    let modules: Vec<(Module, String)> = modules
        .into_iter()
        .map(|(module, text)| (module, code_of(&text)))
        .collect();
    // Modules declared `#[cfg(test)] mod name;` and everything under them are test code.
    let mut test_only = Vec::new();
    for (module, code) in &modules {
        let mut rest = code.as_str();
        while let Some(at) = rest.find("#[cfg(test)]") {
            rest = &rest[at + "#[cfg(test)]".len()..];
            // Past any other attributes of the same item.
            let mut declaration = rest.trim_start();
            while let Some(attribute) = declaration.strip_prefix("#[") {
                let end = attribute.find(']').map_or(attribute.len(), |e| e + 1);
                declaration = attribute[end..].trim_start();
            }
            let declaration = declaration
                .strip_prefix("pub(crate) ")
                .or_else(|| declaration.strip_prefix("pub "))
                .unwrap_or(declaration);
            if let Some(name) = declaration
                .strip_prefix("mod ")
                .and_then(|d| d.split_once(';'))
            {
                let mut test = module.clone();
                test.push(name.0.trim().to_owned());
                test_only.push(test);
            }
        }
    }
    let modules: Vec<(Module, String)> = modules
        .into_iter()
        .filter(|(m, _)| !test_only.iter().any(|t| m.starts_with(t)))
        .collect();
    let known: std::collections::BTreeSet<Module> =
        modules.iter().map(|(m, _)| m.clone()).collect();
    let related = |a: &Module, b: &Module| a.starts_with(b) || b.starts_with(a);
    modules
        .iter()
        .map(|(module, code)| {
            let uses = used_paths(code)
                .into_iter()
                .filter_map(|(supers, path)| {
                    let mut full: Module = match supers {
                        0 => Vec::new(),
                        n => module[..module.len().checked_sub(n)?].to_vec(),
                    };
                    full.extend(path);
                    (1..=full.len())
                        .rev()
                        .map(|n| full[..n].to_vec())
                        .find(|m| known.contains(m))
                })
                .filter(|used| !related(used, module))
                .collect();
            (module.clone(), uses)
        })
        .collect()
}

/// `text` without its line comments, and cut where an inline `#[cfg(test)] mod … {` begins.
fn code_of(text: &str) -> String {
    let mut code: String = text
        .lines()
        .map(|line| line.split_once("//").map_or(line, |(code, _)| code))
        .collect::<Vec<_>>()
        .join("\n");
    let mut from = 0;
    while let Some(at) = code[from..].find("#[cfg(test)]").map(|a| a + from) {
        let after = code[at + "#[cfg(test)]".len()..].trim_start();
        let inline = after.starts_with("mod ")
            && after
                .find('{')
                .is_some_and(|b| after.find(';').is_none_or(|s| b < s));
        if inline {
            code.truncate(at);
            break;
        }
        from = at + 1;
    }
    code
}

/// Every path that starts `crate::` or `super::` (the number of `super`s first, 0 for `crate`),
/// with `{a, b::c}` groups spread out.
fn used_paths(code: &str) -> Vec<(usize, Vec<String>)> {
    let ident = |s: &str| -> usize {
        s.find(|c: char| !(c.is_alphanumeric() || c == '_'))
            .unwrap_or(s.len())
    };
    // The paths of a tree such as `b::{c, d::{e}}` at the start of `s`.
    fn tree(
        s: &str,
        prefix: Vec<String>,
        ident: &dyn Fn(&str) -> usize,
        out: &mut Vec<Vec<String>>,
    ) {
        let s = s.trim_start();
        if let Some(inner) = s.strip_prefix('{') {
            let (mut depth, mut start) = (0, 0);
            for (i, c) in inner.char_indices() {
                match c {
                    '{' => depth += 1,
                    '}' if depth == 0 => {
                        tree(&inner[start..i], prefix.clone(), ident, out);
                        return;
                    }
                    '}' => depth -= 1,
                    ',' if depth == 0 => {
                        tree(&inner[start..i], prefix.clone(), ident, out);
                        start = i + 1;
                    }
                    _ => {}
                }
            }
            return;
        }
        let n = ident(s);
        if n == 0 {
            if !prefix.is_empty() {
                out.push(prefix);
            }
            return;
        }
        let mut path = prefix;
        path.push(s[..n].to_owned());
        match s[n..].strip_prefix("::") {
            Some(rest) => tree(rest, path, ident, out),
            None => out.push(path),
        }
    }
    let mut found = Vec::new();
    for (at, _) in code
        .match_indices("crate::")
        .chain(code.match_indices("super::"))
    {
        let boundary = code[..at]
            .chars()
            .next_back()
            .is_none_or(|c| !(c.is_alphanumeric() || c == '_' || c == ':'));
        if !boundary {
            continue;
        }
        let mut rest = &code[at..];
        let mut supers = 0;
        if let Some(r) = rest.strip_prefix("crate::") {
            rest = r;
        }
        while let Some(r) = rest.strip_prefix("super::") {
            supers += 1;
            rest = r;
        }
        let mut paths = Vec::new();
        tree(rest, Vec::new(), &ident, &mut paths);
        found.extend(paths.into_iter().map(|p| (supers, p)));
    }
    found
}

/// A ring of modules, the first repeated at its end, if there is one.
fn find_ring(graph: &Graph) -> Option<Vec<String>> {
    fn visit(
        m: &Module,
        graph: &Graph,
        done: &mut std::collections::BTreeSet<Module>,
        stack: &mut Vec<Module>,
    ) -> Option<Vec<String>> {
        if let Some(at) = stack.iter().position(|s| s == m) {
            let mut ring: Vec<String> = stack[at..].iter().map(|m| m.join("::")).collect();
            ring.push(m.join("::"));
            return Some(ring);
        }
        if !done.insert(m.clone()) {
            return None;
        }
        stack.push(m.clone());
        for next in graph.get(m).into_iter().flatten() {
            if let Some(ring) = visit(next, graph, done, stack) {
                return Some(ring);
            }
        }
        stack.pop();
        None
    }
    let mut done = std::collections::BTreeSet::new();
    graph
        .keys()
        .find_map(|m| visit(m, graph, &mut done, &mut Vec::new()))
}
