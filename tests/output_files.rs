//! The CSV files explain themselves (issue 14, item 3): every file a real run writes is read
//! back by its own row type (`granresp::io::table`), the README's "Output files" section has
//! the column table of every row type, and `summary.json` has a `units` block that explains
//! every unit symbol of those tables.

mod common;

use common::granresp;
use granresp::io::contact_table::ContactLine;
use granresp::io::ensemble_table::EnsembleLine;
use granresp::io::grain_table::GrainLine;
use granresp::io::points_table::PointLine;
use granresp::io::run_log::{EnergyLine, LogLine};
use granresp::io::study_tables::{ConvergenceLine, ElasticLine, ResultLine, SweepLine};
use granresp::io::table::{Column, Row, from_csv};
use std::path::Path;

/// Reads `path` with the row type `R`; at least one row.
fn read<R: Row>(path: &Path) -> Vec<R> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let rows = from_csv::<R>(&text, &path.display().to_string()).unwrap_or_else(|e| panic!("{e}"));
    assert!(!rows.is_empty(), "{}: no rows", path.display());
    assert_eq!(text.lines().next().unwrap(), R::header(), "{}", path.display());
    rows
}

fn ok(out: std::process::Output) {
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

/// Every unit symbol used by the tables' columns.
fn all_columns() -> Vec<(&'static str, &'static [Column])> {
    vec![
        (GrainLine::FILE, GrainLine::COLUMNS),
        (ContactLine::FILE, ContactLine::COLUMNS),
        (LogLine::FILE, LogLine::COLUMNS),
        (EnergyLine::FILE, EnergyLine::COLUMNS),
        (PointLine::FILE, PointLine::COLUMNS),
        (EnsembleLine::FILE, EnsembleLine::COLUMNS),
        (SweepLine::FILE, SweepLine::COLUMNS),
        (ResultLine::FILE, ResultLine::COLUMNS),
        (ConvergenceLine::FILE, ConvergenceLine::COLUMNS),
        (ElasticLine::FILE, ElasticLine::COLUMNS),
    ]
}

#[test]
fn the_files_of_real_runs_read_back_with_their_row_types_and_summary_json_has_the_units() {
    let dir = tempfile::tempdir().unwrap();
    let (l, r, x, e) = (dir.path().join("L"), dir.path().join("R"), dir.path().join("X"), dir.path().join("E"));
    let s = |p: &Path| p.to_str().unwrap().to_string();
    ok(granresp(&["deposit", "--preset", "paper-100", "--seed", "1", "--quiet", "--out", &s(&l)]));
    let grains = read::<GrainLine>(&l.join("grains.csv"));
    assert_eq!(grains.iter().filter(|g| !g.fixed).count(), 100);
    let contacts = read::<ContactLine>(&l.join("contacts.csv"));
    assert!(contacts.iter().all(|c| c.i != c.j && c.f_n >= 0.0 && (c.nx.hypot(c.ny) - 1.0).abs() < 1e-12));
    let log = read::<LogLine>(&l.join("log.csv"));
    assert!(log.windows(2).all(|w| w[0].step < w[1].step));

    ok(granresp(&["respond", "--layer", &s(&l.join("layer.ckpt")), "--no-figures", "--quiet", "--out", &s(&r)]));
    let points = read::<PointLine>(&r.join("points.csv"));
    assert!(points.iter().all(|p| p.delta_sigma_zz == p.sigma_zz_loaded - p.sigma_zz_unloaded));
    let ensemble = read::<EnsembleLine>(&r.join("ensemble.csv"));
    assert!(ensemble.iter().any(|e| e.component.name() == "cg_sigma_zz"));
    read::<LogLine>(&r.join("logs").join("point-0.log.csv"));

    // A plain run of the deposited grains.
    let scene = String::from_utf8(granresp(&["scene", "--preset", "paper-100"]).stdout).unwrap();
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(l.join("summary.json")).unwrap()).unwrap();
    let width = summary["width"].as_f64().unwrap();
    let scene: String = scene
        .lines()
        .map(|line| if line.starts_with("width") { format!("width = {width:?}") } else { line.to_string() })
        .collect::<Vec<_>>()
        .join("\n");
    std::fs::write(dir.path().join("s.toml"), scene).unwrap();
    let s_toml = s(&dir.path().join("s.toml"));
    ok(granresp(&[
        "run",
        "--scene",
        &s_toml,
        "--grains",
        &s(&l.join("grains.csv")),
        "--steps",
        "200",
        "--out",
        &s(&x),
    ]));
    assert_eq!(read::<GrainLine>(&x.join("final.csv")).len(), grains.len());
    assert_eq!(read::<EnergyLine>(&x.join("energy.csv")).len(), 3, "energy at steps 0, 100, 200");

    ok(granresp(&["elastic", "--out", &s(&e)]));
    read::<ElasticLine>(&e.join("elastic.csv"));

    // summary.json: a units block that explains every unit symbol of every table.
    for file in [l.join("summary.json"), r.join("summary.json"), x.join("summary.json")] {
        let v: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&file).unwrap()).unwrap();
        let units = v["units"].as_object().unwrap_or_else(|| panic!("{}: no units block", file.display()));
        for (table, columns) in all_columns() {
            for c in columns {
                assert!(
                    units.contains_key(c.unit),
                    "{}: unit '{}' of {table} {} unexplained",
                    file.display(),
                    c.unit,
                    c.name
                );
            }
        }
        assert!(units["L"].as_str().unwrap().contains("<D> = 1 L"), "{units:?}");
    }
}

#[test]
fn the_readme_lists_every_column_of_every_table() {
    let readme = std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/README.md")).unwrap();
    let section = readme.split("## Output files").nth(1).expect("README has an 'Output files' section");
    let section = section.split("\n## ").next().unwrap();
    let tables = [
        GrainLine::markdown(),
        ContactLine::markdown(),
        LogLine::markdown(),
        EnergyLine::markdown(),
        PointLine::markdown(),
        EnsembleLine::markdown(),
        SweepLine::markdown(),
        ResultLine::markdown(),
        ConvergenceLine::markdown(),
        ElasticLine::markdown(),
    ];
    let files = all_columns();
    for (file, columns) in &files {
        for c in columns.iter() {
            assert!(
                !c.meaning.contains('|') && !c.unit.contains('|'),
                "{file} {}: a '|' breaks the markdown table",
                c.name
            );
        }
    }
    for (table, (file, _)) in tables.iter().zip(files) {
        assert!(
            section.contains(table.as_str()),
            "README, Output files: the table of {file} is not (or no longer):\n{table}"
        );
        assert!(section.contains(&format!("`{file}`")), "README, Output files: {file} is not named");
    }
}
