//! The `volray` command: a thin front end over the library. `main` maps `run()` to an exit
//! code: 0 on success, 2 on any user error (one line on stderr, no backtrace).

mod args;
mod bench;
mod bench_noise;
mod bench_scatter;
mod bench_shadows;
mod info;
mod progress;
mod render;
mod report;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    let result = match cli.command {
        args::Command::Render(a) => render::run(a),
        args::Command::Info(a) => info::run(a),
        args::Command::Bench(a) => bench::run(a),
        args::Command::Generate(a) => bench::generate(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // Library errors already carry their cause in their message: print it once.
            eprintln!("volray: error: {e}");
            ExitCode::from(2)
        }
    }
}
