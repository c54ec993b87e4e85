//! The ref-gl command line: prints the GL renderer, or runs a case file through OpenGL.

use std::path::PathBuf;
use std::process::ExitCode;

use ref_gl::GlReference;
use softgpu_cases::Case;

const USAGE: &str = "usage:
  ref-gl info                          print GL_RENDERER and GL_VERSION
  ref-gl run CASE.json [-o OUT.json]   run a case; write its CaseOutput as JSON (default: stdout)";

enum Command {
    Info,
    Run { case: PathBuf, output: Option<PathBuf> },
}

fn parse(args: &[String]) -> Result<Command, String> {
    match args {
        [info] if info == "info" => Ok(Command::Info),
        [run, case] if run == "run" => Ok(Command::Run { case: case.into(), output: None }),
        [run, case, flag, output] if run == "run" && (flag == "-o" || flag == "--output") => {
            Ok(Command::Run { case: case.into(), output: Some(output.into()) })
        }
        _ => Err(format!("unrecognized arguments {args:?}\n{USAGE}")),
    }
}

fn run(command: Command) -> Result<(), String> {
    let open = || GlReference::open().map_err(|e| e.to_string());
    match command {
        Command::Info => println!("{}", open()?.renderer_string()),
        Command::Run { case, output } => {
            let text = std::fs::read_to_string(&case).map_err(|e| format!("cannot read {}: {e}", case.display()))?;
            let parsed: Case =
                serde_json::from_str(&text).map_err(|e| format!("{} is not a case: {e}", case.display()))?;
            let result = open()?.run(&parsed).map_err(|e| format!("case {}: {e}", parsed.name))?;
            let json = serde_json::to_string(&result).map_err(|e| e.to_string())?;
            match output {
                Some(path) => {
                    std::fs::write(&path, json + "\n").map_err(|e| format!("cannot write {}: {e}", path.display()))?
                }
                None => println!("{json}"),
            }
        }
    }
    Ok(())
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if matches!(args.first().map(String::as_str), Some("-h" | "--help" | "help")) {
        println!("{USAGE}");
        return ExitCode::SUCCESS;
    }
    match parse(&args).and_then(run) {
        Ok(()) => ExitCode::SUCCESS,
        Err(message) => {
            eprintln!("error: {message}");
            ExitCode::FAILURE
        }
    }
}
