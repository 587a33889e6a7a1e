fn main() -> std::process::ExitCode {
    icepd_cli::main()
}
