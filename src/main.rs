//! The `spinaxis` binary: parses the command line and runs the subcommand. Any error —
//! a bad argument included — prints as one line on stderr with a non-zero exit status
//! (2 for a bad argument, 75 when the database stayed busy, 1 otherwise).

use clap::Parser;
use spinaxis::cli::{Cli, Command};
use std::process::ExitCode;

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Predict(args) => spinaxis::cli::predict::run(&args)?,
        Command::Nightly(args) => spinaxis::cli::nightly::run(&args)?,
        Command::Simulate(args) => spinaxis::cli::simulate::run(args)?,
        Command::Serve(args) => spinaxis::cli::serve::run(&args)?,
        Command::Token(args) => spinaxis::cli::token::run(&args)?,
        Command::Evaluate(args) => spinaxis::cli::evaluate::run(&args)?,
        Command::Db(args) => spinaxis::cli::db::run(&args)?,
        Command::Elements(args) => spinaxis::cli::elements::run(&args)?,
        Command::SpaceWeather(args) => spinaxis::cli::space_weather::run(&args)?,
        Command::Records(args) => spinaxis::cli::records::run(&args)?,
        Command::Satellites(args) => spinaxis::cli::satellites::run(&args)?,
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version: stdout, status 0
        Err(e) => {
            // clap's message without its usage and hint lines, joined into one line.
            let rendered = e.render().to_string();
            let message: Vec<&str> = rendered
                .lines()
                .map(str::trim)
                .take_while(|l| !l.starts_with("Usage:") && !l.starts_with("For more information"))
                .filter(|l| !l.is_empty())
                .collect();
            eprintln!("{}", message.join(" "));
            return ExitCode::from(2);
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        // the reader of the output went away (`| head`): nothing failed
        Err(e) if spinaxis::cli::is_broken_pipe(e.as_ref()) => ExitCode::SUCCESS,
        Err(e) if spinaxis::cli::is_usage_error(e.as_ref()) => {
            let line = spinaxis::cli::error_line(e.chain().map(ToString::to_string));
            eprintln!("error: {line}");
            ExitCode::from(spinaxis::cli::EXIT_USAGE)
        }
        Err(e) if spinaxis::cli::is_store_busy(e.as_ref()) => {
            let line = spinaxis::cli::error_line(e.chain().map(ToString::to_string));
            eprintln!("error: {line}; {}", spinaxis::cli::STORE_BUSY_HINT);
            ExitCode::from(spinaxis::cli::EXIT_STORE_BUSY)
        }
        Err(e) => {
            let line = spinaxis::cli::error_line(e.chain().map(ToString::to_string));
            eprintln!("error: {line}");
            ExitCode::FAILURE
        }
    }
}
