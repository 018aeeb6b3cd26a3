//! A study file expanded into its plan: every parameter combination (the `[zip]` rows times
//! the `[grid]` product) times every size and realization is one task with a stable id
//! derived from its position and parameters (`t0007-mu0.3-N400-s2`). A task's scene is the
//! base scene serialized to a TOML table, its keys set, its grid size set, deserialized and
//! validated by [`Scene::validate`]; its response options are the study's with the
//! `response.*` keys set. The format is [`crate::io::study_file`]; running is [`super::run`].

use super::respond::ResponseOptions;
use crate::io::study_file::{StudyFile, StudyFileError};
use crate::io::sweep_file::rows_of;
use crate::response::study::Method;
use crate::scene::Scene;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// One task: one realization's deposition and its responses for one parameter combination.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct Task {
    /// Position in the plan (the SLURM array index).
    pub index: usize,
    /// Stable id, also the name of the task's folder `tasks/<id>/`.
    pub id: String,
    /// Index of the task's parameter combination in [`Plan::combos`].
    pub combo: usize,
    /// The combination's values, in the order of [`Plan::keys`].
    pub values: Vec<toml::Value>,
    /// Mobile grains of the layer.
    pub n_grains: usize,
    /// Seed of the realization.
    pub seed: u64,
}

/// A study file and its tasks.
#[derive(Clone, Debug)]
pub struct Plan {
    /// The study file's path.
    pub path: PathBuf,
    /// The study file as read.
    pub study: StudyFile,
    /// The base scene.
    pub base: Scene,
    /// The varied keys: the `[zip]` keys, then the `[grid]` keys (each sorted).
    pub keys: Vec<String>,
    /// Every parameter combination, values in the order of `keys`.
    pub combos: Vec<Vec<toml::Value>>,
    /// Combinations x sizes x realizations, in that nesting.
    pub tasks: Vec<Task>,
}

/// A value as a short text: numbers as written, strings bare, arrays joined by `_`.
pub fn value_text(v: &toml::Value) -> String {
    match v {
        toml::Value::String(s) => s.clone(),
        toml::Value::Float(f) => format!("{f}"),
        toml::Value::Integer(i) => format!("{i}"),
        toml::Value::Boolean(b) => format!("{b}"),
        toml::Value::Array(a) => a.iter().map(value_text).collect::<Vec<_>>().join("_"),
        other => other.to_string(),
    }
}

/// Characters kept in a task id; others become `_`.
pub fn id_safe(s: &str) -> String {
    s.chars().map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '_') { c } else { '_' }).collect()
}

/// Sets the dotted key `key` of `table` to `value` (the key is known: checked with the file).
fn set_dotted(table: &mut toml::Table, key: &str, value: toml::Value) {
    let mut t = table;
    let parts: Vec<&str> = key.split('.').collect();
    for part in &parts[..parts.len() - 1] {
        // A section left out of the serialized base (the default `[preparation]`) is created.
        t = t
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("a checked scene key");
    }
    t.insert(parts[parts.len() - 1].to_string(), value);
}

impl Plan {
    /// Reads a study file and expands it (errors name the file and key).
    pub fn read(path: &Path) -> Result<Plan, StudyFileError> {
        let study = StudyFile::read(path)?;
        let base = study.base_scene(path)?;
        Plan::expand(path, study, base)
    }

    /// Expands `study` (read from `path`) on the base scene `base`. Every combination's
    /// scene must deserialize (a value of the wrong type is refused here, naming its key);
    /// [`Scene::validate`]'s refusals are the tasks' own failures.
    pub fn expand(path: &Path, study: StudyFile, base: Scene) -> Result<Plan, StudyFileError> {
        let src = path.display().to_string();
        let zip_keys: Vec<String> = study.zip.keys().cloned().collect();
        let grid_keys: Vec<String> = study.grid.keys().cloned().collect();
        let zip_rows = study.zip.values().next().map_or(1, Vec::len);
        let mut combos: Vec<Vec<toml::Value>> = Vec::new();
        let grid_lens: Vec<usize> = grid_keys.iter().map(|k| study.grid[k].len()).collect();
        let grid_count: usize = grid_lens.iter().product();
        for z in 0..zip_rows {
            for g in 0..grid_count {
                let mut values: Vec<toml::Value> = zip_keys.iter().map(|k| study.zip[k][z].clone()).collect();
                // The last grid key varies fastest.
                let mut rest = g;
                let mut grid_values = vec![toml::Value::Boolean(false); grid_keys.len()];
                for (i, k) in grid_keys.iter().enumerate().rev() {
                    grid_values[i] = study.grid[k][rest % grid_lens[i]].clone();
                    rest /= grid_lens[i];
                }
                values.extend(grid_values);
                combos.push(values);
            }
        }
        let keys: Vec<String> = zip_keys.into_iter().chain(grid_keys).collect();
        // Short labels: the last part of each key, or the whole key when two share it.
        let short: Vec<String> = keys
            .iter()
            .map(|k| {
                let last = k.rsplit('.').next().unwrap_or(k);
                let shared = keys.iter().filter(|o| o.rsplit('.').next() == Some(last)).count() > 1;
                if shared { k.replace('.', "_") } else { last.to_string() }
            })
            .collect();
        let mut plan = Plan { path: path.to_path_buf(), study, base, keys, combos, tasks: Vec::new() };
        for (c, values) in plan.combos.iter().enumerate() {
            let labels: Vec<String> =
                short.iter().zip(values).map(|(k, v)| id_safe(&format!("{k}{}", value_text(v)))).collect();
            for (&n, &reals) in plan.study.sizes.iter().zip(&plan.study.realizations) {
                for r in 0..reals as u64 {
                    let seed = plan.study.first_seed + r;
                    let index = plan.tasks.len();
                    let mut id = format!("t{index:04}");
                    for l in &labels {
                        id.push('-');
                        id.push_str(l);
                    }
                    id.push_str(&format!("-N{n}-s{seed}"));
                    plan.tasks.push(Task { index, id, combo: c, values: values.clone(), n_grains: n, seed });
                }
            }
        }
        for t in plan.tasks.iter().filter(|t| t.seed == plan.study.first_seed) {
            plan.unvalidated_scene(t).map_err(|(key, message)| StudyFileError { path: src.clone(), key, message })?;
            plan.options_of(t).map_err(|(key, message)| StudyFileError { path: src.clone(), key, message })?;
        }
        Ok(plan)
    }

    /// The task `sel` names: its id, or its index in the plan.
    pub fn task(&self, sel: &str) -> anyhow::Result<&Task> {
        if let Some(t) = self.tasks.iter().find(|t| t.id == sel) {
            return Ok(t);
        }
        match sel.parse::<usize>() {
            Ok(i) if i < self.tasks.len() => Ok(&self.tasks[i]),
            _ => anyhow::bail!("--task: '{sel}' is no task id nor an index in 0..{} of the plan", self.tasks.len()),
        }
    }

    /// The pairs (key, value) of a task's combination.
    pub fn params<'a>(&'a self, task: &'a Task) -> impl Iterator<Item = (&'a str, &'a toml::Value)> {
        self.keys.iter().map(String::as_str).zip(&task.values)
    }

    /// The task's scene before validation, or (key, why) when a value does not fit its key.
    fn unvalidated_scene(&self, task: &Task) -> Result<Scene, (String, String)> {
        let mut table = toml::Table::try_from(&self.base).expect("a scene serializes to a TOML table");
        for (key, value) in self.params(task).filter(|(k, _)| !k.starts_with("response.")) {
            set_dotted(&mut table, key, value.clone());
        }
        let rows = rows_of(task.n_grains).expect("checked sizes");
        set_dotted(&mut table, "layer.n_rows", toml::Value::Integer(rows as i64));
        set_dotted(&mut table, "layer.n_cols", toml::Value::Integer(4 * rows as i64));
        let text = toml::to_string(&table).expect("a TOML table prints");
        Scene::parse_toml(&text).map_err(|e| {
            let axis = if self.study.zip.contains_key(&e.key) { "zip" } else { "grid" };
            (format!("{axis}.{}", e.key), e.reason)
        })
    }

    /// The task's validated scene; the error is the scene's own refusal (naming its key).
    pub fn scene_of(&self, task: &Task) -> anyhow::Result<Scene> {
        let scene = self.unvalidated_scene(task).map_err(|(k, why)| anyhow::anyhow!("{k}: {why}"))?;
        scene.validate()?;
        Ok(scene)
    }

    /// The task's response options (no figures: the study draws its own), or (key, why).
    pub fn options_of(&self, task: &Task) -> Result<ResponseOptions, (String, String)> {
        let r = &self.study.response;
        let method = |m: &str| match m {
            "md" => Ok(Method::Md),
            "linear" => Ok(Method::Linear),
            _ => Err(format!("must be \"md\" or \"linear\", got \"{m}\"")),
        };
        let mut o = ResponseOptions {
            f0_weights: r.f0,
            depths_over_h: r.depths.clone(),
            window_over_z: r.window_over_z,
            spacing_over_mean_d: r.spacing,
            points: None,
            method: method(&r.method).map_err(|e| ("response.method".to_string(), e))?,
            md_to_rest: false,
            static_solve_creep: false,
            time_step_factor: None,
            figures: false,
        };
        for (key, v) in self.params(task).filter(|(k, _)| k.starts_with("response.")) {
            let axis = if self.study.zip.contains_key(key) { "zip" } else { "grid" };
            let bad = |what: &str| (format!("{axis}.{key}"), format!("{what}, got {v}"));
            let num = |v: &toml::Value| v.as_float().or_else(|| v.as_integer().map(|i| i as f64));
            match key {
                "response.f0" => o.f0_weights = Some(num(v).ok_or_else(|| bad("must be a number"))?),
                "response.window_over_z" => o.window_over_z = num(v).ok_or_else(|| bad("must be a number"))?,
                "response.spacing" => o.spacing_over_mean_d = num(v).ok_or_else(|| bad("must be a number"))?,
                "response.depths" => {
                    let a = v.as_array().ok_or_else(|| bad("must be a list of z/h"))?;
                    o.depths_over_h = a.iter().map(num).collect::<Option<_>>().ok_or_else(|| bad("must be numbers"))?;
                }
                "response.method" => {
                    o.method = method(v.as_str().unwrap_or("")).map_err(|e| (format!("{axis}.{key}"), e))?
                }
                _ => unreachable!("checked response keys"),
            }
        }
        Ok(o)
    }

    /// One line per task: its index, id, size, seed and parameters.
    pub fn lines(&self) -> Vec<String> {
        self.tasks
            .iter()
            .map(|t| {
                let params: Vec<String> = self.params(t).map(|(k, v)| format!("{k}={}", value_text(v))).collect();
                format!("{:>4} {} N={} seed={} {}", t.index, t.id, t.n_grains, t.seed, params.join(" "))
            })
            .collect()
    }
}
