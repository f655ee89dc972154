//! The `broth` binary: thin glue over `broth::cli`.

fn main() -> std::process::ExitCode {
    broth::cli::main()
}
