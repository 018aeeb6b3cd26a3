//! Live progress of runs to equilibrium: an indicatif spinner with the five criteria, shown
//! only on a terminal and only once a run has lasted more than two seconds.

use granresp::protocol::Status;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// Seconds before the display appears.
const DELAY_S: f64 = 2.0;

/// A lazily shown progress line.
pub struct Progress {
    label: String,
    bar: Option<ProgressBar>,
    enabled: bool,
}

impl Progress {
    /// A display for a run called `label`; silent when `quiet` or stderr is no terminal.
    pub fn new(label: &str, quiet: bool) -> Progress {
        Progress { label: label.to_string(), bar: None, enabled: !quiet && std::io::stderr().is_terminal() }
    }

    /// Shows the latest status.
    pub fn update(&mut self, s: &Status) {
        if !self.enabled || s.elapsed_s < DELAY_S {
            return;
        }
        let bar = self.bar.get_or_insert_with(|| {
            let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            b.set_style(
                ProgressStyle::with_template("{spinner} [{elapsed_precise}] {prefix} {msg}").expect("valid template"),
            );
            b.set_prefix(self.label.clone());
            b
        });
        let c = &s.criteria;
        bar.set_message(format!(
            "step {} | changed {} | sliding {} | bottom err {:.1e} | min contacts {} | KE {:.1e}",
            s.step,
            c.contacts_changed,
            c.sliding_contacts,
            c.bottom_force_rel_error,
            c.min_contacts,
            c.kinetic_energy_per_grain
        ));
        bar.tick();
    }

    /// Removes the display.
    pub fn finish(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
    }
}
