//! `vispi edit` in a real window: Xvfb (an X server without a screen, one per test) and Mesa's
//! software Vulkan, both installed by `.ci/setup`. The demo scene opens, a chair is placed (the
//! command a click in the asset browser sends), a screenshot is taken and checked; the mouse and
//! the keyboard (xdotool) drag a piece by the gizmo, save and undo.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::{Scratch, assert_bad_input, vispi};

fn repo(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

#[test]
fn the_editor_opens_the_demo_places_a_chair_and_shows_it() {
    let dir = Scratch::new("edit-window");
    let display = Display::start();
    let scene = dir.path("scene.ron");
    std::fs::write(
        &scene,
        format!(
            "(version: 1, source: {:?}, furniture: [(asset: {:?}, translation_m: (1.2, -1.68, -0.8))])",
            repo("assets/bundles/demo"),
            repo("assets/furniture/sofa.glb")
        ),
    )
    .unwrap();
    let chair = repo("assets/furniture/chair.glb");
    let (plain, placed) = (dir.path("plain.png"), dir.path("placed.png"));
    let common = ["--view", "top", "--frames", "6", "--size", "1280x720"];
    let args: Vec<&str> = [scene.as_str(), "--screenshot", plain.as_str()]
        .into_iter()
        .chain(common)
        .collect();
    let (code, err) = display.edit(&args);
    assert_eq!(code, 0, "{err}");
    let args: Vec<&str> = [
        scene.as_str(),
        "--screenshot",
        placed.as_str(),
        "--place",
        chair.to_str().unwrap(),
    ]
    .into_iter()
    .chain(common)
    .collect();
    let (code, err) = display.edit(&args);
    assert_eq!(code, 0, "{err}");
    let (a, b) = (
        image::open(&plain).unwrap().to_rgb8(),
        image::open(&placed).unwrap().to_rgb8(),
    );
    assert_eq!(a.dimensions(), (1280, 720));
    assert_eq!(b.dimensions(), (1280, 720));

    // The 3D view sits between the panels (x 380..990, y 30..690 at this size): the photograph's
    // floor seen from above, not a blank clear colour.
    let view = |img: &image::RgbImage| {
        let mut values = Vec::new();
        for y in (30..690).step_by(4) {
            for x in (380..990).step_by(4) {
                values.push(f64::from(img.get_pixel(x, y)[1]));
            }
        }
        values
    };
    let (va, vb) = (view(&a), view(&b));
    let mean = va.iter().sum::<f64>() / va.len() as f64;
    let sd = (va.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / va.len() as f64).sqrt();
    assert!(
        sd > 8.0,
        "the 3D view is flat (mean {mean:.1}, sd {sd:.1}): nothing drawn"
    );
    let clear = a.get_pixel(640, 360).0;
    assert_ne!(
        clear,
        [43, 44, 47],
        "Bevy's default clear colour covers the view"
    );
    // The panels are egui's dark grey.
    assert_eq!(a.get_pixel(100, 650).0, [27, 27, 27]);
    // The placed chair (and its gizmo, since a placed piece is selected) changes the view.
    let changed = va
        .iter()
        .zip(&vb)
        .filter(|(x, y)| (*x - *y).abs() > 24.0)
        .count();
    let share = changed as f64 / va.len() as f64;
    assert!(
        share > 0.002,
        "the chair changed only {:.3} % of the view",
        share * 100.0
    );
    assert!(
        share < 0.2,
        "placing a chair changed {:.1} % of the view",
        share * 100.0
    );
}

#[test]
fn bad_paths_are_refused_before_a_window_opens() {
    let run = vispi(&["edit", "/no/such/scene.ron"]);
    assert_bad_input(&run, &["/no/such/scene.ron", "no such file"]);
    let dir = Scratch::new("edit-bad");
    let scene = dir.path("bad.ron");
    std::fs::write(&scene, "(version: 1, source: \"x\"").unwrap();
    let run = vispi(&["edit", &scene, "--screenshot", &dir.path("shot.jpg")]);
    assert_bad_input(&run, &["shot.jpg", "expected a .png"]);
}

/// An X server of the test's own (`Xvfb -displayfd`), so xdotool can reach the window; stopped
/// when dropped.
struct Display {
    server: std::process::Child,
    name: String,
}

impl Display {
    fn start() -> Display {
        use std::io::BufRead;
        let mut server = Command::new("Xvfb")
            .args([
                "-displayfd",
                "1",
                "-screen",
                "0",
                "1280x720x24",
                "-nolisten",
                "tcp",
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::null())
            .spawn()
            .expect("Xvfb runs (installed by .ci/setup)");
        let mut line = String::new();
        std::io::BufReader::new(server.stdout.take().unwrap())
            .read_line(&mut line)
            .unwrap();
        let number: u32 = line.trim().parse().expect("Xvfb prints its display number");
        Display {
            server,
            name: format!(":{number}"),
        }
    }

    /// Runs xdotool on this display: real X input events, as a mouse and a keyboard give.
    fn xdotool(&self, args: &[&str]) {
        let status = Command::new("xdotool")
            .args(args)
            .env("DISPLAY", &self.name)
            .status()
            .expect("xdotool runs (installed by .ci/setup)");
        assert!(status.success(), "xdotool {args:?}");
    }

    /// `vispi edit ARGS` on this display, run to its end (a scripted screenshot): the exit code
    /// and stderr.
    fn edit(&self, args: &[&str]) -> (i32, String) {
        let out = Command::new(env!("CARGO_BIN_EXE_vispi"))
            .arg("edit")
            .args(args)
            .env("DISPLAY", &self.name)
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert!(
            !stderr.contains("panicked"),
            "the editor panicked: {stderr}"
        );
        (out.status.code().unwrap_or(-1), stderr)
    }

    /// Gives the editor's window the keyboard.
    fn focus(&self) {
        self.xdotool(&[
            "search",
            "--onlyvisible",
            "--name",
            ".",
            "windowfocus",
            "--sync",
        ]);
    }

    /// Ctrl+`key` typed into the editor's window, which gets the keyboard first (there is no
    /// window manager to give it). Ctrl is held for a second around the key, as a hand holds it:
    /// a software-rendered frame takes up to a second, and a chord pressed and let go within
    /// one frame is a key without Ctrl by the time the frame reads it.
    fn ctrl(&self, key: &str) {
        self.focus();
        self.xdotool(&["keydown", "ctrl"]);
        pause(1.0);
        self.xdotool(&["keydown", key]);
        pause(1.0);
        self.xdotool(&["keyup", key]);
        pause(0.5);
        self.xdotool(&["keyup", "ctrl"]);
    }
}

impl Drop for Display {
    fn drop(&mut self) {
        let _ = self.server.kill();
        let _ = self.server.wait();
    }
}

/// The editor running on a display, its log lines arriving on a channel; killed when dropped.
struct Editor {
    child: std::process::Child,
    lines: std::sync::mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl Editor {
    fn start(display: &Display, args: &[&str]) -> Editor {
        use std::io::BufRead;
        // Preferences, the recent list and recovery files of scenes never saved stay in the
        // test's own folders, not the user's.
        let home = std::env::temp_dir().join(format!("vispi-test-home-{}", std::process::id()));
        let mut child = Command::new(env!("CARGO_BIN_EXE_vispi"))
            .arg("edit")
            .args(args)
            .env("DISPLAY", &display.name)
            .env("XDG_CONFIG_HOME", home.join("config"))
            .env("XDG_CACHE_HOME", home.join("cache"))
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let stderr = child.stderr.take().unwrap();
        let (send, lines) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::BufReader::new(stderr)
                .lines()
                .map_while(Result::ok)
            {
                if send.send(line).is_err() {
                    break;
                }
            }
        });
        Editor {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// Waits (two minutes at most) for a log line containing `what`.
    fn wait_for(&mut self, what: &str) {
        if !self.saw_within(what, 120.0) {
            panic!(
                "no {what:?} from the editor; it said:\n{}",
                self.seen.join("\n")
            );
        }
    }

    /// Whether a log line containing `what` comes within `seconds`.
    fn saw_within(&mut self, what: &str, seconds: f64) -> bool {
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs_f64(seconds);
        loop {
            let left = deadline.saturating_duration_since(std::time::Instant::now());
            match self.lines.recv_timeout(left) {
                Ok(line) => {
                    assert!(!line.contains("panicked"), "the editor panicked: {line}");
                    let found = line.contains(what);
                    self.seen.push(line);
                    if found {
                        return true;
                    }
                }
                Err(_) => return false,
            }
        }
    }
}

impl Drop for Editor {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

fn pause(seconds: f64) {
    std::thread::sleep(std::time::Duration::from_secs_f64(seconds));
}

/// Issue 8, item 10, with real input: the mouse (xdotool, through X, winit and Bevy's input, into
/// Bevy's transform gizmo) drags the selected sofa by its X arrow in the top view; a second drag
/// far past the wall leaves it against the wall; Ctrl+Z (the keyboard) undoes that drag alone;
/// Ctrl+S saves each state, which is read back from the file.
#[test]
fn the_mouse_drags_the_sofa_by_the_gizmo_against_the_wall_and_the_keyboard_undoes_it() {
    let dir = Scratch::new("edit-drag");
    let scene = dir.path("scene.ron");
    let sofa = repo("assets/furniture/sofa.glb");
    let start = [1.2f32, -1.68, -0.8];
    std::fs::write(
        &scene,
        format!(
            "(version: 1, source: {:?}, furniture: [(asset: {sofa:?}, translation_m: ({}, {}, {}))])",
            repo("assets/bundles/demo"),
            start[0],
            start[1],
            start[2],
        ),
    )
    .unwrap();
    let display = Display::start();
    let view = ["--view", "top", "--size", "1280x720"];

    // A scene that does not parse opens the window, shows why, and the scripted run exits 2
    // naming the line and column.
    let broken = dir.path("broken.ron");
    std::fs::write(
        &broken,
        "(version: 1, source: \"x\", furniture: [(asset: \"a.glb\", translation_m: [1, 2, 3])])",
    )
    .unwrap();
    let shot = dir.path("broken.png");
    let (code, err) = display.edit(&[&broken, "--screenshot", &shot, "--frames", "2"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("broken.ron:1:"), "{err}");

    // Where the gizmo's X arrow is drawn: the pixels in its colour (Bevy's COLOR_X, sRGB
    // (1, 0, 0.49)) that selecting the sofa added to the top view.
    let (plain, selected) = (dir.path("plain.png"), dir.path("selected.png"));
    let shot = |path: &str, extra: &[&str]| {
        let args: Vec<&str> = [scene.as_str(), "--screenshot", path, "--frames", "6"]
            .into_iter()
            .chain(view)
            .chain(extra.iter().copied())
            .collect();
        let (code, err) = display.edit(&args);
        assert_eq!(code, 0, "{err}");
        image::open(path).unwrap().to_rgb8()
    };
    let (a, b) = (shot(&plain, &[]), shot(&selected, &["--select", "0"]));
    let (mut sum, mut count) = ((0.0, 0.0), 0u32);
    for (x, y, p) in b.enumerate_pixels() {
        let [r, g, bl] = p.0;
        let magenta = r > 180 && g < 90 && (70..=190).contains(&bl);
        if magenta && (380..990).contains(&x) && a.get_pixel(x, y) != p {
            sum = (sum.0 + f64::from(x), sum.1 + f64::from(y));
            count += 1;
        }
    }
    assert!(
        count > 30,
        "no X arrow found in {selected} ({count} pixels)"
    );
    let (ax, ay) = (
        (sum.0 / f64::from(count)).round() as i32,
        (sum.1 / f64::from(count)).round() as i32,
    );

    let mut editor = Editor::start(
        &display,
        &[&[scene.as_str(), "--select", "0"], &view[..]].concat(),
    );
    editor.wait_for("open: 1 pieces");
    pause(3.0);
    let saved = |editor: &mut Editor| -> [f32; 3] {
        display.ctrl("s");
        editor.wait_for("saved");
        scene::Scene::load(Path::new(&scene))
            .unwrap()
            .file
            .furniture[0]
            .translation_m
    };
    // Press on the arrow, move right in steps (the top view has +X to the right), let go.
    let drag = |from: i32, to: i32| {
        display.xdotool(&["mousemove", &from.to_string(), &ay.to_string()]);
        pause(1.5);
        display.xdotool(&["mousedown", "1"]);
        pause(1.5);
        for i in 1..=6 {
            let x = from + (to - from) * i / 6;
            display.xdotool(&["mousemove", &x.to_string(), &ay.to_string()]);
            pause(0.8);
        }
        pause(1.0);
        display.xdotool(&["mouseup", "1"]);
        pause(2.0);
    };
    drag(ax, ax + 120);
    let moved = saved(&mut editor);
    assert!(
        moved[0] > start[0] + 0.1,
        "the drag did not move the sofa: {moved:?}"
    );
    assert!(
        (moved[2] - start[2]).abs() < 0.01,
        "the X arrow moved it in z: {moved:?}"
    );
    assert!(
        (moved[1] - start[1]).abs() < 0.02,
        "off the floor: {moved:?}"
    );

    // Far past the +X wall: the sofa stops against it.
    drag(ax + 120, 1270);
    let against = saved(&mut editor);
    let room = Scratch::new("edit-drag-room");
    let run = common::vispi(&[
        "room",
        repo("assets/bundles/demo").to_str().unwrap(),
        "-o",
        &room.path(""),
    ]);
    assert_eq!(run.code, 0, "{}", run.stderr);
    let layout = room::build::read_layout(&room.join("layout.ron")).unwrap();
    let wall_x = layout.walls.iter().map(|c| c.x).fold(f32::MIN, f32::max);
    let (_, hi) = furniture::Model::load(&sofa).unwrap().bounds();
    let front = against[0] + hi.x;
    assert!(
        front <= wall_x + 0.01 && front >= wall_x - 0.1,
        "the sofa's side at x = {front:.3} m, the wall at {wall_x:.3} m"
    );
    assert!((against[2] - start[2]).abs() < 0.01, "{against:?}");

    // Ctrl+Z undoes the second drag as one edit, and only it.
    display.ctrl("z");
    pause(2.0);
    let undone = saved(&mut editor);
    for k in 0..3 {
        assert!(
            (undone[k] - moved[k]).abs() < 1e-3,
            "undo gave {undone:?}, not {moved:?}"
        );
    }
}

/// Issue 22, item 4, with real input: `M` opens the mask painter over the photograph, the mouse
/// paints a stroke with the brush, Enter applies it (saved beside the scene, the room emptied
/// again with it), Ctrl+Z and Ctrl+Y undo and redo it as one edit, Ctrl+S saves the scene
/// naming the mask, and the scene opens again with it.
#[test]
fn a_mask_painted_with_the_brush_is_applied_undone_saved_and_opened_again() {
    let dir = Scratch::new("edit-paint");
    let scene = dir.path("room.ron");
    std::fs::write(
        &scene,
        format!("(version: 1, source: {:?})", repo("assets/bundles/demo")),
    )
    .unwrap();
    let display = Display::start();
    let size = ["--size", "1280x720"];
    let mut editor = Editor::start(&display, &[&[scene.as_str()], &size[..]].concat());
    editor.wait_for("open: 0 pieces");
    pause(3.0);
    display.focus();
    display.xdotool(&["mousemove", "640", "360"]);
    display.xdotool(&["key", "m"]);
    pause(6.0);
    // The photo fills the painter's middle (about x 128–1152, y 105–617 at this size): a
    // stroke across it at mid-height, in steps as a hand moves.
    display.xdotool(&["mousemove", "300", "360"]);
    pause(1.0);
    display.xdotool(&["mousedown", "1"]);
    pause(1.0);
    for i in 1..=8 {
        let x = 300 + 700 * i / 8;
        display.xdotool(&["mousemove", &x.to_string(), "360"]);
        pause(0.5);
    }
    pause(1.0);
    display.xdotool(&["mouseup", "1"]);
    pause(2.0);
    display.xdotool(&["key", "Return"]);
    editor.wait_for("mask drawn:");
    editor.wait_for("new signals");
    let masks: Vec<PathBuf> = std::fs::read_dir(dir.path(""))
        .unwrap()
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            name.starts_with("room.mask-") && name.ends_with(".png")
        })
        .collect();
    assert_eq!(masks.len(), 1, "{masks:?}");
    let mask = image::open(&masks[0]).unwrap().to_luma8();
    assert_eq!(
        mask.dimensions(),
        (512, 256),
        "the mask is in the photo's frame"
    );
    // The stroke is a band across the middle that the network's suggestion did not have.
    let (w, h) = mask.dimensions();
    let row = (0..h)
        .max_by_key(|&y| (0..w).filter(|&x| mask.get_pixel(x, y)[0] > 127).count())
        .unwrap();
    let across = (0..w).filter(|&x| mask.get_pixel(x, row)[0] > 127).count();
    assert!(
        across as f64 > 0.5 * f64::from(w) && (row as f64 - f64::from(h) / 2.0).abs() < 40.0,
        "no stroke across the middle: row {row} has {across} of {w} marked"
    );

    // Escape closes the painter; the editor's shortcuts are back.
    display.xdotool(&["key", "Escape"]);
    pause(2.0);
    display.ctrl("z");
    editor.wait_for("undid Empty the room with");
    editor.wait_for("emptying the room with the network's mask");
    display.ctrl("y");
    editor.wait_for("redid Empty the room with");
    editor.wait_for("emptying the room with");
    display.ctrl("s");
    editor.wait_for("saved");
    let saved = scene::Scene::load(Path::new(&scene)).unwrap();
    let name = masks[0].file_name().unwrap();
    assert_eq!(saved.file.mask.as_deref(), Some(Path::new(name)));
    assert!(saved.file.mask_replaces && !saved.mask_missing);
    drop(editor);

    // Opened again, with its mask and no warning.
    let mut again = Editor::start(&display, &[&[scene.as_str()], &size[..]].concat());
    again.wait_for("open: 0 pieces");
    pause(2.0);
    assert!(
        !again.seen.iter().any(|l| l.contains("missing")),
        "{:?}",
        again.seen
    );
}

/// CPU seconds the process `pid` has used (user and system), from `/proc/PID/stat`.
fn cpu_seconds(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap();
    // The fields after the command (in parentheses, which may hold spaces): utime and stime are
    // the 12th and 13th of them, in clock ticks (100 a second on Linux).
    let after = &stat[stat.rfind(')').unwrap() + 2..];
    let fields: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = fields[11].parse::<f64>().unwrap() + fields[12].parse::<f64>().unwrap();
    ticks / 100.0
}

/// Issue 23, item 1: left alone, the editor sleeps (it draws no frames, so it uses no CPU);
/// the mouse over the view wakes it, and it sleeps again once the input stops.
#[test]
fn the_editor_sleeps_when_idle_and_wakes_on_input() {
    let display = Display::start();
    let demo = repo("scenes/demo.ron");
    let mut editor = Editor::start(&display, &[demo.to_str().unwrap(), "--size", "1280x720"]);
    editor.wait_for("open: 9 pieces");
    let pid = editor.child.id();
    let idle = |what: &str| {
        // The work the last input started finishes first (pieces read, pipelines compiled,
        // the room emptied: seconds, more on a loaded machine with other editors under test).
        let settling = std::time::Instant::now();
        loop {
            let before = cpu_seconds(pid);
            pause(1.0);
            if cpu_seconds(pid) - before < 0.05 || settling.elapsed().as_secs() > 90 {
                break;
            }
        }
        let before = cpu_seconds(pid);
        pause(3.0);
        let used = cpu_seconds(pid) - before;
        assert!(
            used < 0.15,
            "{what}: {used:.2} CPU seconds in 3 s with nothing happening"
        );
    };
    idle("after opening");
    let before = cpu_seconds(pid);
    for i in 0..12 {
        let x = 500 + 15 * i;
        display.xdotool(&["mousemove", &x.to_string(), "400"]);
        pause(0.25);
    }
    pause(1.0);
    let used = cpu_seconds(pid) - before;
    assert!(
        used > 0.3,
        "the mouse over the view woke nothing: {used:.2} CPU seconds"
    );
    idle("after the mouse stopped");
}

/// Issue 25: the editor killed (`kill -9`) a second after an autosave loses nothing: started
/// again with `--recover` it has the work back; Ctrl+Q then asks, Esc keeps it open, Ctrl+Q and
/// Enter save and close it, and the recovery file goes with the save.
#[test]
fn work_autosaved_before_a_kill_is_recovered_and_quitting_asks_to_save() {
    let display = Display::start();
    let dir = Scratch::new("edit-recover");
    let scene = dir.path("scene.ron");
    let mut demo = scene::Scene::load(&repo("scenes/demo.ron")).unwrap();
    demo.save_as(Path::new(&scene)).unwrap();
    let recovery = format!("{scene}.autosave");
    let pieces = |path: &str| {
        let text = std::fs::read_to_string(path).unwrap();
        match editor::recovery::RecoveryFile::from_ron(&text) {
            Ok(r) => r.file.furniture.len(),
            Err(_) => scene::SceneFile::from_ron(Path::new(path), &text)
                .unwrap()
                .furniture
                .len(),
        }
    };
    let size = ["--size", "1280x720"];
    let mut editor = Editor::start(
        &display,
        &[
            &[scene.as_str(), "--autosave", "1", "--select", "0"],
            &size[..],
        ]
        .concat(),
    );
    editor.wait_for("open: 9 pieces");
    pause(3.0);
    // Delete, pressed again while nothing is autosaved (a key can be lost on a loaded machine;
    // once the piece is gone nothing is selected, so a second press deletes nothing).
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(90);
    'deleted: loop {
        display.focus();
        display.xdotool(&["key", "Delete"]);
        let pressed = std::time::Instant::now();
        while pressed.elapsed().as_secs() < 20 {
            if Path::new(&recovery).exists() {
                break 'deleted;
            }
            pause(0.2);
        }
        assert!(
            std::time::Instant::now() < deadline,
            "no autosave after Delete"
        );
    }
    pause(1.0);
    editor.child.kill().unwrap();
    let _ = editor.child.wait();
    assert_eq!(pieces(&scene), 9, "the scene file is as saved");
    assert_eq!(pieces(&recovery), 8, "the recovery file holds the deletion");

    let mut again = Editor::start(
        &display,
        &[&[scene.as_str(), "--recover"], &size[..]].concat(),
    );
    again.wait_for("recovered the work autosaved");
    pause(3.0);
    // Ctrl+Q asks (a chord can come apart on a loaded machine, where a frame takes seconds: it
    // is pressed again until the editor asks).
    let ask = |editor: &mut Editor| {
        for _ in 0..4 {
            display.ctrl("q");
            if editor.saw_within("has unsaved changes", 15.0) {
                return;
            }
        }
        panic!(
            "Ctrl+Q never asked; the editor said:\n{}",
            editor.seen.join("\n")
        );
    };
    ask(&mut again);
    display.xdotool(&["key", "Escape"]);
    again.wait_for("closing cancelled");
    assert!(again.child.try_wait().unwrap().is_none(), "Esc closed it");
    ask(&mut again);
    display.xdotool(&["key", "Return"]);
    again.wait_for("saved");
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(30);
    let status = loop {
        if let Some(status) = again.child.try_wait().unwrap() {
            break status;
        }
        assert!(
            std::time::Instant::now() < deadline,
            "the editor did not close"
        );
        pause(0.2);
    };
    assert!(status.success(), "{status}");
    assert_eq!(pieces(&scene), 8, "saved on the way out");
    assert!(
        !Path::new(&recovery).exists(),
        "the recovery file outlived the save"
    );
}
