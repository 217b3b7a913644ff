//! The `workloop` binary: the command line of [`workloop::cli`].

fn main() -> std::process::ExitCode {
    workloop::cli::main()
}
