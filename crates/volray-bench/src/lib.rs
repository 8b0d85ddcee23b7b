//! The timing machinery behind `volray bench` and `volray generate`, apart from the library
//! it measures and the command line that calls it: the workloads of `bench/` timed with every
//! optimization on and with the reference path in one run, the ablation and scaling studies,
//! self-shadowing, path-tracing and noise costs. Figures print to standard output (and JSON on
//! request); `docs/performance.md` says how to read them.

#![warn(missing_docs)]

/// `println!` that returns the write's error instead of panicking, so that figures piped into
/// a reader that goes away (`volray bench | head`) end the run quietly.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        writeln!(std::io::stdout().lock(), $($arg)*)
    }};
}

mod args;
mod meshes;
mod noise;
mod scalar;
mod scatter;
mod shadows;
mod workloads;

pub use args::{BenchArgs, GenerateArgs, Generator};
pub use workloads::{generate, run};

/// The `model name` of the first CPU in /proc/cpuinfo, or "unknown".
pub fn cpu_model() -> String {
    std::fs::read_to_string("/proc/cpuinfo")
        .ok()
        .and_then(|t| {
            t.lines()
                .find(|l| l.starts_with("model name"))
                .and_then(|l| l.split_once(':'))
                .map(|(_, v)| v.trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}
