//! Helpers shared by the CLI tests of the optimisers.

use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Runs `ecotwin COMMAND --population N --generations 100000 --quiet --json --out DIR`,
/// sends it SIGINT (Ctrl-C) once its first checkpoint is written, and returns its output.
#[cfg(unix)]
#[allow(dead_code)]
pub fn interrupt_after_first_checkpoint(command: &str, population: &str, out_dir: &Path) -> Output {
    let child = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .args(command.split_whitespace())
        .args([
            "--population",
            population,
            "--generations",
            "100000",
            "--quiet",
            "--json",
            "--out",
        ])
        .arg(out_dir)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let start = Instant::now();
    while !out_dir.join("checkpoint.json").exists() && start.elapsed() < Duration::from_secs(60) {
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(300));
    let killed = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    child.wait_with_output().unwrap()
}

/// Runs `ecotwin ARGS`, asserts that it succeeds (printing its stderr otherwise) and returns
/// its stdout.
#[allow(dead_code)]
pub fn ecotwin_ok(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_ecotwin"))
        .args(args)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}
