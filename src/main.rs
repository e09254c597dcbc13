//! `vispi`: virtual staging of indoor 360° panoramas. The binary parses the command line, runs
//! one subcommand, prints the error chain when it fails and exits with 2 for bad input (a file
//! that is missing, malformed or inconsistent) and 1 for anything else.

mod cli;
mod commands;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = cli::Cli::parse();
    match cli.run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err}");
            // A message that already says its cause (most do, so the editor's one-line status
            // reads whole) does not have it repeated.
            let mut said = err.to_string();
            for cause in err.chain().skip(1) {
                let cause = cause.to_string();
                if !said.contains(&cause) {
                    eprintln!("  caused by: {cause}");
                }
                said = cause;
            }
            ExitCode::from(cli::exit_code(&err))
        }
    }
}
