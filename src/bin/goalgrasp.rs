//! The `goalgrasp` command line.
#![allow(missing_docs)]

#[path = "../cli/mod.rs"]
mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
