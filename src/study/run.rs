//! Running a plan's tasks, one at a time with its overload points in parallel (results do
//! not depend on the thread count), each writing only inside `<out>/tasks/<id>/`:
//! `layer.ckpt`, `points.csv`, `ensemble.csv`, `summary.json`, and `task.json` (parameters
//! and status) last; a failed task writes `failed.json` with the reason instead and does not
//! stop the others. A task whose outputs are complete is done and is skipped; a partial one
//! (killed) is rerun, reusing its finished layer checkpoint, so it ends with the same files.

use super::deposit::deposited_layer;
use super::plan::{Plan, Task};
use super::respond::{check_sum_rule, respond_layers};
use super::{CheckpointPolicy, StudyObserver, make_out_dir, thread_pool, write_json};
use crate::io::checkpoint;
use crate::io::provenance::Provenance;
use crate::process::cpu_seconds;
use crate::protocol::layer::Layer;
use crate::response::report::ResponseSummary;
use crate::with_world;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `task.json`: a task's parameters and status.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TaskRecord {
    /// The task's id.
    pub id: String,
    /// Its index in the plan.
    pub index: usize,
    /// Mobile grains.
    pub n_grains: usize,
    /// Realization seed.
    pub seed: u64,
    /// The varied keys and their values.
    pub params: BTreeMap<String, toml::Value>,
    /// `running`, `done` or `failed`.
    pub status: String,
    /// Time steps of the deposition.
    pub deposit_steps: u64,
    /// Time steps of the responses (references and points).
    pub response_steps: u64,
    /// Wall seconds of the task's last run.
    pub wall_s: f64,
    /// CPU seconds of the task's last run (all threads; NaN where unknown).
    pub cpu_s: f64,
}

/// `failed.json`: why a task failed.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct TaskFailure {
    /// The task's id.
    pub id: String,
    /// The error, one line.
    pub reason: String,
}

/// Where a task stands.
#[derive(Clone, Debug, PartialEq)]
pub enum TaskState {
    /// Every output is there and `task.json` says done.
    Done,
    /// Its folder exists but it is neither done nor failed (running, or killed).
    Partial,
    /// Not started.
    Missing,
    /// It failed, for this reason.
    Failed(String),
}

impl TaskState {
    /// `done`, `partial`, `missing` or `failed`.
    pub fn name(&self) -> &'static str {
        match self {
            TaskState::Done => "done",
            TaskState::Partial => "partial",
            TaskState::Missing => "missing",
            TaskState::Failed(_) => "failed",
        }
    }
}

/// The folder of a task.
pub fn task_dir(out: &Path, task: &Task) -> PathBuf {
    out.join("tasks").join(&task.id)
}

/// The files of a finished task, `task.json` excepted.
const OUTPUTS: [&str; 4] = ["layer.ckpt", "points.csv", "ensemble.csv", "summary.json"];

/// A task's `task.json`, if readable.
pub fn read_record(out: &Path, task: &Task) -> Option<TaskRecord> {
    let text = std::fs::read_to_string(task_dir(out, task).join("task.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// A done task's `summary.json`.
pub fn read_summary(out: &Path, task: &Task) -> Result<ResponseSummary> {
    let path = task_dir(out, task).join("summary.json");
    let text = std::fs::read_to_string(&path).with_context(|| format!("{}: cannot read", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not a response summary", path.display()))
}

/// Where `task` stands in `out`.
pub fn task_state(out: &Path, task: &Task) -> TaskState {
    let dir = task_dir(out, task);
    if !dir.exists() {
        return TaskState::Missing;
    }
    let done = read_record(out, task).is_some_and(|r| r.status == "done" && r.id == task.id);
    if done && OUTPUTS.iter().all(|f| dir.join(f).exists()) {
        return TaskState::Done;
    }
    if let Ok(text) = std::fs::read_to_string(dir.join("failed.json")) {
        let reason = serde_json::from_str::<TaskFailure>(&text).map(|f| f.reason).unwrap_or(text);
        return TaskState::Failed(reason);
    }
    TaskState::Partial
}

/// The state of every task of a plan, as `status` reports it.
pub struct StatusReport {
    /// One line per task: index, id, state (with the reason of a failure).
    pub lines: Vec<String>,
    /// Tasks done, partial, missing, failed.
    pub counts: [usize; 4],
}

impl StatusReport {
    /// The closing line: the counts.
    pub fn summary_line(&self) -> String {
        let [d, p, m, f] = self.counts;
        format!("{} tasks: {d} done, {p} partial, {m} missing, {f} failed", self.counts.iter().sum::<usize>())
    }
}

/// Where every task of `plan` stands in `out`.
pub fn status(plan: &Plan, out: &Path) -> StatusReport {
    let mut report = StatusReport { lines: Vec::new(), counts: [0; 4] };
    for t in &plan.tasks {
        let s = task_state(out, t);
        let k = match s {
            TaskState::Done => 0,
            TaskState::Partial => 1,
            TaskState::Missing => 2,
            TaskState::Failed(_) => 3,
        };
        report.counts[k] += 1;
        report.lines.push(match &s {
            TaskState::Failed(why) => format!("{:>4} {} failed: {why}", t.index, t.id),
            other => format!("{:>4} {} {}", t.index, t.id, other.name()),
        });
    }
    report
}

/// What [`run_plan`] did.
#[derive(Clone, Debug, Default)]
pub struct StudyRunReport {
    /// Tasks run to the end now.
    pub ran: Vec<String>,
    /// Tasks already done, skipped.
    pub skipped: Vec<String>,
    /// Tasks that failed now, with the reason.
    pub failed: Vec<(String, String)>,
}

/// What a task's inner work shows of itself: the live criteria of its runs (as the study's
/// current task) and the user's stop request; its own work items and notes stay inside
/// (the study's bar counts tasks).
struct TaskObserver<'a> {
    study: &'a dyn StudyObserver,
    task: &'a str,
}

impl StudyObserver for TaskObserver<'_> {
    fn relaxing(&self, label: &str, layer: usize, status: &crate::protocol::Status) {
        self.study.relaxing(&format!("{} {label}", self.task), layer, status);
    }

    fn relaxed(&self) {
        self.study.relaxed();
    }

    fn aside(&self, line: &str) {
        self.study.aside(line);
    }

    fn stop_requested(&self) -> bool {
        self.study.stop_requested()
    }
}

/// Runs the task `select` names (id or index), or every task not done, on `threads` workers
/// into `out`, each task's long runs checkpointed by `ckpt`; a run of every task writes
/// `out/plan.json` too. Failures are recorded and reported, not returned; a stop request
/// ([`super::Interrupted`]) ends the run with the task's state saved, and is returned.
pub fn run_plan(
    plan: &Plan,
    out: &Path,
    select: Option<&str>,
    ckpt: CheckpointPolicy,
    threads: usize,
    observer: &dyn StudyObserver,
) -> Result<StudyRunReport> {
    let tasks: Vec<&Task> = match select {
        Some(s) => vec![plan.task(s)?],
        None => plan.tasks.iter().collect(),
    };
    make_out_dir(out)?;
    // Array elements running one task each write nothing outside their task's folder.
    if select.is_none() {
        write_plan(plan, out)?;
    }
    let pool = thread_pool(threads)?;
    let mut report = StudyRunReport::default();
    observer.items("study tasks", tasks.len() as u64);
    for task in tasks {
        if task_state(out, task) == TaskState::Done {
            report.skipped.push(task.id.clone());
            observer.item_done();
            continue;
        }
        let inner = TaskObserver { study: observer, task: &task.id };
        match pool.install(|| run_task(plan, task, out, ckpt, threads, &inner)) {
            Ok(()) => report.ran.push(task.id.clone()),
            Err(e) if e.is::<super::Interrupted>() => {
                observer.items_done();
                return Err(e);
            }
            Err(e) => {
                let reason = super::one_line(&e);
                let failure = TaskFailure { id: task.id.clone(), reason: reason.clone() };
                write_json(&task_dir(out, task).join("failed.json"), &failure)?;
                report.failed.push((task.id.clone(), reason));
            }
        }
        observer.item_done();
    }
    observer.items_done();
    Ok(report)
}

/// `out/plan.json`: the study file and every task with its parameters.
pub fn write_plan(plan: &Plan, out: &Path) -> Result<()> {
    #[derive(Serialize)]
    struct Entry<'a> {
        index: usize,
        id: &'a str,
        n_grains: usize,
        seed: u64,
        params: BTreeMap<&'a str, &'a toml::Value>,
    }
    #[derive(Serialize)]
    struct PlanFile<'a> {
        study: String,
        keys: &'a [String],
        tasks: Vec<Entry<'a>>,
    }
    let tasks = plan
        .tasks
        .iter()
        .map(|t| Entry {
            index: t.index,
            id: &t.id,
            n_grains: t.n_grains,
            seed: t.seed,
            params: plan.params(t).collect(),
        })
        .collect();
    write_json(&out.join("plan.json"), &PlanFile { study: plan.path.display().to_string(), keys: &plan.keys, tasks })
}

/// The finished layer of another task of `plan` with the same scene and seed as `task` (a
/// task that differs only in response keys), so that it is not deposited again.
fn reusable_layer(plan: &Plan, task: &Task, scene: &crate::scene::Scene, out: &Path) -> Option<Layer> {
    plan.tasks.iter().filter(|t| t.index != task.index && t.seed == task.seed && t.n_grains == task.n_grains).find_map(
        |t| {
            let path = task_dir(out, t).join("layer.ckpt");
            let layer = checkpoint::load(&path).ok()?;
            (layer.scene == *scene && layer.seed == task.seed).then_some(layer)
        },
    )
}

/// Runs one task in the current pool: its layer (the folder's checkpoint if finished, else
/// another task's finished layer of the same scene and seed, else deposited, continuing a
/// killed deposition), its responses, then `task.json` marked done.
fn run_task(
    plan: &Plan,
    task: &Task,
    out: &Path,
    ckpt: CheckpointPolicy,
    threads: usize,
    observer: &dyn StudyObserver,
) -> Result<()> {
    let start = Instant::now();
    let cpu0 = cpu_seconds();
    let dir = task_dir(out, task);
    make_out_dir(&dir)?;
    let _ = std::fs::remove_file(dir.join("failed.json"));
    let mut record = TaskRecord {
        id: task.id.clone(),
        index: task.index,
        n_grains: task.n_grains,
        seed: task.seed,
        params: plan.params(task).map(|(k, v)| (k.to_string(), v.clone())).collect(),
        status: "running".into(),
        deposit_steps: 0,
        response_steps: 0,
        wall_s: 0.0,
        cpu_s: 0.0,
    };
    write_json(&dir.join("task.json"), &record)?;
    let scene = plan.scene_of(task)?;
    let opts = plan.options_of(task).map_err(|(k, why)| anyhow::anyhow!("{k}: {why}"))?;
    let layer = match reusable_layer(plan, task, &scene, out) {
        Some(layer) => {
            let path = dir.join("layer.ckpt");
            checkpoint::save(&layer, &path).with_context(|| format!("{}: cannot write", path.display()))?;
            (path.display().to_string(), layer)
        }
        None => deposited_layer(&scene, task.seed, &dir, ckpt, 0, observer)?,
    };
    record.deposit_steps = with_world!(&layer.1.world, w => w.step_count());
    let cmd = format!("study run {} --task {}", plan.path.display(), task.id);
    let provenance = Provenance::start(threads).with_input("study", &plan.path);
    let summary =
        respond_layers(&[layer], &opts, ckpt, &Default::default(), &dir, &cmd, threads, &provenance, observer)?;
    check_sum_rule(&summary)?;
    record.response_steps =
        summary.reference_steps.iter().sum::<u64>() + summary.points.iter().map(|p| p.steps).sum::<u64>();
    record.status = "done".into();
    record.wall_s = start.elapsed().as_secs_f64();
    record.cpu_s = match (cpu_seconds(), cpu0) {
        (Some(b), Some(a)) => b - a,
        _ => f64::NAN,
    };
    write_json(&dir.join("task.json"), &record)
}
