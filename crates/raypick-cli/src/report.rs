//! How the measuring subcommands report: rows as JSON lines while they are
//! measured (`--json`), then the table, printed and written to a file.

use std::io::Write;
use std::path::Path;

use serde::Serialize;

use crate::json::to_line;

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
/// writes it to `dir/name`, making `dir` if needed.
pub fn write_table(
    json: bool,
    out: &mut impl Write,
    table: &str,
    dir: &Path,
    name: &str,
) -> Result<(), String> {
    if !json {
        write!(out, "{table}").map_err(crate::io_error)?;
    }
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let path = dir.join(name);
    std::fs::write(&path, table).map_err(|e| format!("{}: {e}", path.display()))
}
