//! The project's own rules, checked like any other test: formatting, clippy with warnings as
//! errors, and the layering rule that engine-free crates never pull in Bevy.

#![allow(clippy::unwrap_used, clippy::expect_used)] // a test fails by panicking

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

#[test]
fn clippy_finds_nothing() {
    // Its own target folder, so it never waits for the lock of the build that runs this test.
    let base = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace().join("target"));
    let (ok, text) = run(cargo()
        .args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--features",
            "pano/fixtures",
            "--target-dir",
        ])
        .arg(base.join("clippy"))
        .args(["--", "-D", "warnings"]));
    assert!(ok, "clippy:\n{text}");
}
