//! Shared helpers for trihex's end-to-end tests: the `trihex` binary, the shared data folder,
//! and writing point files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::OnceLock;

/// The workspace root (the folder holding the top-level `Cargo.toml`).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("tests/ has a parent").to_path_buf()
}

/// The read-only shared folder beside the checkout (`../shared`): design notes, reference
/// spectra and test images.
pub fn shared_dir() -> PathBuf {
    workspace_root().join("../shared")
}

/// Path of the `trihex` binary, built once per test process with the same cargo and profile
/// as the tests (cargo does not build other packages' binaries for a test run by itself).
///
/// The build asks for the workspace's binaries *and tests*, as `cargo test --workspace` does:
/// cargo resolves dependency features per command (dev-dependencies only count when tests
/// are built), so a plain `cargo build -p trihex-app` would compile much of the dependency
/// tree a second time with other features. This way, after `cargo test --workspace`, only
/// the binary itself is compiled.
pub fn trihex_bin() -> &'static Path {
    static BIN: OnceLock<PathBuf> = OnceLock::new();
    BIN.get_or_init(|| {
        // Test binaries live in target/<profile dir>/deps; the binary one level up. The build
        // names the tests' own profile (the dev profile's folder is `debug`), so a release
        // test run does not use a stale release binary.
        let exe = std::env::current_exe().expect("test executable path");
        let dir = exe.parent().and_then(Path::parent).expect("target/<profile>").to_path_buf();
        let mut args = vec!["build", "--quiet", "--workspace", "--bins", "--tests"];
        let profile = dir.file_name().and_then(|n| n.to_str()).filter(|&n| n != "debug");
        if let Some(name) = profile {
            args.extend(["--profile", name]);
        }
        let status = Command::new(env!("CARGO"))
            .args(&args)
            .current_dir(workspace_root())
            .status()
            .expect("cargo can be started");
        assert!(status.success(), "building the trihex binary failed");
        let bin = dir.join("trihex");
        assert!(bin.exists(), "{} was not built", bin.display());
        bin
    })
}

/// Runs `trihex` with `args` and returns its output (no stdin).
pub fn trihex<S: AsRef<std::ffi::OsStr>>(args: &[S]) -> Output {
    Command::new(trihex_bin())
        .args(args)
        .stdin(std::process::Stdio::null())
        .output()
        .expect("trihex can be started")
}

/// Writes points as a CSV point file with an `x,y` header.
pub fn write_csv(path: &Path, points: &[(f64, f64)]) {
    let mut s = String::from("x,y\n");
    for (x, y) in points {
        s.push_str(&format!("{x},{y}\n"));
    }
    std::fs::write(path, s).expect("write test point file");
}

/// Stdout as UTF-8 text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Stderr as UTF-8 text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Asserts that a run was refused the project's way: exit code 2 and one line on stderr
/// starting `trihex: error:` (`what` labels the case in failure messages).
pub fn assert_refused(o: &Output, what: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "{what}: {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{what}: not one line: {err}");
    assert!(err.starts_with("trihex: error:"), "{what}: {err}");
}

/// Reads the `x,y` columns of a CSV point file written by trihex (panics on malformed input:
/// for tests only).
pub fn read_xy(path: &Path) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(path).expect("read point file");
    text.lines()
        .skip(1)
        .map(|l| {
            let mut f = l.split(',');
            let x = f.next().and_then(|v| v.parse().ok()).expect("x");
            let y = f.next().and_then(|v| v.parse().ok()).expect("y");
            (x, y)
        })
        .collect()
}
