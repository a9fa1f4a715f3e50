//! Progress bars of the long-running commands, drawn on stderr only when
//! stderr is a terminal: piped or redirected output never gets bar
//! characters or control sequences.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// Steps of a bar driven by a 0..=1 fraction.
pub const FRACTION_STEPS: u64 = 1000;

/// A bar of `len` steps labelled `message`, hidden unless stderr is a terminal.
pub fn bar(len: u64, message: &str) -> ProgressBar {
    let target = if std::io::stderr().is_terminal() {
        ProgressDrawTarget::stderr()
    } else {
        ProgressDrawTarget::hidden()
    };
    let bar = ProgressBar::with_draw_target(Some(len), target);
    if let Ok(style) =
        ProgressStyle::with_template("{msg:10} [{elapsed_precise}] {wide_bar} {percent:>3}%")
    {
        bar.set_style(style);
    }
    bar.set_message(message.to_string());
    bar
}

/// Moves a [`FRACTION_STEPS`] bar to `fraction` (clamped to 0..=1).
pub fn set_fraction(bar: &ProgressBar, fraction: f64) {
    let f = if fraction.is_finite() {
        fraction.clamp(0.0, 1.0)
    } else {
        0.0
    };
    bar.set_position((f * FRACTION_STEPS as f64).round() as u64);
}
