//! `log.csv`: the five criteria at every test of a run to equilibrium, one line per test,
//! floats printed to round-trip. Appended as the run goes; a resumed run cuts the file back
//! to its length at the checkpoint and appends, so the log equals an uninterrupted run's.

use crate::io::append_log::AppendLog;
use crate::io::table::{Column, Row, append_row, col, round_trip};
use crate::protocol::Status;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// One line of `log.csv`: the criteria at one test.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct LogLine {
    pub step: u64,
    #[serde(serialize_with = "round_trip")]
    pub time: f64,
    #[serde(serialize_with = "round_trip")]
    pub kinetic_energy_per_grain: f64,
    pub contacts_changed: u64,
    pub sliding_contacts: u64,
    #[serde(serialize_with = "round_trip")]
    pub bottom_force_rel_error: f64,
    pub min_contacts: u32,
}

impl Row for LogLine {
    const FILE: &'static str = "log.csv";
    const COLUMNS: &'static [Column] = &[
        col("step", "-", "the world's step count at this test (every equilibrium.check_interval steps)"),
        col("time", "T", "simulated time: step * dt, the sum over stretches where the time step changed"),
        col(
            "kinetic_energy_per_grain",
            "<m> g <D>",
            "criterion 5: kinetic energy (translation + rotation) per mobile grain",
        ),
        col("contacts_changed", "-", "criterion 1: contacts gained plus lost since the previous test"),
        col("sliding_contacts", "-", "criterion 2: contacts at the Coulomb limit"),
        col(
            "bottom_force_rel_error",
            "1",
            "criterion 3: norm(F_bottom - (0, weight + loads)) / (weight + loads), F_bottom the force vector on the bottom grains",
        ),
        col("min_contacts", "-", "criterion 4: least contacts of a mobile grain"),
    ];
}

/// One line of `energy.csv` (`granresp run`): the energies every `--energy-every` steps.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)] // the columns are documented in `Row::COLUMNS`
pub struct EnergyLine {
    pub step: u64,
    #[serde(serialize_with = "round_trip")]
    pub time: f64,
    #[serde(serialize_with = "round_trip")]
    pub kinetic: f64,
    #[serde(serialize_with = "round_trip")]
    pub elastic: f64,
    #[serde(serialize_with = "round_trip")]
    pub potential: f64,
}

impl Row for EnergyLine {
    const FILE: &'static str = "energy.csv";
    const COLUMNS: &'static [Column] = &[
        col("step", "-", "the world's step count"),
        col("time", "T", "simulated time: step * dt, the sum over stretches where the time step changed"),
        col("kinetic", "F L", "kinetic energy of the mobile grains, translation + rotation"),
        col("elastic", "F L", "elastic energy of the contacts, sum of kn delta^2 / 2 + kt s^2 / 2"),
        col("potential", "F L", "gravitational energy of the mobile grains, sum of m g y"),
    ];
}

/// An open `log.csv`.
pub struct RunLog {
    log: AppendLog,
}

impl RunLog {
    /// A new log at `path` (replacing any older one).
    pub fn create(path: &Path) -> std::io::Result<RunLog> {
        Ok(RunLog { log: AppendLog::create(path, &LogLine::header())? })
    }

    /// The log at `path` cut back to `len` bytes (its length at a checkpoint), to append to;
    /// a new log when the file is missing or shorter (the lines before are then lost, and the
    /// second value is false).
    pub fn resume(path: &Path, len: u64) -> std::io::Result<(RunLog, bool)> {
        let (log, kept) = AppendLog::resume(path, len, &LogLine::header())?;
        Ok((RunLog { log }, kept))
    }

    /// Appends the line of one test.
    pub fn line(&mut self, s: &Status) -> std::io::Result<()> {
        let c = &s.criteria;
        let mut line = String::new();
        append_row(
            &mut line,
            &LogLine {
                step: s.step,
                time: s.time,
                kinetic_energy_per_grain: c.kinetic_energy_per_grain,
                contacts_changed: c.contacts_changed,
                sliding_contacts: c.sliding_contacts,
                bottom_force_rel_error: c.bottom_force_rel_error,
                min_contacts: c.min_contacts,
            },
        );
        self.log.line(line.trim_end_matches('\n'))
    }

    /// Writes the buffered lines and syncs the file (before a checkpoint records
    /// [`RunLog::len`]); returns the length.
    pub fn sync(&mut self) -> std::io::Result<u64> {
        self.log.sync()
    }

    /// Bytes written so far.
    pub fn len(&self) -> u64 {
        self.log.len()
    }

    /// True when nothing at all was written (never: the header is written first).
    pub fn is_empty(&self) -> bool {
        self.log.is_empty()
    }

    /// The file's path.
    pub fn path(&self) -> &Path {
        self.log.path()
    }
}
