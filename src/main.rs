//! `chimney`: see `chimney --help`. With no arguments it runs worlds/scenarios/brace.toml.

fn main() -> std::process::ExitCode {
    sim::cli::main()
}
