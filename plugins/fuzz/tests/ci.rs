//! The CI fuzz run: every target for its share of `VISPI_FUZZ_SECONDS` (default 130 s in all),
//! in the fuzz binary (with its capped allocator and watchdog), which must find nothing.

use std::process::Command;

#[test]
fn every_loader_survives_two_minutes_of_fuzzing() {
    let seconds = std::env::var("VISPI_FUZZ_SECONDS").unwrap_or_else(|_| "130".into());
    let findings = std::env::temp_dir().join(format!("vispi-fuzz-ci-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_vispi-fuzz"))
        .args(["--seconds", &seconds])
        .env("VISPI_FUZZ_FINDINGS", &findings)
        .output();
    let Ok(out) = out else {
        panic!("cannot run vispi-fuzz: {out:?}");
    };
    let report = String::from_utf8_lossy(&out.stdout);
    println!("{report}{}", String::from_utf8_lossy(&out.stderr));
    assert!(
        out.status.success(),
        "vispi-fuzz found something ({}); the inputs are in {}",
        out.status,
        findings.display()
    );
    // Every target ran, and ran more than its seeds.
    for target in fuzz::targets::all() {
        let line = report
            .lines()
            .find(|l| l.starts_with(&format!("{:10} ", target.name)));
        let execs: u64 = line
            .and_then(|l| l.split_whitespace().nth(1))
            .and_then(|n| n.parse().ok())
            .unwrap_or(0);
        assert!(execs > 100, "{}: {execs} inputs\n{report}", target.name);
    }
    let _ = std::fs::remove_dir_all(&findings);
}
