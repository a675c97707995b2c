//! The `goalgrasp` command line.

fn main() -> std::process::ExitCode {
    goalgrasp_app::cli::main()
}
