//! Progress of long work, drawn on standard error when it is a terminal and
//! hidden otherwise (piped, redirected, in tests), so that piped output
//! stays exactly the lines asked for.

use std::io::IsTerminal;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Where bars go: standard error on a terminal, nowhere otherwise.
fn target() -> ProgressDrawTarget {
    if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    }
}

/// A bar of `len` steps, labelled `what`; its message says what the
/// current step is.
pub fn bar(len: u64, what: &str) -> ProgressBar {
    let style = ProgressStyle::with_template(
        "{prefix} [{bar:32}] {pos}/{len} {elapsed_precise}, {eta} left  {msg}",
    )
    .map(|s| s.progress_chars("=> "))
    .unwrap_or_else(|_| ProgressStyle::default_bar());
    let bar = ProgressBar::with_draw_target(Some(len), target())
        .with_style(style)
        .with_prefix(what.to_string());
    tick(&bar);
    bar
}

/// Redraws a drawn bar by itself, so that its clock moves between steps
/// that take seconds.
fn tick(bar: &ProgressBar) {
    if !bar.is_hidden() {
        bar.enable_steady_tick(Duration::from_millis(250));
    }
}

/// A spinner for work whose length is not known, labelled `what`, turning
/// by itself until it is finished.
pub fn spinner(what: &str) -> ProgressBar {
    let style = ProgressStyle::with_template("{spinner} {msg} {elapsed_precise}")
        .unwrap_or_else(|_| ProgressStyle::default_spinner());
    let spinner = ProgressBar::with_draw_target(None, target())
        .with_style(style)
        .with_message(what.to_string());
    tick(&spinner);
    spinner
}
