//! Running the binary as a process, in a temporary folder, and judging
//! its exit.

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The CLI binary cargo built for the tests.
pub const BIN: &str = env!("CARGO_BIN_EXE_uaav-auv-bench");

/// Writes `text` to `dir/name` and returns the path.
pub fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    path
}

/// The binary with `args`, to be run in the crate's folder.
pub fn command<S: AsRef<OsStr>>(args: &[S]) -> Command {
    let mut c = Command::new(BIN);
    c.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    c
}

/// Runs the binary with `args`, in the crate's folder.
pub fn run<S: AsRef<OsStr>>(args: &[S]) -> Output {
    command(args).output().expect("spawn the binary")
}

pub fn text_of(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

pub fn assert_success(out: &Output) {
    assert!(
        out.status.success(),
        "exit {:?}\nstdout:\n{}\nstderr:\n{}",
        out.status,
        text_of(&out.stdout),
        text_of(&out.stderr)
    );
}

/// A failed run: non-zero exit, no panic, stderr containing every `needle`.
pub fn assert_refused(out: &Output, needles: &[&str]) {
    let stderr = text_of(&out.stderr);
    assert!(
        !out.status.success(),
        "a bad scenario was accepted\nstdout:\n{}\nstderr:\n{stderr}",
        text_of(&out.stdout)
    );
    assert_ne!(out.status.code(), None, "killed by a signal: {stderr}");
    assert!(
        !stderr.contains("panicked"),
        "the binary panicked:\n{stderr}"
    );
    for n in needles {
        assert!(stderr.contains(n), "stderr lacks `{n}`:\n{stderr}");
    }
}
