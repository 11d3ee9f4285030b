fn main() -> std::process::ExitCode {
    sdpd::cli::main()
}
