//! `pvgrasp`: the command-line interface, a thin layer over the `pvgrasp` library.
//!
//! Exit status: 0 success; 1 valid input but no result (the message says why); 2 bad input or
//! usage; 130 interrupted (Ctrl-C). Every failure prints one `error: …` line on stderr, and no output directory is left
//! half-written (outputs are staged and moved into place at the end).

mod commands;
mod output;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "pvgrasp",
    version,
    about = "Visual grasp planning for unknown objects with a multi-fingered hand"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Render posed views of a mesh as the robot's camera would take them (§III).
    Render(commands::render::Args),
    /// Segment the silhouettes of posed views and write masks and bounding boxes (§III-A).
    Segment(commands::segment::Args),
    /// Reconstruct the object from posed views and plan the grasp and the fingers' motion.
    Plan(commands::plan::Args),
    /// Render a mesh's views with the acquisition procedure, then plan (render + plan).
    Run(commands::run::Args),
    /// Run the paper's experiments on the built-in teddy bear and bottle.
    Demo(commands::demo::Args),
    /// Print the hand (built-in or HAND.toml + URDF) as JSON: fingers, joints, workspaces.
    Hand(commands::hand::Args),
    /// Table I (§VII-C): the local parallel grasp against the global serial optimum of Q1-Q3.
    Compare(commands::compare::Args),
    /// Render, plan, simulate and measure every object of a corpus (eval.json, eval.md).
    Eval(commands::eval::Args),
    /// Q1, Q2, Q3 of grasp.json files, one {"q1":..,"q2":..,"q3":..} line each (§VII-C).
    Quality(commands::quality::Args),
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) if !e.use_stderr() => e.exit(), // --help, --version
        Err(e) => {
            // clap's usage errors in the same one-line form as every other failure
            let text = e.to_string();
            let first = text.lines().next().unwrap_or("invalid usage");
            eprintln!("error: {}", first.trim_start_matches("error: "));
            return ExitCode::from(2);
        }
    };
    let result = match cli.command {
        Command::Render(a) => commands::render::run(a),
        Command::Segment(a) => commands::segment::run(a),
        Command::Plan(a) => commands::plan::run(a),
        Command::Run(a) => commands::run::run(a),
        Command::Demo(a) => commands::demo::run(a),
        Command::Hand(a) => commands::hand::run(a),
        Command::Quality(a) => commands::quality::run(a),
        Command::Compare(a) => commands::compare::run(a),
        Command::Eval(a) => commands::eval::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            let line = format!("{e:#}").replace('\n', " ");
            eprintln!("error: {line}");
            if e.downcast_ref::<output::Cancelled>().is_some() {
                ExitCode::from(130)
            } else if e.downcast_ref::<output::NoResult>().is_some() {
                ExitCode::from(1)
            } else {
                ExitCode::from(2)
            }
        }
    }
}
