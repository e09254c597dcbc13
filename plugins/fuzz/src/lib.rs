//! # fuzz: every loader fuzzed, on stable Rust
//!
//! Each [`targets::Target`] is one file VISPI reads (scene, group, layout, lights, recovery,
//! PNG, JPEG and EXR signals of a bundle, glTF/GLB furniture, the ONNX contract). It starts from a
//! seed corpus of the project's own files and small ones made here, and runs mutations of them
//! (bit flips, interesting integers and numbers, cuts, repeats, splices of two seeds; text formats
//! also get tokens replaced) through the loader, checking three things for every input:
//!
//! * **no panic**: the loader returns a value or an error; a panic is a finding, its input saved;
//! * **no unbounded allocation**: [`alloc::Capped`] is the fuzz binary's allocator, and a single
//!   allocation over [`ALLOC_CAP`] aborts the run with the input saved (a header that claims a
//!   huge size must be refused before anything is allocated for it);
//! * **no hang**: a watchdog aborts the run, the input saved, when one input takes longer than
//!   [`TIME_LIMIT`].
//!
//! A target may check more than that: the text formats also check that what they read is written
//! back to text that reads as the same.
//!
//! Mutation is blind (no coverage feedback: stable Rust has no sanitizer coverage), seeded, and
//! so replayable: `vispi-fuzz --seed S TARGET` runs the same inputs again.

pub mod alloc;
pub mod targets;

use std::panic::AssertUnwindSafe;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// The largest single allocation a loader may make on a fuzzed input: far more than any seed
/// needs, far less than a forged header asks for.
pub const ALLOC_CAP: usize = 1 << 30;

/// The longest one input may take.
pub const TIME_LIMIT: Duration = Duration::from_secs(10);

/// Inputs grow by insertion up to this size.
pub const MAX_INPUT: usize = 4 << 20;

/// A small, fast, seeded generator (xorshift64*).
#[derive(Debug, Clone)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed | 1)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }

    /// A number in `0..n` (`n` > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

const INTERESTING_32: [u32; 12] = [
    0,
    1,
    0x7f,
    0x80,
    0xff,
    0xffff,
    0x1_0000,
    0x7fff_ffff,
    0x8000_0000,
    0xffff_fffe,
    0xffff_ffff,
    0x4000_0000,
];

const INTERESTING_TEXT: [&str; 18] = [
    "0",
    "-0",
    "-1",
    "1e39",
    "-1e39",
    "1e-45",
    "NaN",
    "inf",
    "-inf",
    "4294967296",
    "18446744073709551616",
    "99999999999999999999999",
    "0.0",
    "()",
    "[]",
    "\"\"",
    "None",
    "\"../../../../../../etc/passwd\"",
];

/// One mutation of `input`, from `seeds` for splices; `text` adds token-level changes.
pub fn mutate(input: &[u8], seeds: &[Vec<u8>], rng: &mut Rng, text: bool) -> Vec<u8> {
    let mut out = input.to_vec();
    let rounds = 1 + rng.below(4);
    for _ in 0..rounds {
        let n = out.len();
        let kinds = if text { 10 } else { 8 };
        match rng.below(kinds) {
            0 if n > 0 => {
                let i = rng.below(n);
                out[i] ^= 1 << rng.below(8);
            }
            1 if n > 0 => {
                let i = rng.below(n);
                out[i] = [0u8, 0xff, 0x7f, 0x80, b'0', b'9'][rng.below(6)];
            }
            2 if n >= 4 => {
                let i = rng.below(n - 3);
                let v = INTERESTING_32[rng.below(INTERESTING_32.len())];
                let bytes = if rng.below(2) == 0 {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                };
                out[i..i + 4].copy_from_slice(&bytes);
            }
            3 if n > 0 => {
                // Cut a range out.
                let i = rng.below(n);
                let len = 1 + rng.below((n - i).min(64));
                out.drain(i..i + len);
            }
            4 if n > 0 && n < MAX_INPUT => {
                // Repeat a range.
                let i = rng.below(n);
                let len = 1 + rng.below((n - i).min(256));
                let chunk = out[i..i + len].to_vec();
                let at = rng.below(n + 1);
                out.splice(at..at, chunk);
            }
            5 if n < MAX_INPUT => {
                let at = rng.below(n + 1);
                let len = 1 + rng.below(16);
                let bytes: Vec<u8> = (0..len).map(|_| rng.next_u64() as u8).collect();
                out.splice(at..at, bytes);
            }
            6 if n > 0 => {
                // Cut short.
                out.truncate(rng.below(n));
            }
            7 if !seeds.is_empty() && n > 0 => {
                // Splice: this input's head, another seed's tail.
                let other = &seeds[rng.below(seeds.len())];
                if !other.is_empty() {
                    let (a, b) = (rng.below(n), rng.below(other.len()));
                    out.truncate(a);
                    out.extend_from_slice(&other[b..]);
                }
            }
            8 => replace_token(&mut out, rng),
            9 if n > 0 => {
                // A whole line again, elsewhere.
                let lines: Vec<&[u8]> = out.split(|&b| b == b'\n').collect();
                let line = lines[rng.below(lines.len())].to_vec();
                let at = rng.below(n + 1);
                let mut with = line;
                with.push(b'\n');
                out.splice(at..at, with);
            }
            _ => {}
        }
        out.truncate(MAX_INPUT);
    }
    out
}

/// Replaces a number or word of a text input with an interesting one.
fn replace_token(out: &mut Vec<u8>, rng: &mut Rng) {
    let is_token = |b: u8| b.is_ascii_alphanumeric() || b == b'.' || b == b'-' || b == b'_';
    let starts: Vec<usize> = (0..out.len())
        .filter(|&i| is_token(out[i]) && (i == 0 || !is_token(out[i - 1])))
        .collect();
    if starts.is_empty() {
        return;
    }
    let start = starts[rng.below(starts.len())];
    let end = (start..out.len())
        .find(|&i| !is_token(out[i]))
        .unwrap_or(out.len());
    let with = INTERESTING_TEXT[rng.below(INTERESTING_TEXT.len())].as_bytes();
    out.splice(start..end, with.iter().copied());
}

/// What a run of one target found.
#[derive(Debug, Default, Clone)]
pub struct Report {
    pub target: &'static str,
    pub seed: u64,
    pub execs: u64,
    /// Inputs the loader took / refused with an error.
    pub accepted: u64,
    pub refused: u64,
    pub seconds: f64,
    /// Panics: the message and where the input was saved.
    pub findings: Vec<(String, PathBuf)>,
}

/// The input being run, for the watchdog and the allocator to save when they abort.
pub(crate) static CURRENT: Mutex<Option<(&'static str, Vec<u8>, Instant)>> = Mutex::new(None);

/// Where findings are saved: `$VISPI_FUZZ_FINDINGS`, or `fuzz-findings` in the temp folder.
pub fn findings_folder() -> PathBuf {
    std::env::var_os("VISPI_FUZZ_FINDINGS")
        .map(PathBuf::from)
        .unwrap_or_else(|| std::env::temp_dir().join("vispi-fuzz-findings"))
}

/// Saves `input` as a finding of `target`; where.
pub(crate) fn save_finding(target: &str, kind: &str, input: &[u8]) -> PathBuf {
    let dir = findings_folder();
    let _ = std::fs::create_dir_all(&dir);
    let hash = input.iter().fold(0xcbf2_9ce4_8422_2325_u64, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    });
    let path = dir.join(format!("{target}-{kind}-{hash:016x}.bin"));
    let _ = std::fs::write(&path, input);
    path
}

/// Aborts the whole run when one input takes longer than [`TIME_LIMIT`] (a hang cannot be
/// stopped from outside its thread), after saving it.
pub fn start_watchdog() {
    std::thread::spawn(|| {
        loop {
            std::thread::sleep(Duration::from_millis(200));
            let stuck = CURRENT.lock().ok().and_then(|c| {
                c.as_ref()
                    .filter(|(_, _, at)| at.elapsed() > TIME_LIMIT)
                    .map(|(t, input, _)| (*t, input.clone()))
            });
            if let Some((target, input)) = stuck {
                let path = save_finding(target, "hang", &input);
                eprintln!(
                    "FINDING {target}: one input ran over {} s; saved as {}",
                    TIME_LIMIT.as_secs(),
                    path.display()
                );
                std::process::exit(3);
            }
        }
    });
}

/// Runs `target` on its seeds, then on mutations for `budget`, with generator seed `seed`.
pub fn run(target: &targets::Target, budget: Duration, seed: u64) -> Report {
    let mut seeds = (target.seeds)();
    seeds.extend(
        targets::regressions(target.name)
            .into_iter()
            .map(|(_, bytes)| bytes),
    );
    seeds.extend(targets::forged(target.name));
    let mut rng = Rng::new(seed);
    let mut report = Report {
        target: target.name,
        seed,
        ..Report::default()
    };
    let scratch =
        std::env::temp_dir().join(format!("vispi-fuzz-{}-{}", target.name, std::process::id()));
    let _ = std::fs::create_dir_all(&scratch);
    // A panic is caught and reported with its input; the default hook would print each one.
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let start = Instant::now();
    let mut i = 0usize;
    while i < seeds.len() || start.elapsed() < budget {
        let input = if i < seeds.len() {
            seeds[i].clone()
        } else {
            let base = &seeds[rng.below(seeds.len())];
            let mut m = mutate(base, &seeds, &mut rng, target.text);
            if let Some(fix) = target.fixup {
                fix(&mut m);
            }
            m
        };
        i += 1;
        if let Ok(mut c) = CURRENT.lock() {
            *c = Some((target.name, input.clone(), Instant::now()));
        }
        let outcome = std::panic::catch_unwind(AssertUnwindSafe(|| (target.run)(&input, &scratch)));
        if let Ok(mut c) = CURRENT.lock() {
            *c = None;
        }
        report.execs += 1;
        match outcome {
            Ok(Ok(())) => report.accepted += 1,
            Ok(Err(_)) => report.refused += 1,
            Err(panic) => {
                let message = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| (*s).to_owned()))
                    .unwrap_or_else(|| "a panic".into());
                let path = save_finding(target.name, "panic", &input);
                if report.findings.len() < 20 {
                    report.findings.push((message, path));
                }
            }
        }
    }
    std::panic::set_hook(hook);
    let _ = std::fs::remove_dir_all(&scratch);
    report.seconds = start.elapsed().as_secs_f64();
    report
}

/// Runs `target` on one saved input, panics and all (to see a finding again).
pub fn replay(target: &targets::Target, input: &Path) -> Result<(), String> {
    let bytes = std::fs::read(input).map_err(|e| format!("{}: {e}", input.display()))?;
    let scratch = std::env::temp_dir().join(format!("vispi-fuzz-replay-{}", std::process::id()));
    let _ = std::fs::create_dir_all(&scratch);
    let result = (target.run)(&bytes, &scratch);
    let _ = std::fs::remove_dir_all(&scratch);
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutation_is_replayable_and_bounded() {
        let seeds = vec![b"(version: 1, source: \"a\")".to_vec(), vec![0u8; 100]];
        let run = |seed| {
            let mut rng = Rng::new(seed);
            (0..500)
                .map(|i| mutate(&seeds[i % 2], &seeds, &mut rng, true))
                .collect::<Vec<_>>()
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
        let all = run(9);
        assert!(all.iter().all(|m| m.len() <= MAX_INPUT));
        // Mutations change things (not every one: a cut of an empty range is none).
        let changed = all
            .iter()
            .zip(0..)
            .filter(|(m, i)| **m != seeds[i % 2])
            .count();
        assert!(changed > 400, "{changed}");
    }
}
