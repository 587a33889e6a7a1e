pub fn run() -> anyhow::Result<()> { Ok(()) } pub fn main() -> std::process::ExitCode { std::process::ExitCode::SUCCESS }
