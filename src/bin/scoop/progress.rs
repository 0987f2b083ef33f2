//! Progress for a person: a bar on a terminal, log lines otherwise.

use super::*;

/// An interval reporter: a progress bar on a terminal, log lines otherwise.
pub(crate) enum Reporter {
    Bar(indicatif::ProgressBar),
    Log { total: u64, next_tenth: u64 },
}

impl Reporter {
    pub(crate) fn new(total: u64) -> Self {
        if std::io::stderr().is_terminal() {
            let bar = indicatif::ProgressBar::new(total);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:24}] {pos}/{len} steps, eta {eta}, {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            Reporter::Bar(bar)
        } else {
            Reporter::Log {
                total,
                next_tenth: 1,
            }
        }
    }

    pub(crate) fn update(&mut self, done: u64, t: f64, energy: f64) {
        self.report(
            done,
            &format!("t = {t:.4} s"),
            &format!("mean kinetic energy {energy:.3e} J"),
        );
    }

    /// Like `update`, with the scoop's phase in place of the kinetic energy.
    pub(crate) fn update_phase(&mut self, done: u64, t: f64, phase: &str) {
        self.report(done, &format!("t = {t:.3} s, {phase}"), "");
    }

    /// The bar's position and message; on a log, a line every tenth of the
    /// run with the message and `extra`.
    pub(crate) fn report(&mut self, done: u64, message: &str, extra: &str) {
        match self {
            Reporter::Bar(bar) => {
                bar.set_message(message.to_string());
                bar.set_position(done);
            }
            Reporter::Log { total, next_tenth } => {
                if done * 10 >= *next_tenth * *total {
                    let sep = if extra.is_empty() { "" } else { ", " };
                    log::info!(
                        "{:3.0} %: step {done}/{total}, {message}{sep}{extra}",
                        100.0 * done as f64 / *total as f64
                    );
                    *next_tenth = (done * 10 / *total) + 1;
                }
            }
        }
    }

    pub(crate) fn finish(&self) {
        if let Reporter::Bar(bar) = self {
            bar.finish_and_clear();
        }
    }
}
