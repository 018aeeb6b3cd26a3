//! `granresp study`: production studies from a study file (plan, run, status, merge, slurm);
//! the library is [`granresp::study::plan`], [`granresp::study::run`],
//! [`granresp::study::merge`] and [`granresp::study::slurm`].

use super::args::{CheckpointEvery, OutDir, Quiet, TwoThreads};
use super::progress::Observer;
use anyhow::{Result, bail};
use granresp::study::merge::merge;
use granresp::study::plan::Plan;
use granresp::study::run::{run_plan, status, write_plan};
use granresp::study::slurm::slurm_scripts;
use std::path::PathBuf;

#[derive(clap::Subcommand)]
pub enum StudyCommand {
    /// List the tasks (index, id, size, seed, parameters) and write --out/plan.json.
    Plan(StudyArgs),
    /// Run one task (--task ID or INDEX) or every task that is not done.
    Run {
        #[command(flatten)]
        study: StudyArgs,
        /// The task's id or index in the plan.
        #[arg(long)]
        task: Option<String>,
        #[command(flatten)]
        threads: TwoThreads,
        #[command(flatten)]
        checkpoints: CheckpointEvery,
        #[command(flatten)]
        quiet: Quiet,
    },
    /// Say per task whether it is done, partial, missing or failed (with the reason).
    Status(StudyArgs),
    /// Average the done tasks per combination and size: --out/results.csv, ensembles/, figures/.
    Merge(StudyArgs),
    /// Write a SLURM job array (study.sbatch), its merge (merge.sbatch) and submit.sh into --out.
    Slurm {
        #[command(flatten)]
        study: StudyArgs,
        /// SLURM partition.
        #[arg(long)]
        partition: Option<String>,
        /// Time limit per task in minutes when no task is done yet to measure it.
        #[arg(long, default_value_t = 60)]
        time_per_task: u64,
        #[command(flatten)]
        checkpoints: CheckpointEvery,
    },
}

/// The study file and the output directory.
#[derive(clap::Args)]
pub struct StudyArgs {
    /// The study file (TOML).
    study: PathBuf,
    #[command(flatten)]
    out: OutDir,
}

impl StudyArgs {
    fn plan(&self) -> Result<Plan> {
        Ok(Plan::read(&self.study)?)
    }
}

/// Runs `granresp study ...`.
pub fn study(c: StudyCommand) -> Result<()> {
    match c {
        StudyCommand::Plan(a) => {
            let plan = a.plan()?;
            std::fs::create_dir_all(&a.out.out)?;
            write_plan(&plan, &a.out.out)?;
            for line in plan.lines() {
                outln!("{line}");
            }
            outln!("{} tasks; wrote {}", plan.tasks.len(), a.out.out.join("plan.json").display());
        }
        StudyCommand::Run { study, task, threads, checkpoints, quiet } => {
            let plan = study.plan()?;
            let policy = checkpoints.policy()?;
            super::progress::catch_signals();
            let observer = Observer::new(quiet.quiet);
            let r = run_plan(&plan, &study.out.out, task.as_deref(), policy, threads.threads, &observer)?;
            outln!("study run: {} ran, {} already done, {} failed", r.ran.len(), r.skipped.len(), r.failed.len());
            if !r.failed.is_empty() {
                let list: Vec<String> = r.failed.iter().map(|(id, why)| format!("{id} ({why})")).collect();
                bail!("{} task(s) failed: {}", r.failed.len(), list.join("; "));
            }
        }
        StudyCommand::Status(a) => {
            let report = status(&a.plan()?, &a.out.out);
            for line in &report.lines {
                outln!("{line}");
            }
            outln!("{}", report.summary_line());
        }
        StudyCommand::Merge(a) => {
            let plan = a.plan()?;
            let m = merge(&plan, &a.out.out)?;
            outln!(
                "study merge: {} rows into {}, {} collapse figures, {} tasks not done left out",
                m.rows,
                m.results.display(),
                m.figures,
                m.missing
            );
        }
        StudyCommand::Slurm { study, partition, time_per_task, checkpoints } => {
            let plan = study.plan()?;
            let policy = checkpoints.policy()?;
            let exe = std::env::current_exe()?;
            let s = slurm_scripts(&plan, &study.out.out, &exe, partition.as_deref(), time_per_task, policy)?;
            let how = if s.measured { "twice the longest done task" } else { "--time-per-task" };
            outln!("study slurm: {} array elements, --time={} min ({how})", s.tasks, s.minutes);
            for f in &s.files {
                outln!("  wrote {}", f.display());
            }
            outln!("submit with: sh {}", s.files[2].display());
        }
    }
    Ok(())
}
