//! The files one run of a subcommand writes (`stipple`, `sample`): checked before any work (so a bad path fails in
//! milliseconds, not after sampling), and removed again if a later one fails, so a failed run
//! leaves none of them behind.

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

/// The output files of a run, each with the flag that named it.
#[derive(Debug)]
pub struct Outputs {
    files: Vec<(&'static str, PathBuf)>,
    written: Vec<PathBuf>,
}

impl Outputs {
    /// Checks every `(flag, path)`: distinct paths, each a file name (not a folder) in an
    /// existing folder where a file can be created (a probe file is created and removed).
    pub fn check(files: Vec<(&'static str, PathBuf)>) -> Result<Outputs> {
        for (i, (flag, path)) in files.iter().enumerate() {
            let shown = path.display();
            if path.file_name().is_none() || path.is_dir() {
                bail!("{flag} {shown}: is a folder, not a file name");
            }
            let absolute = std::path::absolute(path).with_context(|| format!("{flag} {shown}"))?;
            for (other_flag, other) in &files[..i] {
                if std::path::absolute(other).is_ok_and(|o| o == absolute) {
                    bail!("{flag} {shown}: the same file as {other_flag}; give each output its own name");
                }
            }
            let dir = folder_of(path);
            if !dir.is_dir() {
                bail!("{flag} {shown}: the folder {} does not exist", dir.display());
            }
            probe(dir)
                .with_context(|| format!("{flag} {shown}: cannot create files in {}", dir.display()))?;
        }
        Ok(Outputs { files, written: Vec::new() })
    }

    /// The path given with `flag`, if that output was asked for.
    pub fn path(&self, flag: &str) -> Option<&Path> {
        self.files.iter().find(|(f, _)| *f == flag).map(|(_, p)| p.as_path())
    }

    /// Runs `write` for the output of `flag`; on failure removes every file this run has
    /// written so far, and names the file in the error.
    pub fn write<T>(&mut self, flag: &str, write: impl FnOnce(&Path) -> Result<T>) -> Result<T> {
        let path = self.path(flag).expect("a checked output").to_path_buf();
        match write(&path) {
            Ok(v) => {
                self.written.push(path);
                Ok(v)
            }
            Err(e) => {
                for done in &self.written {
                    let _ = fs::remove_file(done);
                }
                Err(e.context(format!("writing {}", path.display())))
            }
        }
    }

    /// The files written, in order.
    pub fn written(&self) -> &[PathBuf] {
        &self.written
    }
}

/// The folder a file path lives in (`.` for a bare name).
fn folder_of(path: &Path) -> &Path {
    path.parent().filter(|d| !d.as_os_str().is_empty()).unwrap_or(Path::new("."))
}

/// Creates and removes a hidden file in `dir`.
fn probe(dir: &Path) -> std::io::Result<()> {
    let probe = dir.join(format!(".trihex-probe.{}", std::process::id()));
    fs::OpenOptions::new().write(true).create_new(true).open(&probe)?;
    fs::remove_file(&probe)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_dir(tag: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("trihex-outputs-{tag}-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn bad_paths_are_refused_before_any_work() {
        let dir = temp_dir("check");
        let file = dir.join("a.svg");
        assert!(Outputs::check(vec![("-o", file.clone()), ("--png", dir.join("a.png"))]).is_ok());
        let same = Outputs::check(vec![("-o", file.clone()), ("--png", dir.join(".").join("a.svg"))]);
        assert!(same.unwrap_err().to_string().contains("same file as -o"));
        let missing = Outputs::check(vec![("-o", dir.join("nowhere/a.svg"))]).unwrap_err().to_string();
        assert!(missing.contains("does not exist"), "{missing}");
        let folder = Outputs::check(vec![("-o", dir.clone())]).unwrap_err().to_string();
        assert!(folder.contains("is a folder"), "{folder}");
        assert_eq!(fs::read_dir(&dir).unwrap().count(), 0, "the probe is removed");
        let _ = fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_failed_write_removes_the_files_of_the_run() {
        let dir = temp_dir("write");
        let files = vec![("-o", dir.join("a.svg")), ("--csv", dir.join("a.csv"))];
        let mut outputs = Outputs::check(files).unwrap();
        outputs.write("-o", |p| Ok(fs::write(p, "svg")?)).unwrap();
        assert!(dir.join("a.svg").exists());
        let e = outputs.write("--csv", |_| -> Result<()> { bail!("disk full") }).unwrap_err();
        assert!(format!("{e:#}").contains("a.csv") && format!("{e:#}").contains("disk full"), "{e:#}");
        assert!(!dir.join("a.svg").exists(), "the SVG of the failed run is removed");
        let _ = fs::remove_dir_all(&dir);
    }
}
