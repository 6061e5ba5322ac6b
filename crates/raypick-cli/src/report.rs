//! How the measuring subcommands report: rows as JSON lines while they are
//! measured (`--json`), then the table, printed and written to a file.

use std::io::Write;

use indicatif::ProgressBar;
use serde::Serialize;

use crate::json::to_line;
use crate::out_dir::OutDir;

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

/// Moves `bar` (one step a rung of `ladder`) to the rung of a row of
/// `instances` instances, naming the rung and `method`.
pub fn on_rung(bar: &ProgressBar, ladder: &[(usize, usize)], instances: usize, method: &str) {
    if let Some(k) = ladder.iter().position(|&(i, _)| i == instances) {
        bar.set_position(k as u64);
    }
    bar.set_message(format!("{instances} instances, {method}"));
}
