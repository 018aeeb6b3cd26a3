//! Live progress on a terminal: an indicatif spinner with the five criteria of a run to
//! equilibrium (shown once a run has lasted more than two seconds), a counter of finished work
//! items, and [`Observer`], which shows a study's progress through both, prints its notes to
//! stdout and its asides to stderr.

use granresp::protocol::Status;
use granresp::study::StudyObserver;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;

/// Seconds before the display appears.
const DELAY_S: f64 = 2.0;

/// True when progress may be drawn: not `quiet` and stderr is a terminal.
fn shown(quiet: bool) -> bool {
    !quiet && std::io::stderr().is_terminal()
}

/// A lazily shown progress line.
pub struct Progress {
    label: String,
    bar: Option<ProgressBar>,
    enabled: bool,
}

impl Progress {
    /// A display for a run called `label`; silent when `quiet` or stderr is no terminal.
    pub fn new(label: &str, quiet: bool) -> Progress {
        Progress { label: label.to_string(), bar: None, enabled: shown(quiet) }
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

/// A study's progress on the terminal; notes go to stdout.
pub struct Observer {
    quiet: bool,
    /// The relaxation of the first layer stands for all of them.
    relax: Mutex<Option<Progress>>,
    items: Mutex<Option<ProgressBar>>,
}

impl Observer {
    /// An observer that draws nothing when `quiet` (notes are still printed).
    pub fn new(quiet: bool) -> Observer {
        Observer { quiet, relax: Mutex::new(None), items: Mutex::new(None) }
    }
}

impl StudyObserver for Observer {
    fn relaxing(&self, label: &str, layer: usize, status: &Status) {
        if layer == 0 {
            let mut p = self.relax.lock().expect("progress lock");
            p.get_or_insert_with(|| Progress::new(label, self.quiet)).update(status);
        }
    }

    fn relaxed(&self) {
        if let Some(mut p) = self.relax.lock().expect("progress lock").take() {
            p.finish();
        }
    }

    fn items(&self, label: &str, n: u64) {
        let target = if shown(self.quiet) { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() };
        let bar = ProgressBar::with_draw_target(Some(n), target);
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{elapsed_precise}] {bar:30} {pos}/{len} points, eta {eta}")
                .expect("valid template"),
        );
        bar.set_prefix(label.to_string());
        *self.items.lock().expect("progress lock") = Some(bar);
    }

    fn item_done(&self) {
        if let Some(b) = self.items.lock().expect("progress lock").as_ref() {
            b.inc(1);
        }
    }

    fn items_done(&self) {
        if let Some(b) = self.items.lock().expect("progress lock").take() {
            b.finish_and_clear();
        }
    }

    fn note(&self, line: &str) {
        println!("{line}");
    }

    fn aside(&self, line: &str) {
        eprintln!("{line}");
    }
}
