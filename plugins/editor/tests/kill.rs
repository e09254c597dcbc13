//! Saves and autosaves survive `kill -9` at any instant.
//!
//! This binary runs itself as a child that edits a scene in a loop, autosaving every change and
//! saving every third one, and saying on stdout what it starts and finishes. The parent kills it
//! (SIGKILL) at a random instant, many times, and after each kill checks what a designer would
//! find: the scene file parses and is the last completed save (or the one that was being
//! written), its `.bak` parses, and the work a recovery file offers is the newest autosaved work
//! not saved since (or the autosave that was being written), never older and never torn.
//!
//! `KILLS=n` sets how many kills (default 200); the seed is printed so a failure replays.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use editor::Document;
use editor::recovery::{self, Autosave, Outcome, RecoveryFile};
use scene::{Piece, Scene, SceneFile};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let [_, flag, dir] = &args[..]
        && flag == "--child"
    {
        child(Path::new(dir));
        return;
    }
    if let Err(why) = parent() {
        eprintln!("kill test failed: {why}");
        std::process::exit(1);
    }
}

/// The scene at step `i`: one piece whose x is `i`.
fn state(i: u32) -> SceneFile {
    let mut file = SceneFile::new("bundle");
    file.furniture.push(Piece {
        asset: "chair.glb".into(),
        name: Some(format!("step {i}")),
        translation_m: [i as f32, 0.0, 0.0],
        rotation_deg: [0.0; 3],
        scale: [1.0; 3],
        material: None,
    });
    file
}

fn step_of(file: &SceneFile) -> Option<u32> {
    let x = file.furniture.first()?.translation_m[0];
    let i = x as u32;
    (*file == state(i)).then_some(i)
}

fn say(line: String) {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    let _ = writeln!(out, "{line}");
    let _ = out.flush();
}

fn child(dir: &Path) {
    let path = dir.join("room.ron");
    let Ok(scene) = Scene::load(&path) else {
        say("cannot load".into());
        return;
    };
    let mut doc = Document::open(scene);
    let mut autosave = Autosave::new(Some(Duration::ZERO));
    for i in 1.. {
        doc.edit("Move", |f| *f = state(i));
        say(format!("edit {i}"));
        autosave.follow(&doc);
        let start = Instant::now();
        loop {
            let written = autosave
                .follow(&doc)
                .iter()
                .any(|o| matches!(o, Outcome::Written { .. }));
            if written {
                break;
            }
            if start.elapsed() > Duration::from_secs(5) {
                say("autosave never came".into());
                return;
            }
            std::thread::yield_now();
        }
        say(format!("autosaved {i}"));
        if i % 3 == 0 {
            say(format!("saving {i}"));
            if doc.save().is_err() {
                say("save failed".into());
                return;
            }
            say(format!("saved {i}"));
            autosave.follow(&doc);
        }
    }
}

/// What the child said before it died.
#[derive(Debug, Default)]
struct Log {
    saved: u32,
    saving: Option<u32>,
    autosaved: u32,
    autosaving: Option<u32>,
}

fn read_log(lines: &[String]) -> Result<Log, String> {
    let mut log = Log::default();
    for line in lines {
        let (what, i) = line
            .split_once(' ')
            .and_then(|(w, i)| Some((w, i.parse::<u32>().ok()?)))
            .ok_or_else(|| format!("the child said {line:?}"))?;
        match what {
            "edit" => log.autosaving = Some(i),
            "autosaved" => (log.autosaved, log.autosaving) = (i, None),
            "saving" => log.saving = Some(i),
            "saved" => (log.saved, log.saving) = (i, None),
            _ => return Err(format!("the child said {line:?}")),
        }
    }
    Ok(log)
}

/// Checks the folder after a kill against what the child said; which instant the kill landed in.
fn check(dir: &Path, log: &Log) -> Result<&'static str, String> {
    let path = dir.join("room.ron");
    let on_disk = Scene::load(&path)
        .map_err(|e| format!("the scene: {e}"))?
        .file;
    let s = step_of(&on_disk).ok_or("the scene is none of the saved states")?;
    if s != log.saved && Some(s) != log.saving {
        return Err(format!(
            "the scene holds step {s}; the last save was {} (in flight: {:?})",
            log.saved, log.saving
        ));
    }
    let bak = scene::bak_path(&path);
    if bak.exists() {
        let old = Scene::load(&bak)
            .map_err(|e| format!("the .bak: {e}"))?
            .file;
        step_of(&old)
            .filter(|&b| b <= s)
            .ok_or("the .bak is no earlier save")?;
    }
    for candidate in recovery::candidates(&path) {
        if let Ok(text) = std::fs::read_to_string(&candidate) {
            RecoveryFile::from_ron(&text).map_err(|e| format!("{}: {e}", candidate.display()))?;
        }
    }
    let offered = recovery::find(&path, Some(&on_disk))
        .map(|f| step_of(&f.file).ok_or("the recovery file is none of the states"))
        .transpose()?;
    let newest = (log.autosaved > s).then_some(log.autosaved);
    let ok = match (offered, newest) {
        (Some(r), Some(n)) => r == n || Some(r) == log.autosaving,
        (Some(r), None) => Some(r) == log.autosaving && r > s,
        (None, None) => true,
        (None, Some(_)) => false,
    };
    if !ok {
        return Err(format!(
            "recovery offers {offered:?}; the newest autosaved work not saved is {newest:?} \
             (in flight: {:?}, saved {s})",
            log.autosaving
        ));
    }
    Ok(if log.saving.is_some() {
        "during a save"
    } else if log.autosaving.is_some() {
        "during an autosave"
    } else {
        "between writes"
    })
}

fn parent() -> Result<(), String> {
    let kills: u32 = std::env::var("KILLS")
        .ok()
        .and_then(|k| k.parse().ok())
        .unwrap_or(200);
    let seed = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(1, |d| d.as_nanos() as u64 | 1);
    let mut rng = seed;
    let mut next = move || {
        rng ^= rng << 13;
        rng ^= rng >> 7;
        rng ^= rng << 17;
        rng
    };
    let me = std::env::current_exe().map_err(|e| e.to_string())?;
    let dir: PathBuf = std::env::temp_dir().join(format!("vispi-kill-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).map_err(|e| e.to_string())?;
    let mut landed: std::collections::BTreeMap<&str, u32> = Default::default();
    let (mut steps, mut saves) = (0, 0);
    for kill in 0..kills {
        // Every round starts from a saved scene and no recovery file, as a fresh session would.
        let scene_path = dir.join("room.ron");
        for stale in recovery::candidates(&scene_path) {
            let _ = std::fs::remove_file(stale);
        }
        let _ = std::fs::remove_file(scene::bak_path(&scene_path));
        pano::atomic::write(&scene_path, state(0).to_ron().as_bytes())
            .map_err(|e| e.to_string())?;
        let mut child = Command::new(&me)
            .arg("--child")
            .arg(&dir)
            .stdout(Stdio::piped())
            .spawn()
            .map_err(|e| e.to_string())?;
        let stdout = child.stdout.take().ok_or("no stdout")?;
        let reader = std::thread::spawn(move || {
            BufReader::new(stdout)
                .lines()
                .map_while(Result::ok)
                .collect::<Vec<_>>()
        });
        // Somewhere in the first few dozen steps, at any instant.
        std::thread::sleep(Duration::from_micros(2_000 + next() % 60_000));
        child.kill().map_err(|e| e.to_string())?;
        let _ = child.wait();
        let lines = reader.join().map_err(|_| "the reader panicked")?;
        let log = read_log(&lines)?;
        let at = check(&dir, &log).map_err(|e| {
            format!(
                "kill {kill} (seed {seed}): {e}; the child said {:?}",
                lines.last()
            )
        })?;
        *landed.entry(at).or_default() += 1;
        steps += log.autosaving.unwrap_or(log.autosaved);
        saves += log.saved / 3;
    }
    let _ = std::fs::remove_dir_all(&dir);
    println!(
        "kill test: {kills} kills (seed {seed}) over {steps} edits and {saves} saves; \
         landed {landed:?}; after each the scene, its .bak and the recovery file checked"
    );
    for at in ["during a save", "during an autosave"] {
        if landed.get(at).copied().unwrap_or(0) == 0 {
            return Err(format!(
                "no kill landed {at}: the test proves nothing there"
            ));
        }
    }
    Ok(())
}
