//! Diagnostics snapshots: each `tests/diagnostics/*.sdf` (errors, or warnings only) is checked by `sdfc check`, and the
//! snapshot holds the source, the exit code and the rendered diagnostics together (the human
//! format, without colour), so a reviewer sees the input beside what users see.

use crate::support::*;

#[test]
fn diagnostics() {
    insta::glob!("../diagnostics", "*.sdf", |path| {
        let rel = path.strip_prefix(root()).unwrap().to_string_lossy().into_owned();
        let src = std::fs::read_to_string(path).unwrap();
        // Run from the repository root with a relative path, so snapshots do not hold absolute paths.
        let run = std::process::Command::new(env!("CARGO_BIN_EXE_sdfc"))
            .args(["check", "--color", "never", &rel])
            .current_dir(root())
            .output()
            .unwrap();
        let stderr = String::from_utf8_lossy(&run.stderr);
        insta::assert_snapshot!(format!("{src}\n---- exit code {} ----\n{stderr}", run.status.code().unwrap_or(-1)));
    });
}
