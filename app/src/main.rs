//! `trihex`: the desktop app (no arguments) and the command line (subcommands).

mod cli;
mod default_image;
mod gui;
mod plot;

mod views;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let args = match cli::Cli::try_parse() {
        Ok(args) => args,
        Err(e) if !e.use_stderr() => {
            // --help and --version: clap prints them and exits with 0.
            e.exit();
        }
        Err(e) => {
            // Usage errors on one line, like every other error; `--help` has the details.
            let text = e.to_string();
            let paragraph: Vec<&str> =
                text.lines().take_while(|l| !l.trim().is_empty()).map(str::trim).collect();
            let message = paragraph.join(" ");
            eprintln!("trihex: error: {} (see `trihex --help`)", message.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    let Some(command) = args.command else {
        return match gui::run() {
            Ok(()) => ExitCode::SUCCESS,
            Err(e) => {
                eprintln!("trihex: error: {}", cli::one_line(&e));
                ExitCode::from(2)
            }
        };
    };
    match cli::run(command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("trihex: error: {}", cli::one_line(&e));
            ExitCode::from(2)
        }
    }
}
