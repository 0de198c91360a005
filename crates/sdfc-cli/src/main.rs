//! `sdfc`: the command line of the sdfc compiler. The only part of sdfc that touches files, the
//! terminal, the GPU driver and exit codes; everything else is the pure crates' work.
//!
//! [`args`] holds the command line's types, [`failure`] the exit codes, [`session`] one run's
//! files and diagnostics, and [`cmd`] one module per command.

mod args;
mod cmd;
mod failure;
mod frames;
mod image;
mod loader;
mod output;
mod report;
mod session;
mod signals;

use args::{Cli, ColorChoice, Command};
use clap::Parser;
use failure::{Failure, exit};
use loader::Files;
use report::Reporter;
use session::Session;
use std::io::IsTerminal;
use std::process::ExitCode;

fn run(cli: Cli) -> Result<(), Failure> {
    let color = match cli.color {
        ColorChoice::Always => true,
        ColorChoice::Never => false,
        ColorChoice::Auto => std::env::var_os("NO_COLOR").is_none_or(|v| v.is_empty()) && std::io::stderr().is_terminal(),
    };
    let opt_level = match cli.opt_level {
        0 => sdfc_ir::opt::OptLevel::O0,
        1 => sdfc_ir::opt::OptLevel::O1,
        _ => sdfc_ir::opt::OptLevel::O2,
    };
    let mut session = Session { files: Files::default(), reporter: Reporter { format: cli.diagnostic_format, color }, opt_level };
    match cli.command {
        Command::Check { input } => cmd::check::run(&mut session, &input),
        Command::Compile(args) => cmd::compile::run(&mut session, args),
        Command::Eval(args) => cmd::eval::run(&mut session, args),
        Command::Render(args) => cmd::render::run(&mut session, args),
        Command::Watch(args) => cmd::watch::run(session, args),
        Command::Mesh(args) => cmd::mesh::run(&mut session, args),
        Command::Export(args) => cmd::export::run(&mut session, args),
        Command::Fit(args) => cmd::fit::run(&mut session, args),
        Command::Preview(args) => cmd::preview::run(&mut session, args),
        Command::Stitch(args) => cmd::stitch::run(args),
        Command::Verify(args) => cmd::verify::run(&mut session, args),
        Command::Fmt { inputs, check } => cmd::fmt::run(&mut session, &inputs, check),
        Command::Lsp => match sdfc_lsp::run_stdio() {
            sdfc_lsp::Exit::Clean => Ok(()),
            sdfc_lsp::Exit::Abrupt => Err(Failure::errors()),
        },
    }
}

/// Stack of the thread that compiles: the front end, the optimizer and the CPU evaluator recurse
/// over the program's structure, and a long operator or method chain is a deep structure. The
/// nesting limits keep the depth bounded; this keeps that bound well inside the stack.
const COMPILER_STACK: usize = 1 << 30;

/// Mesa's Vulkan drivers print "error: XDG_RUNTIME_DIR is invalid or not set" on every run
/// where the variable is missing (containers, CI, ssh without a session), although sdfc renders
/// headless and needs no display. Without one, point it at a private directory of our own.
/// This runs first in `main`, while the process has one thread, so setting the variable is sound.
fn give_mesa_a_runtime_dir() {
    #[cfg(unix)]
    if std::env::var_os("XDG_RUNTIME_DIR").is_none() {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt};
        // SAFETY: geteuid has no preconditions and cannot fail.
        let uid = unsafe { libc::geteuid() };
        let dir = std::env::temp_dir().join(format!("sdfc-runtime-{uid}"));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        if std::fs::metadata(&dir).is_ok_and(|m| m.is_dir() && m.uid() == uid) {
            // SAFETY: no other thread exists yet (see above).
            unsafe { std::env::set_var("XDG_RUNTIME_DIR", &dir) };
        }
    }
}

fn main() -> ExitCode {
    give_mesa_a_runtime_dir();
    signals::install();
    // The thread's stack is reserved address space, committed only as it is used.
    match std::thread::Builder::new().name("sdfc".into()).stack_size(COMPILER_STACK).spawn(real_main) {
        Ok(handle) => handle.join().unwrap_or(ExitCode::from(exit::INTERNAL)),
        Err(_) => real_main(),
    }
}

fn real_main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let _ = e.print();
            return ExitCode::from(if e.use_stderr() { exit::USAGE } else { exit::OK });
        }
    };
    match run(cli) {
        Ok(()) => ExitCode::from(exit::OK),
        Err(f) => {
            if let Some(m) = f.message {
                if m.starts_with("error") || m.starts_with("internal") {
                    eprintln!("{m}");
                } else {
                    eprintln!("error: {m}");
                }
            }
            ExitCode::from(f.code)
        }
    }
}

#[cfg(test)]
mod tests {
    /// The workspace tests are one binary, `tests/it/main.rs`, registered in this crate's
    /// `Cargo.toml`; a file in `tests/it/` that `main.rs` does not declare as a module, or a
    /// test file left directly in `tests/`, would never run, so this test fails for it.
    #[test]
    fn every_workspace_test_file_is_a_module_of_the_one_binary() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests");
        let manifest = std::fs::read_to_string(std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("Cargo.toml")).unwrap();
        assert!(
            manifest.contains("path = \"../../tests/it/main.rs\""),
            "tests/it/main.rs is not the [[test]] of crates/sdfc-cli/Cargo.toml"
        );
        let main = std::fs::read_to_string(root.join("it/main.rs")).unwrap();
        let mut files = 0;
        for entry in std::fs::read_dir(&root).unwrap() {
            let path = entry.unwrap().path();
            assert!(path.extension().is_none_or(|e| e != "rs"), "{} is outside tests/it/, so it never runs", path.display());
        }
        for entry in std::fs::read_dir(root.join("it")).unwrap() {
            let path = entry.unwrap().path();
            let Some(stem) = path.file_stem().map(|s| s.to_string_lossy().into_owned()) else { continue };
            if path.extension().is_some_and(|e| e == "rs") && stem != "main" {
                assert!(
                    main.lines().any(|l| l == format!("mod {stem};")),
                    "tests/it/{stem}.rs is not a module of tests/it/main.rs, so it never runs"
                );
                files += 1;
            }
        }
        assert!(files >= 8, "found only {files} workspace test modules");
    }
}
