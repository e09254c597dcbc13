//! End-to-end runs of `vispi synth`: the data set it writes, its determinism, and its answers to
//! bad arguments (exit code 2 and a message saying what to type instead, never a panic).

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "tests: a panic is how a failed check reports"
)]

mod common;

use std::path::Path;

use common::{Scratch, vispi};

const FILES: [&str; 9] = [
    "rgb.png",
    "empty.png",
    "depth.exr",
    "normal.exr",
    "albedo.png",
    "shading.exr",
    "semantic.png",
    "mask.png",
    "truth.ron",
];

fn read_all(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    for room in ["room_00000", "room_00001"] {
        for name in FILES {
            let path = dir.join(room).join(name);
            files.push((format!("{room}/{name}"), std::fs::read(&path).unwrap()));
        }
    }
    files.push((
        "split.txt".into(),
        std::fs::read(dir.join("split.txt")).unwrap(),
    ));
    files
}

#[test]
fn writes_bundles_and_a_split_and_the_same_seed_gives_the_same_bytes() {
    let scratch = Scratch::new("set");
    let (a, b) = (scratch.path("a"), scratch.path("b"));
    for out in [&a, &b] {
        let run = vispi(&[
            "synth", "-o", out, "--count", "2", "--seed", "5", "--size", "16x32",
        ]);
        assert_eq!(run.code, 0, "{}", run.stderr);
        assert!(run.stdout.contains("wrote 2 rooms"), "{}", run.stdout);
    }
    let (files_a, files_b) = (read_all(Path::new(&a)), read_all(Path::new(&b)));
    for ((name, x), (_, y)) in files_a.iter().zip(&files_b) {
        assert!(x == y, "{name} differs between two runs with the same seed");
    }
    let split = String::from_utf8(files_a.last().unwrap().1.clone()).unwrap();
    let rooms: Vec<&str> = split.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rooms.len(), 2, "{split}");
    for line in rooms {
        let (_, which) = line.split_once(' ').unwrap();
        assert!(["train", "val", "test"].contains(&which), "{line}");
    }
    // The bundle reads back with pano's own checks: every file, 32×16.
    let dir = pano::BundleDir::open(Path::new(&a).join("room_00001")).unwrap();
    let bundle = pano::Bundle::load_all(&dir).unwrap();
    assert_eq!(bundle.size(), Some((32, 16)));
    assert_eq!(bundle.signals().len(), 8);
    // Another seed, another room.
    let c = scratch.path("c");
    assert_eq!(
        vispi(&[
            "synth", "-o", &c, "--count", "1", "--seed", "6", "--size", "16x32"
        ])
        .code,
        0
    );
    let rgb = |dir: &str| std::fs::read(Path::new(dir).join("room_00000/rgb.png")).unwrap();
    assert_ne!(rgb(&a), rgb(&c));
}

#[test]
fn one_bundle_is_room_zero_of_the_data_set() {
    let scratch = Scratch::new("single");
    let (set, single) = (scratch.path("set"), scratch.path("single"));
    let args = ["--seed", "9", "--size", "8x16", "--spp", "2"];
    assert_eq!(vispi(&[&["synth", "-o", &set][..], &args].concat()).code, 0);
    let run = vispi(&[&["synth", "-o", &single, "--bundle"][..], &args].concat());
    assert_eq!(run.code, 0, "{}", run.stderr);
    assert!(!Path::new(&single).join("split.txt").exists());
    for name in FILES {
        let a = std::fs::read(Path::new(&set).join("room_00000").join(name)).unwrap();
        let b = std::fs::read(Path::new(&single).join(name)).unwrap();
        assert!(a == b, "{name}");
    }
}

#[test]
fn one_split_is_the_same_rooms_as_in_the_whole_set() {
    let scratch = Scratch::new("split");
    let (all, test) = (scratch.path("all"), scratch.path("test"));
    let args = [
        "--count", "30", "--seed", "3", "--size", "8x16", "--spp", "1",
    ];
    assert_eq!(vispi(&[&["synth", "-o", &all][..], &args].concat()).code, 0);
    let run = vispi(&[&["synth", "-o", &test, "--split", "test"][..], &args].concat());
    assert_eq!(run.code, 0, "{}", run.stderr);
    let split = std::fs::read_to_string(Path::new(&all).join("split.txt")).unwrap();
    let tests: Vec<&str> = split
        .lines()
        .filter_map(|l| l.strip_suffix(" test"))
        .collect();
    assert!(!tests.is_empty(), "{split}");
    assert!(
        run.stdout.contains(&format!("wrote {} rooms", tests.len())),
        "{}",
        run.stdout
    );
    let listed = std::fs::read_to_string(Path::new(&test).join("split.txt")).unwrap();
    assert_eq!(
        listed.lines().filter(|l| !l.starts_with('#')).count(),
        tests.len(),
        "{listed}"
    );
    for room in &tests {
        for name in FILES {
            let a = std::fs::read(Path::new(&all).join(room).join(name)).unwrap();
            let b = std::fs::read(Path::new(&test).join(room).join(name)).unwrap();
            assert!(a == b, "{room}/{name}");
        }
    }
    let folders = std::fs::read_dir(&test)
        .unwrap()
        .filter(|e| e.as_ref().is_ok_and(|e| e.path().is_dir()));
    assert_eq!(
        folders.count(),
        tests.len(),
        "only the test rooms are written"
    );
}

#[test]
fn hdr_adds_linear_colour() {
    let scratch = Scratch::new("hdr");
    let out = scratch.path("set");
    let run = vispi(&["synth", "-o", &out, "--size", "8x16", "--hdr", "--spp", "1"]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    for name in ["rgb.exr", "empty.exr"] {
        assert!(
            Path::new(&out).join("room_00000").join(name).is_file(),
            "{name}"
        );
    }
}

#[test]
fn bad_arguments_exit_2_with_a_message() {
    let scratch = Scratch::new("bad");
    let out = scratch.path("set");
    for size in ["512x256", "256", "0x0", "axb", "4x8"] {
        let run = vispi(&["synth", "-o", &out, "--size", size]);
        assert_eq!(run.code, 2, "{size}: {}", run.stderr);
        assert!(run.stderr.contains("HEIGHTxWIDTH"), "{}", run.stderr);
    }
    let run = vispi(&["synth", "-o", &out, "--count", "0", "--size", "8x16"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("--count"), "{}", run.stderr);
    // An output path that is a file.
    let file = scratch.path("file");
    std::fs::write(&file, b"not a folder").unwrap();
    let run = vispi(&["synth", "-o", &file, "--size", "8x16"]);
    assert_eq!(run.code, 2, "{}", run.stderr);
    assert!(run.stderr.contains("which is a file"), "{}", run.stderr);
}

/// The shipped assets are what the documented command makes (plugins/synth/README.md): a change
/// to the generator or renderer must come with refreshed assets.
#[test]
fn shipped_assets_are_what_the_documented_command_writes() {
    let scratch = Scratch::new("assets");
    let out = scratch.path("synth-128");
    let run = vispi(&[
        "synth", "-o", &out, "--count", "2", "--seed", "2", "--size", "128x256",
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let shipped = Path::new(env!("CARGO_MANIFEST_DIR")).join("assets/bundles/synth-128");
    assert!(
        read_all(Path::new(&out)) == read_all(&shipped),
        "assets/bundles/synth-128 differs from `vispi synth -o … --count 2 --seed 2 --size 128x256`; \
         regenerate it as plugins/synth/README.md says"
    );
}
