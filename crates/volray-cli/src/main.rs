//! The `volray` command: a thin front end over the library. `main` maps `run()` to an exit
//! code: 0 on success, 2 on any user error (one line on stderr, no backtrace).

/// `println!` that returns the write's error instead of panicking, so that output into a closed
/// pipe (`volray info F | head`) ends the command quietly rather than with a panic.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

mod args;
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
        args::Command::Bench(a) => volray_bench::run(a),
        args::Command::Generate(a) => volray_bench::generate(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // The reader of the output went away (a closed pipe): nothing is lost that anyone reads.
        Err(e)
            if e.downcast_ref::<std::io::Error>()
                .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe) =>
        {
            ExitCode::SUCCESS
        }
        Err(e) => {
            // Library errors already carry their cause in their message: print it once.
            eprintln!("volray: error: {e}");
            ExitCode::from(2)
        }
    }
}
