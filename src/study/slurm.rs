//! SLURM batch scripts of a study: a job array with one task per element (`study.sbatch`),
//! a merge that runs after the array (`merge.sbatch`), and `submit.sh` that submits both with
//! `--dependency=afterany:<array job>`. The time limit comes from the measured cost of the
//! tasks already done (twice the longest, at least five minutes), else from a default.

use super::plan::Plan;
use super::run::{TaskState, read_record, task_state};
use super::{CheckpointPolicy, make_out_dir, write_text};
use anyhow::{Context, Result};
use std::path::{Path, PathBuf};

/// Threads of each array element (`--cpus-per-task`).
pub const CPUS_PER_TASK: usize = 2;

/// What [`slurm_scripts`] wrote.
pub struct SlurmScripts {
    /// `study.sbatch`, `merge.sbatch` and `submit.sh`.
    pub files: Vec<PathBuf>,
    /// Array elements.
    pub tasks: usize,
    /// Time limit per element, minutes.
    pub minutes: u64,
    /// Whether the limit was measured (true) or the default (false).
    pub measured: bool,
}

/// A path made absolute (the jobs run from SLURM's working directory).
fn absolute(p: &Path) -> Result<PathBuf> {
    std::path::absolute(p).with_context(|| format!("{}: cannot make absolute", p.display()))
}

/// Single-quotes a path for the shell.
fn quoted(p: &Path) -> String {
    format!("'{}'", p.display().to_string().replace('\'', "'\\''"))
}

/// Writes `out/study.sbatch`, `out/merge.sbatch` and `out/submit.sh` running the binary `exe`
/// on the study of `plan`; `partition` is added when given; `default_minutes` is the time
/// limit per task when no task of `out` is done yet.
pub fn slurm_scripts(
    plan: &Plan,
    out: &Path,
    exe: &Path,
    partition: Option<&str>,
    default_minutes: u64,
    ckpt: CheckpointPolicy,
) -> Result<SlurmScripts> {
    anyhow::ensure!(default_minutes >= 1, "--time-per-task: must be at least 1 minute");
    anyhow::ensure!(!plan.tasks.is_empty(), "the study has no tasks");
    make_out_dir(&out.join("slurm"))?;
    let (exe, study, out) = (absolute(exe)?, absolute(&plan.path)?, absolute(out)?);
    let max_wall = plan
        .tasks
        .iter()
        .filter(|t| task_state(&out, t) == TaskState::Done)
        .filter_map(|t| read_record(&out, t).map(|r| r.wall_s))
        .fold(None, |m: Option<f64>, w| Some(m.map_or(w, |m| m.max(w))));
    let (minutes, measured) = match max_wall {
        Some(w) => (((2.0 * w / 60.0).ceil() as u64).max(5), true),
        None => (default_minutes, false),
    };
    let part = partition.map(|p| format!("#SBATCH --partition={p}\n")).unwrap_or_default();
    let logs = out.join("slurm");
    let array = format!(
        "#!/bin/bash\n\
         # One study task per array element. Its long runs checkpoint every {every} s; SIGTERM\n\
         # (time limit, scancel, preemption) saves the state at once; a requeued element\n\
         # continues its task from the checkpoints in its folder (a done task is skipped).\n\
         #SBATCH --job-name=granresp-study\n\
         #SBATCH --array=0-{last}\n\
         #SBATCH --cpus-per-task={CPUS_PER_TASK}\n\
         #SBATCH --time={minutes}\n\
         #SBATCH --requeue\n\
         #SBATCH --open-mode=append\n\
         #SBATCH --output={logs}/%A_%a.out\n\
         {part}\
         exec {exe} study run {study} --out {out} --task \"$SLURM_ARRAY_TASK_ID\" --threads \"${{SLURM_CPUS_PER_TASK:-{CPUS_PER_TASK}}}\" --checkpoint-every {every} --quiet\n",
        every = ckpt.every_s,
        last = plan.tasks.len() - 1,
        logs = logs.display(),
        exe = quoted(&exe),
        study = quoted(&study),
        out = quoted(&out),
    );
    let merge = format!(
        "#!/bin/bash\n\
         # Merges the study after its array (results.csv, ensembles/, figures/).\n\
         #SBATCH --job-name=granresp-merge\n\
         #SBATCH --cpus-per-task=1\n\
         #SBATCH --time=30\n\
         #SBATCH --output={logs}/merge_%j.out\n\
         {part}\
         {exe} study status {study} --out {out}\n\
         exec {exe} study merge {study} --out {out}\n",
        logs = logs.display(),
        exe = quoted(&exe),
        study = quoted(&study),
        out = quoted(&out),
    );
    let submit = format!(
        "#!/bin/sh\n\
         # Submits the study's job array, then its merge once every element has ended.\n\
         set -eu\n\
         array=$(sbatch --parsable {sb})\n\
         array=${{array%%;*}}\n\
         merge=$(sbatch --parsable --dependency=afterany:\"$array\" {mb})\n\
         merge=${{merge%%;*}}\n\
         echo \"array job $array ({n} tasks), merge job $merge\"\n",
        sb = quoted(&out.join("study.sbatch")),
        mb = quoted(&out.join("merge.sbatch")),
        n = plan.tasks.len(),
    );
    let files = vec![out.join("study.sbatch"), out.join("merge.sbatch"), out.join("submit.sh")];
    for (f, text) in files.iter().zip([array, merge, submit]) {
        write_text(f, &text)?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(f, std::fs::Permissions::from_mode(0o755))
                .with_context(|| format!("{}: cannot make executable", f.display()))?;
        }
    }
    Ok(SlurmScripts { files, tasks: plan.tasks.len(), minutes, measured })
}
