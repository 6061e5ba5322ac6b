//! How the measuring subcommands report: rows as JSON lines while they are
//! measured (`--json`), then the table, printed and written to a file.

use std::io::Write;

use indicatif::ProgressBar;
use serde::Serialize;

use crate::json::to_line;
use crate::out_dir::OutDir;
use crate::progress;

/// Runs `measure`, which reports each row as it is measured; with `json`,
/// each row goes to `out` as a JSON line. The first error writing stops the
/// lines and is returned after the measurement.
pub fn measured<R: Serialize, T>(
    json: bool,
    out: &mut impl Write,
    measure: impl FnOnce(&mut dyn FnMut(&R)) -> T,
) -> Result<T, String> {
    let mut written = Ok(());
    let report = measure(&mut |row: &R| {
        if json && written.is_ok() {
            written =
                to_line(row).and_then(|line| writeln!(out, "{line}").map_err(crate::io_error));
        }
    });
    written.map(|()| report)
}

/// Prints `table` on `out` (unless `json`: the rows were the output) and
/// writes it to `name` in `dir`.
pub fn write_table(
    json: bool,
    out: &mut impl Write,
    table: &str,
    dir: &mut OutDir,
    name: &str,
) -> Result<(), String> {
    if !json {
        write!(out, "{table}").map_err(crate::io_error)?;
    }
    dir.write(name, table)
}

/// Progress over the rungs of a bench ladder, one step a rung, moved by the
/// rows as they are measured (the rows of a rung come together).
pub struct RungProgress {
    bar: ProgressBar,
    rung: Option<(usize, usize)>,
    done: u64,
}

impl RungProgress {
    /// A bar over `rungs` rungs, labelled `what`.
    pub fn new(rungs: usize, what: &str) -> Self {
        Self {
            bar: progress::bar(rungs as u64, what),
            rung: None,
            done: 0,
        }
    }

    /// A row of the rung of `instances` and `triangles` was measured, by
    /// `method`.
    pub fn row(&mut self, instances: usize, triangles: usize, method: &str) {
        if self.rung.is_some_and(|r| r != (instances, triangles)) {
            self.done += 1;
            self.bar.set_position(self.done);
        }
        self.rung = Some((instances, triangles));
        self.bar
            .set_message(format!("{instances} × {triangles} triangles, {method}"));
    }

    /// Clears the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
