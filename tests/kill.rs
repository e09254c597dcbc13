//! Issue 25, item 2: `vispi` commands killed (SIGKILL) while they write leave what was there
//! readable: every signal, report, layout, light file and mesh is the old one or the new one,
//! never half of either.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Instant;

use common::Scratch;

fn start(args: &[&str]) -> std::process::Child {
    Command::new(env!("CARGO_BIN_EXE_vispi"))
        .args(args)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap()
}

/// Every file of the bundle folder `dir` read by what reads it; why one does not read.
fn check(dir: &Path) -> Result<usize, String> {
    let bundle = pano::BundleDir::open(dir).map_err(|e| e.to_string())?;
    pano::Bundle::load_all(&bundle).map_err(|e| e.to_string())?;
    let mut read = 0;
    for entry in std::fs::read_dir(dir).unwrap().flatten() {
        let path = entry.path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with('.') {
            continue; // A write's temporary file, never read as a signal.
        }
        let text = || std::fs::read_to_string(&path).map_err(|e| format!("{name}: {e}"));
        let ok = match path.extension().and_then(|e| e.to_str()) {
            Some("json") => serde_json::from_str::<serde_json::Value>(&text()?).is_ok(),
            Some("ron") if name == "layout.ron" => room::build::read_layout(&path).is_ok(),
            Some("ron") if name == "lights.ron" => {
                lighting::LightsFile::from_ron(&path, &text()?).is_ok()
            }
            Some("ron") => ron::from_str::<ron::Value>(&text()?).is_ok(),
            Some("glb") => gltf::Gltf::from_slice(&std::fs::read(&path).unwrap()).is_ok(),
            Some("png" | "exr") => image_or_exr(&path),
            _ => true,
        };
        if !ok {
            return Err(format!("{name} does not read"));
        }
        read += 1;
    }
    Ok(read)
}

fn image_or_exr(path: &Path) -> bool {
    if path.extension().is_some_and(|e| e == "exr") {
        exr::meta::MetaData::read_from_file(path, false).is_ok()
            && exr::prelude::read_all_data_from_file(path).is_ok()
    } else {
        image::open(path).is_ok()
    }
}

#[test]
fn commands_killed_while_writing_leave_every_file_readable() {
    let dir = Scratch::new("kill-cli");
    let out = dir.path("bundle");
    let steps: [Vec<String>; 3] = [
        ["synth", "--bundle", "--size", "256x512", "-o", &out]
            .map(String::from)
            .to_vec(),
        ["fit-lights", &out, "-o", &out].map(String::from).to_vec(),
        ["room", &out].map(String::from).to_vec(),
    ];
    // What was there before: every step run to its end, timed.
    let mut took = Vec::new();
    for step in &steps {
        let args: Vec<&str> = step.iter().map(String::as_str).collect();
        let t = Instant::now();
        assert!(start(&args).wait().unwrap().success(), "{args:?}");
        took.push(t.elapsed());
    }
    let files = check(Path::new(&out)).unwrap();
    let mut rng = 0x9e37_79b9_7f4a_7c15_u64;
    let (mut kills, mut mid_run) = (0, 0);
    for round in 0..45 {
        let i = round % steps.len();
        let mut args: Vec<String> = steps[i].clone();
        if i == 0 {
            // Another room each time, so the new files differ from the old.
            args.extend(["--seed".into(), round.to_string()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        let at = took[i].mul_f64((rng % 1000) as f64 / 1000.0);
        let mut child = start(&args);
        std::thread::sleep(at);
        if child.try_wait().unwrap().is_none() {
            mid_run += 1;
        }
        child.kill().unwrap();
        let _ = child.wait();
        kills += 1;
        if let Err(why) = check(Path::new(&out)) {
            panic!("killed {args:?} after {at:?}: {why}");
        }
        // A later step reads what an earlier one wrote: the folder stays usable.
        if i == steps.len() - 1 {
            for step in &steps[1..] {
                let args: Vec<&str> = step.iter().map(String::as_str).collect();
                assert!(
                    start(&args).wait().unwrap().success(),
                    "{args:?} after a kill"
                );
            }
        }
    }
    println!(
        "{kills} kills ({mid_run} while the command ran), {files} files read after each: synth \
         {:?}, fit-lights {:?}, room {:?} a run",
        took[0], took[1], took[2]
    );
    assert!(
        mid_run > kills / 2,
        "too few kills landed while a command ran"
    );
}
