//! The sweep file (TOML): which sizes, how many realizations of each, the first seed and an
//! optional base scene; its parser, its checks (errors name the key) and the paper's preset.
//! Owns the format only: running a sweep is [`crate::study::sweep`].

use crate::io::input_file::read_toml_text;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// A sweep file (TOML).
#[derive(Clone, Debug, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    /// Format version, 1.
    pub version: u32,
    /// Numbers of mobile grains; each must be `4 n_rows^2` (the paper's 1:4 grid).
    pub sizes: Vec<usize>,
    /// Realizations of each size (same length as `sizes`).
    pub realizations: Vec<usize>,
    /// Seeds `first_seed, first_seed + 1, ...` of each size.
    #[serde(default = "one")]
    pub first_seed: u64,
    /// Optional base scene file (its grid size is replaced by each size).
    #[serde(default)]
    pub scene: Option<PathBuf>,
}

fn one() -> u64 {
    1
}

/// Why a sweep file or a choice of its sizes is refused; every message names the file and key.
#[derive(Debug, thiserror::Error)]
pub enum SweepFileError {
    /// The file could not be read.
    #[error("{path}: cannot read: {source}")]
    Read {
        /// The sweep file's name.
        path: String,
        /// The underlying read error.
        source: std::io::Error,
    },
    /// The text is not valid TOML or does not match [`SweepSpec`].
    #[error("{path}: {message}")]
    Parse {
        /// The sweep file's name.
        path: String,
        /// The parser's message, on one line.
        message: String,
    },
    /// A key's value is refused by the checks.
    #[error("{path}: {key}: {message}")]
    Key {
        /// The sweep file's name.
        path: String,
        /// The refused key.
        key: &'static str,
        /// Why its value is refused.
        message: String,
    },
    /// No sweep preset has this name.
    #[error("--preset: unknown sweep preset '{0}' (known: paper)")]
    UnknownPreset(String),
    /// Sizes asked for that are not among the sweep's.
    #[error("--sizes: {only:?} are not all in the sweep's sizes {sizes:?}")]
    Sizes {
        /// The sizes asked for (numbers of mobile grains).
        only: Vec<usize>,
        /// The sweep's sizes (numbers of mobile grains).
        sizes: Vec<usize>,
    },
}

/// `n_rows` of a size `n = 4 n_rows^2`, or None when `n` is not of that form.
pub fn rows_of(n: usize) -> Option<usize> {
    let r = ((n / 4) as f64).sqrt().round() as usize;
    (r > 0 && 4 * r * r == n).then_some(r)
}

impl SweepSpec {
    /// The paper's sweep: N = 100 ... 6400 with 10, 5, 5, 4, 4 realizations.
    pub fn paper() -> SweepSpec {
        SweepSpec {
            version: 1,
            sizes: vec![100, 400, 1600, 3600, 6400],
            realizations: vec![10, 5, 5, 4, 4],
            first_seed: 1,
            scene: None,
        }
    }

    /// The sweep preset called `name` (only `paper`).
    pub fn preset(name: &str) -> Result<SweepSpec, SweepFileError> {
        match name {
            "paper" => Ok(SweepSpec::paper()),
            _ => Err(SweepFileError::UnknownPreset(name.to_string())),
        }
    }

    /// Parses and checks the text of a sweep file (`src` names it in errors).
    pub fn parse(text: &str, src: &str) -> Result<SweepSpec, SweepFileError> {
        let s: SweepSpec = toml::from_str(text)
            .map_err(|e| SweepFileError::Parse { path: src.to_string(), message: e.message().replace('\n', " ") })?;
        s.check(src)?;
        Ok(s)
    }

    /// Reads, parses and checks a sweep file.
    pub fn read(path: &Path) -> Result<SweepSpec, SweepFileError> {
        let src = path.display().to_string();
        let text = read_toml_text(path).map_err(|source| SweepFileError::Read { path: src.clone(), source })?;
        SweepSpec::parse(&text, &src)
    }

    /// Checks the keys' values and their consistency.
    pub fn check(&self, src: &str) -> Result<(), SweepFileError> {
        let key = |key, message: String| Err(SweepFileError::Key { path: src.to_string(), key, message });
        if self.version != 1 {
            return key("version", format!("must be 1, got {}", self.version));
        }
        if self.sizes.is_empty() {
            return key("sizes", "give at least one size".into());
        }
        if self.sizes.len() != self.realizations.len() {
            return key("realizations", format!("{} values for {} sizes", self.realizations.len(), self.sizes.len()));
        }
        if let Some(n) = self.sizes.iter().find(|&&n| rows_of(n).is_none()) {
            return key("sizes", format!("{n} is not 4 n_rows^2 (e.g. 100, 400, 1600)"));
        }
        if self.realizations.contains(&0) {
            return key("realizations", "each must be at least 1".into());
        }
        let most = self.realizations.iter().copied().max().unwrap_or(1) as u64;
        if self.first_seed.checked_add(most - 1).is_none() {
            return key("first_seed", format!("{} + {most} realizations overflows the 64-bit seeds", self.first_seed));
        }
        Ok(())
    }

    /// Keeps only the sizes in `only` (each must be one of the sweep's), with their realizations.
    pub fn select_sizes(&mut self, only: &[usize]) -> Result<(), SweepFileError> {
        let keep: Vec<usize> = (0..self.sizes.len()).filter(|&i| only.contains(&self.sizes[i])).collect();
        if keep.len() != only.len() {
            return Err(SweepFileError::Sizes { only: only.to_vec(), sizes: self.sizes.clone() });
        }
        self.realizations = keep.iter().map(|&i| self.realizations[i]).collect();
        self.sizes = keep.iter().map(|&i| self.sizes[i]).collect();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn errors_name_the_file_and_key() {
        let e = SweepSpec::parse("version = 1\nsizes = [100, 123]\nrealizations = [1, 1]\n", "s.toml").unwrap_err();
        assert_eq!(e.to_string(), "s.toml: sizes: 123 is not 4 n_rows^2 (e.g. 100, 400, 1600)");
        let e = SweepSpec::parse("version = 1\nsizes = [100]\nrealizations = [1, 2]\n", "s.toml").unwrap_err();
        assert_eq!(e.to_string(), "s.toml: realizations: 2 values for 1 sizes");
        let s = SweepSpec::parse("version = 1\nsizes = [100, 400]\nrealizations = [3, 2]\n", "s.toml").unwrap();
        assert_eq!(s.first_seed, 1);
    }

    #[test]
    fn selecting_sizes_keeps_their_realizations() {
        let mut s = SweepSpec::paper();
        s.select_sizes(&[400, 3600]).unwrap();
        assert_eq!((s.sizes, s.realizations), (vec![400, 3600], vec![5, 4]));
        assert!(SweepSpec::paper().select_sizes(&[123]).is_err());
    }
}
