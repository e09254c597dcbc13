//! What the end-to-end tests share: running the `vispi` binary and scratch folders.

#![allow(
    clippy::unwrap_used,
    clippy::expect_used,
    reason = "a test fails by panicking"
)]
#![allow(dead_code, reason = "each test binary uses its own subset")]

use std::path::Path;
use std::process::Command;

/// One finished run of the binary.
pub struct Run {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

pub fn vispi(args: &[&str]) -> Run {
    vispi_env(args, &[])
}

/// Runs `vispi` with extra environment variables. A panic in the binary fails the test whatever
/// the exit code: bad input must be answered with a message, never a panic.
pub fn vispi_env(args: &[&str], env: &[(&str, &str)]) -> Run {
    let out = Command::new(env!("CARGO_BIN_EXE_vispi"))
        .args(args)
        .envs(env.iter().copied())
        .output()
        .expect("the vispi binary runs");
    let run = Run {
        code: out.status.code().unwrap_or(-1),
        stdout: String::from_utf8_lossy(&out.stdout).into_owned(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
    };
    assert!(
        !run.stderr.contains("panicked"),
        "vispi panicked: {}",
        run.stderr
    );
    run
}

/// Asserts a bad-input failure: exit code 2 and every fragment in the message.
pub fn assert_bad_input(run: &Run, fragments: &[&str]) {
    assert_eq!(
        run.code, 2,
        "stdout: {}\nstderr: {}",
        run.stdout, run.stderr
    );
    for f in fragments {
        assert!(run.stderr.contains(f), "missing {f:?} in: {}", run.stderr);
    }
}

/// A scratch folder (`tempfile`'s) removed when the test ends, passed or failed.
pub struct Scratch(tempfile::TempDir);

impl Scratch {
    pub fn new(name: &str) -> Scratch {
        Scratch(
            tempfile::Builder::new()
                .prefix(&format!("vispi-test-{name}-"))
                .tempdir()
                .expect("a scratch folder"),
        )
    }

    /// A path inside the folder, as the string a command line takes.
    pub fn path(&self, rel: &str) -> String {
        self.0.path().join(rel).to_string_lossy().into_owned()
    }
}

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        self.0.path()
    }
}
