//! The `raypick` command: pick, cast and inspect scenes from a shell.

mod cli;

fn main() -> std::process::ExitCode {
    cli::run()
}
