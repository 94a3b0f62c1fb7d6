//! The `firewatch` binary: see `firewatch --help`.

fn main() -> std::process::ExitCode {
    firewatch::cli::main()
}
