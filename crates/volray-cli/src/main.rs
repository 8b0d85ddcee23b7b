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
#[cfg(feature = "mpi")]
mod distributed;
mod info;
mod progress;
mod render;
mod report;
mod serve;
mod view;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = args::Cli::parse();
    remove_unfinished_files_on_signals();
    volray::io::memory::set_memory_limit(cli.max_memory);
    // Under an MPI launcher with several ranks, `render` renders split over them (MPI is
    // finalized when `mpi` drops, after the exit code is known).
    #[cfg(feature = "mpi")]
    let mpi = matches!(cli.command, args::Command::Render(_))
        .then(distributed::start)
        .flatten();
    #[cfg(feature = "mpi")]
    let command = match (cli.command, &mpi) {
        (args::Command::Render(a), Some((_universe, comm))) => {
            return exit_code(distributed::run(a, comm));
        }
        (command, _) => command,
    };
    #[cfg(not(feature = "mpi"))]
    let command = cli.command;
    let result = match command {
        args::Command::Render(a) => render::run(a),
        args::Command::Info(a) => info::run(a),
        args::Command::View(a) => view::run(a),
        args::Command::Serve(a) => serve::run(a),
        args::Command::Bench(a) => volray_bench::run(a),
        args::Command::Generate(a) => volray_bench::generate(a),
    };
    exit_code(result)
}

/// An error already told to the user (by another MPI rank): exit 2 without a second message.
#[derive(Debug)]
pub struct AlreadyReported;

impl std::fmt::Display for AlreadyReported {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("reported by another rank")
    }
}

impl std::error::Error for AlreadyReported {}

/// The process's exit code for a command's result, printing the error if there is one.
fn exit_code(result: anyhow::Result<()>) -> ExitCode {
    match result {
        Err(e) if e.downcast_ref::<AlreadyReported>().is_some() => ExitCode::from(2),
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

/// On SIGINT, SIGTERM or SIGHUP, removes the temporary files of the writes in progress and
/// exits with the shell's code for the signal (128 + its number): an interrupted command
/// leaves its outputs as they were before it, or complete, never half written.
fn remove_unfinished_files_on_signals() {
    #[cfg(unix)]
    {
        use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
        // Without the handler the signal's default action (end the process) still applies,
        // only without the clean-up; a render is worth more than that, so go on.
        let Ok(mut signals) = signal_hook::iterator::Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
            return;
        };
        std::thread::spawn(move || {
            if let Some(signal) = signals.forever().next() {
                volray::io::atomic::remove_unfinished();
                std::process::exit(128 + signal);
            }
        });
    }
}
