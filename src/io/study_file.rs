//! The study file (TOML): a base scene (a scene file relative to the study file, or a
//! preset), the sizes with their realizations and first seed, the response options, and the
//! parameter axes: `[grid]` (a product of lists) and `[zip]` (equal-length lists taken
//! together), each over a dotted scene key (`contact.mu`) or a response key
//! (`response.window_over_z`). Owns the format and its checks only (errors name the key);
//! expanding it into tasks is [`crate::study::plan`].

use crate::io::input_file::read_toml_text;
use crate::io::sweep_file::rows_of;
use crate::scene::Scene;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The study format version this build reads.
pub const STUDY_VERSION: u32 = 1;

/// The response keys an axis may vary (besides every scene key).
pub const RESPONSE_KEYS: [&str; 5] =
    ["response.f0", "response.depths", "response.window_over_z", "response.spacing", "response.method"];

/// Scene keys an axis may not vary: the grid size is set by `sizes`.
const SIZE_KEYS: [&str; 2] = ["layer.n_rows", "layer.n_cols"];

/// A study file as read.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct StudyFile {
    /// Format version, [`STUDY_VERSION`].
    pub version: u32,
    /// Base scene file, relative to the study file (exclusive with `preset`).
    #[serde(default)]
    pub scene: Option<PathBuf>,
    /// Base scene preset, e.g. `paper-100` (exclusive with `scene`).
    #[serde(default)]
    pub preset: Option<String>,
    /// Numbers of mobile grains; each must be `4 n_rows^2`.
    pub sizes: Vec<usize>,
    /// Realizations (layers) of each size, same length as `sizes`.
    pub realizations: Vec<usize>,
    /// Seeds of each size are `first_seed, first_seed + 1, ...`.
    #[serde(default = "one")]
    pub first_seed: u64,
    /// `[response]`: the response options of every task.
    #[serde(default)]
    pub response: ResponseSpec,
    /// `[grid]`: axes combined as a product, key -> values.
    #[serde(default)]
    pub grid: BTreeMap<String, Vec<toml::Value>>,
    /// `[zip]`: equal-length axes taken together, then multiplied with the grid.
    #[serde(default)]
    pub zip: BTreeMap<String, Vec<toml::Value>>,
}

fn one() -> u64 {
    1
}

/// The `[response]` table: how each task responds its layer.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ResponseSpec {
    /// Overload `F0` in mean grain weights (absent: the scene's `overload.f0`).
    pub f0: Option<f64>,
    /// Probe depths `z/h` (1 = the bottom).
    pub depths: Vec<f64>,
    /// Probe length rule `l = window_over_z * z`.
    pub window_over_z: f64,
    /// Overload points about this many mean diameters apart.
    pub spacing: f64,
    /// `md` or `linear`.
    pub method: String,
}

impl Default for ResponseSpec {
    fn default() -> ResponseSpec {
        ResponseSpec {
            f0: None,
            depths: vec![0.25, 0.5, 0.75, 1.0],
            window_over_z: crate::stress::profiles::PAPER_WINDOW_OVER_Z,
            spacing: 6.0,
            method: "md".into(),
        }
    }
}

/// A refused study file: the file, the key and why, as one line.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {key}: {message}")]
pub struct StudyFileError {
    /// The study file.
    pub path: String,
    /// The dotted key at fault (`grid.contact.mu`, `zip`, `sizes`, ...).
    pub key: String,
    /// What is wrong.
    pub message: String,
}

/// The known dotted keys of a scene table, `prefix.key` for every leaf.
fn leaves(table: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in table {
        let path = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
        match v {
            toml::Value::Table(t) => leaves(t, &path, out),
            _ => out.push(path),
        }
    }
}

/// Why the dotted scene key `key` is not a key of `schema` (the serialized default scene):
/// names the keys known where it failed, or None when it is known.
pub fn unknown_scene_key(schema: &toml::Table, key: &str) -> Option<String> {
    let mut table = schema;
    let parts: Vec<&str> = key.split('.').collect();
    for (i, part) in parts.iter().enumerate() {
        let here = parts[..i].join(".");
        let place = if here.is_empty() { "at the top level".to_string() } else { format!("in [{here}]") };
        let known = || table.keys().map(String::as_str).collect::<Vec<_>>().join(", ");
        match table.get(*part) {
            None => return Some(format!("unknown scene key; known keys {place}: {}", known())),
            Some(toml::Value::Table(t)) if i + 1 < parts.len() => table = t,
            Some(toml::Value::Table(_)) => {
                return Some(format!("is a table, give one of its keys: {}", {
                    let mut v = Vec::new();
                    leaves(schema, "", &mut v);
                    v.into_iter().filter(|l| l.starts_with(&format!("{key}."))).collect::<Vec<_>>().join(", ")
                }));
            }
            Some(_) if i + 1 < parts.len() => return Some(format!("{part} is not a table")),
            Some(_) => {}
        }
    }
    None
}

impl StudyFile {
    /// Parses and checks the text of a study file (`src` names it in errors).
    pub fn parse(text: &str, src: &str) -> Result<StudyFile, StudyFileError> {
        let s: StudyFile = toml::from_str(text).map_err(|e| {
            let msg = e.message().split_whitespace().collect::<Vec<_>>().join(" ");
            // serde names an unknown field in its message: `unknown field `x`, expected ...`.
            let key = msg
                .strip_prefix("unknown field `")
                .and_then(|r| r.split('`').next())
                .map(str::to_string)
                .unwrap_or_else(|| match e.span() {
                    Some(sp) => format!("line {}", text[..sp.start.min(text.len())].matches('\n').count() + 1),
                    None => "study".into(),
                });
            StudyFileError { path: src.to_string(), key, message: msg }
        })?;
        s.check(src)?;
        Ok(s)
    }

    /// Reads, parses and checks a study file.
    pub fn read(path: &Path) -> Result<StudyFile, StudyFileError> {
        let src = path.display().to_string();
        let text = read_toml_text(path).map_err(|e| StudyFileError {
            path: src.clone(),
            key: "study".into(),
            message: format!("cannot read: {e}"),
        })?;
        StudyFile::parse(&text, &src)
    }

    /// Checks the values and their consistency, and that every axis names a known key.
    pub fn check(&self, src: &str) -> Result<(), StudyFileError> {
        let err = |key: &str, message: String| Err(StudyFileError { path: src.into(), key: key.into(), message });
        if self.version != STUDY_VERSION {
            return err("version", format!("must be {STUDY_VERSION}, got {}", self.version));
        }
        match (&self.scene, &self.preset) {
            (Some(_), Some(_)) => return err("preset", "give either scene or preset, not both".into()),
            (None, None) => {
                return err("scene", "give a base scene: scene = \"file.toml\" or preset = \"paper-100\"".into());
            }
            (None, Some(p)) => {
                if let Err(e) = Scene::preset(p) {
                    return err("preset", e.reason);
                }
            }
            _ => {}
        }
        if self.sizes.is_empty() {
            return err("sizes", "give at least one size".into());
        }
        if let Some(n) = self.sizes.iter().find(|&&n| rows_of(n).is_none()) {
            return err("sizes", format!("{n} is not 4 n_rows^2 (e.g. 100, 400, 1600)"));
        }
        if self.sizes.len() != self.realizations.len() {
            return err("realizations", format!("{} values for {} sizes", self.realizations.len(), self.sizes.len()));
        }
        if self.realizations.contains(&0) {
            return err("realizations", "each must be at least 1".into());
        }
        if self.first_seed.checked_add(self.realizations.iter().max().copied().unwrap_or(0) as u64).is_none() {
            return err("first_seed", format!("{} overflows with the realizations' seeds", self.first_seed));
        }
        if !matches!(self.response.method.as_str(), "md" | "linear") {
            return err("response.method", format!("must be \"md\" or \"linear\", got \"{}\"", self.response.method));
        }
        let schema = Scene::schema();
        let mut zip_len = None;
        for (table, axes) in [("grid", &self.grid), ("zip", &self.zip)] {
            for (key, values) in axes {
                let name = format!("{table}.{key}");
                if values.is_empty() {
                    return err(&name, "give at least one value".into());
                }
                if self.grid.contains_key(key) && self.zip.contains_key(key) {
                    return err(&name, "is in both [grid] and [zip]".into());
                }
                if SIZE_KEYS.contains(&key.as_str()) {
                    return err(&name, "the grid size is set by `sizes`".into());
                }
                if key.starts_with("response.") {
                    if !RESPONSE_KEYS.contains(&key.as_str()) {
                        return err(&name, format!("unknown response key; known: {}", RESPONSE_KEYS.join(", ")));
                    }
                } else if let Some(why) = unknown_scene_key(&schema, key) {
                    return err(&name, why);
                }
                if table == "zip" {
                    match zip_len {
                        None => zip_len = Some((key.clone(), values.len())),
                        Some((ref first, n)) if n != values.len() => {
                            return err(
                                &name,
                                format!(
                                    "{} values, but zip.{first} has {n}: zipped lists need equal lengths",
                                    values.len()
                                ),
                            );
                        }
                        _ => {}
                    }
                }
            }
        }
        Ok(())
    }

    /// The base scene: the preset's, or the scene file's (relative to the study file at
    /// `study_path`), read and validated.
    pub fn base_scene(&self, study_path: &Path) -> Result<Scene, StudyFileError> {
        let src = study_path.display().to_string();
        if let Some(p) = &self.preset {
            return Scene::preset(p).map_err(|e| StudyFileError { path: src, key: "preset".into(), message: e.reason });
        }
        let rel = self.scene.as_ref().expect("checked: scene or preset");
        let file = study_path.parent().unwrap_or(Path::new(".")).join(rel);
        let fail = |message: String| StudyFileError { path: src.clone(), key: "scene".into(), message };
        let text = read_toml_text(&file).map_err(|e| fail(format!("{}: cannot read: {e}", file.display())))?;
        Scene::from_toml(&text).map(|p| p.scene).map_err(|e| fail(format!("{}: {e}", file.display())))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BASE: &str = "version = 1\npreset = \"paper-100\"\nsizes = [100]\nrealizations = [1]\n";

    #[test]
    fn errors_name_the_key() {
        let e = StudyFile::parse(&format!("{BASE}colour = 3\n"), "s.toml").unwrap_err();
        assert_eq!(e.key, "colour", "{e}");
        let e = StudyFile::parse(&format!("{BASE}[grid]\n\"contact.mux\" = [0.1]\n"), "s.toml").unwrap_err();
        assert_eq!(e.key, "grid.contact.mux");
        assert!(e.message.contains("known keys in [contact]: gt, kn, kt, limit_damping, mu, zeta"), "{e}");
        let e =
            StudyFile::parse(&format!("{BASE}[zip]\n\"contact.mu\" = [0.1, 0.2]\n\"overload.f0\" = [1.0]\n"), "s.toml")
                .unwrap_err();
        assert_eq!(e.key, "zip.overload.f0", "{e}");
        let e = StudyFile::parse(&format!("{BASE}[grid]\n\"response.colour\" = [1]\n"), "s.toml").unwrap_err();
        assert_eq!(e.key, "grid.response.colour");
        let ok =
            StudyFile::parse(&format!("{BASE}[grid]\n\"contact.mu\" = [0.1, 0.3]\n\"response.f0\" = [2.0]\n"), "s")
                .unwrap();
        assert_eq!(ok.grid.len(), 2);
    }
}
