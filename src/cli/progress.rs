//! Live progress on a terminal for the library's [`StudyObserver`]: an indicatif spinner with
//! the five criteria of a run to equilibrium (shown once it has lasted more than two seconds;
//! the first layer's run stands for all), and a counter of finished work items; a study's
//! task counter carries the current task's criteria itself. Notes go to stdout, asides to
//! stderr. Nothing is drawn when quiet or when stderr is no terminal.

use granresp::protocol::Status;
use granresp::study::StudyObserver;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

/// Set by SIGINT or SIGTERM: the running study writes a checkpoint at its next test
/// boundary and stops.
static STOP: OnceLock<Arc<AtomicBool>> = OnceLock::new();

/// Installs the SIGINT and SIGTERM handlers that set [`STOP`] (for the commands whose runs
/// check it: the others keep the default, immediate end). A second signal while the first
/// is pending ends the process at once (exit 130).
pub fn catch_signals() {
    let flag = STOP.get_or_init(|| Arc::new(AtomicBool::new(false)));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        // Registered first, so it sees the flag as the previous signal left it.
        let _ = signal_hook::flag::register_conditional_shutdown(sig, 130, Arc::clone(flag));
        let _ = signal_hook::flag::register(sig, Arc::clone(flag));
    }
}

/// Seconds before the spinner appears.
const DELAY_S: f64 = 2.0;

/// A study's progress on the terminal.
pub struct Observer {
    shown: bool,
    spinner: Mutex<Option<ProgressBar>>,
    items: Mutex<Option<ProgressBar>>,
    /// The work items counted are a study's tasks: their runs' criteria go on that bar.
    tasks: AtomicBool,
}

impl Observer {
    /// An observer that draws nothing when `quiet` (notes are still printed).
    pub fn new(quiet: bool) -> Observer {
        Observer {
            shown: !quiet && std::io::stderr().is_terminal(),
            spinner: Mutex::new(None),
            items: Mutex::new(None),
            tasks: AtomicBool::new(false),
        }
    }
}

/// Clears and drops the bar in `slot`, if any.
fn clear(slot: &Mutex<Option<ProgressBar>>) {
    if let Some(b) = slot.lock().expect("progress lock").take() {
        b.finish_and_clear();
    }
}

/// The criteria of one test, in the words of the progress line.
fn criteria_line(s: &Status) -> String {
    format!("step {} | {}", s.step, s.criteria)
}

impl StudyObserver for Observer {
    fn relaxing(&self, label: &str, layer: usize, s: &Status) {
        if !self.shown || layer != 0 {
            return;
        }
        if self.tasks.load(Ordering::Relaxed) {
            if let Some(b) = self.items.lock().expect("progress lock").as_ref() {
                b.set_message(format!("{label}: {}", criteria_line(s)));
            }
            return;
        }
        if s.elapsed_s < DELAY_S {
            return;
        }
        let mut slot = self.spinner.lock().expect("progress lock");
        let bar = slot.get_or_insert_with(|| {
            // The clock counts from the start of the run, not from when the spinner appears.
            let b = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr())
                .with_elapsed(std::time::Duration::from_secs_f64(s.elapsed_s));
            let style = ProgressStyle::with_template("{spinner} [{elapsed_precise}] {prefix} {msg}");
            b.set_style(style.expect("valid template"));
            b.set_prefix(label.to_string());
            b
        });
        bar.set_message(criteria_line(s));
        bar.tick();
    }

    fn relaxed(&self) {
        clear(&self.spinner);
        if let Some(b) = self.items.lock().expect("progress lock").as_ref() {
            b.set_message("");
        }
    }

    fn items(&self, label: &str, n: u64) {
        let target = if self.shown { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() };
        let bar = ProgressBar::with_draw_target(Some(n), target);
        let tasks = label.starts_with("study");
        self.tasks.store(tasks, Ordering::Relaxed);
        let unit = if tasks { " tasks" } else { " points" };
        // A study's second line is its current task's criteria.
        let second = if tasks { "\n  {wide_msg}" } else { "" };
        let style = ProgressStyle::with_template(&format!(
            "{{prefix}} [{{elapsed_precise}}] {{bar:30}} {{pos}}/{{len}}{unit}, eta {{eta}}{second}"
        ));
        bar.set_style(style.expect("valid template"));
        bar.set_prefix(label.to_string());
        *self.items.lock().expect("progress lock") = Some(bar);
    }

    fn item_done(&self) {
        if let Some(b) = self.items.lock().expect("progress lock").as_ref() {
            b.inc(1);
        }
    }

    fn items_done(&self) {
        clear(&self.items);
        self.tasks.store(false, Ordering::Relaxed);
    }

    fn note(&self, line: &str) {
        outln!("{line}");
    }

    fn aside(&self, line: &str) {
        eprintln!("{line}");
    }

    fn stop_requested(&self) -> bool {
        STOP.get().is_some_and(|f| f.load(Ordering::Relaxed))
    }
}
