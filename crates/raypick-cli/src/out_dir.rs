//! `--out-dir`: the folder the measuring subcommands write their tables and
//! charts to. It is made and tried with a file before the measurement
//! starts (a run of minutes must not fail at its end for a folder it cannot
//! write), and the files written are listed when it is done.

use std::io::Write;
use std::path::{Path, PathBuf};

/// The default `--out-dir`: `raypick-out/` in the current folder (never a
/// repository's committed `docs/`).
pub const DEFAULT: &str = "raypick-out";

/// A folder that exists and takes files, and what was written to it.
pub struct OutDir {
    dir: PathBuf,
    written: Vec<PathBuf>,
}

impl OutDir {
    /// Makes `dir` (with its parents) and writes and removes a file in it;
    /// an error names `--out-dir` and the folder.
    pub fn prepare(dir: &Path) -> Result<Self, String> {
        let named = |what: String| format!("--out-dir {}: {what}", dir.display());
        if dir.exists() && !dir.is_dir() {
            return Err(named("not a folder".into()));
        }
        std::fs::create_dir_all(dir).map_err(|e| named(format!("cannot make the folder: {e}")))?;
        let probe = dir.join(format!(".raypick-write-test-{}", std::process::id()));
        std::fs::File::create(&probe)
            .and_then(|mut f| f.write_all(b"raypick"))
            .map_err(|e| named(format!("cannot write there: {e}")))?;
        let _ = std::fs::remove_file(&probe);
        Ok(Self {
            dir: dir.to_path_buf(),
            written: Vec::new(),
        })
    }

    /// The path of the file `name` in the folder, for a writer that takes
    /// a path; [`OutDir::wrote`] it once written.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// Records `path` as written.
    pub fn wrote(&mut self, path: PathBuf) {
        self.written.push(path);
    }

    /// Writes `contents` to the file `name` in the folder.
    pub fn write(&mut self, name: &str, contents: &str) -> Result<(), String> {
        let path = self.path(name);
        std::fs::write(&path, contents).map_err(|e| format!("{}: {e}", path.display()))?;
        self.wrote(path);
        Ok(())
    }

    /// Says which files were written: on `out` as text, or on standard
    /// error with `--json` (standard output holds only JSON lines then).
    pub fn report(&self, json: bool, out: &mut impl Write) -> Result<(), String> {
        let list: Vec<String> = self
            .written
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        let line = format!("wrote {}", list.join(", "));
        if json {
            eprintln!("raypick: {line}");
            Ok(())
        } else {
            writeln!(out, "{line}").map_err(crate::io_error)
        }
    }
}
