//! `vispi-fuzz [--seconds N] [--seed S] [TARGET…]`: fuzz VISPI's loaders; `--replay TARGET
//! FILE` runs one saved input again. Exit code 1 when anything was found, 3 on a hang, 4 on an
//! unbounded allocation (the input is saved in the findings folder either way).

use std::time::Duration;

#[global_allocator]
static ALLOCATOR: fuzz::alloc::Capped = fuzz::alloc::Capped;

fn main() {
    std::process::exit(match run() {
        Ok(clean) => i32::from(!clean),
        Err(why) => {
            eprintln!("vispi-fuzz: {why}");
            2
        }
    });
}

/// Whether nothing was found.
fn run() -> Result<bool, String> {
    let mut args = std::env::args().skip(1);
    let (mut seconds, mut seed, mut names) = (10.0_f64, None, Vec::new());
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--seconds" => {
                seconds = args
                    .next()
                    .and_then(|s| s.parse().ok())
                    .ok_or("--seconds: expected a number of seconds")?;
            }
            "--seed" => {
                seed = Some(
                    args.next()
                        .and_then(|s| s.parse().ok())
                        .ok_or("--seed: expected a whole number")?,
                );
            }
            "--replay" => {
                let (Some(name), Some(file)) = (args.next(), args.next()) else {
                    return Err("--replay: expected TARGET FILE".into());
                };
                let target = target(&name)?;
                println!("{:?}", fuzz::replay(&target, std::path::Path::new(&file)));
                return Ok(true);
            }
            "--list" => {
                for t in fuzz::targets::all() {
                    println!("{:10} {}", t.name, t.what);
                }
                return Ok(true);
            }
            name => names.push(name.to_owned()),
        }
    }
    let targets = if names.is_empty() {
        fuzz::targets::all()
    } else {
        names.iter().map(|n| target(n)).collect::<Result<_, _>>()?
    };
    let seed = seed.unwrap_or_else(|| {
        std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(1, |d| d.as_nanos() as u64)
    });
    fuzz::start_watchdog();
    let budget = Duration::from_secs_f64(seconds / targets.len() as f64);
    let mut clean = true;
    println!(
        "{:10} {:>10} {:>8} {:>9} {:>9} {:>8}  findings (seed {seed})",
        "target", "execs", "execs/s", "accepted", "refused", "seconds"
    );
    for target in &targets {
        let report = fuzz::run(target, budget, seed);
        println!(
            "{:10} {:>10} {:>8.0} {:>9} {:>9} {:>8.1}  {}",
            report.target,
            report.execs,
            report.execs as f64 / report.seconds.max(1e-9),
            report.accepted,
            report.refused,
            report.seconds,
            report.findings.len()
        );
        for (message, path) in &report.findings {
            println!(
                "  FINDING {}: {message} ({})",
                report.target,
                path.display()
            );
        }
        clean &= report.findings.is_empty();
    }
    Ok(clean)
}

fn target(name: &str) -> Result<fuzz::targets::Target, String> {
    fuzz::targets::by_name(name).ok_or_else(|| {
        let known: Vec<_> = fuzz::targets::all().iter().map(|t| t.name).collect();
        format!("no target {name:?}; known: {}", known.join(", "))
    })
}
