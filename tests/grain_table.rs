//! Grain tables (SPEC section 8): bit-exact round trip, extra columns, and a one-line error
//! naming the file, the line and the column or value for every refusal.

use granresp::engine::GrainRecord;
use granresp::io::grain_table::{
    GrainTableError, grain_table_string, parse_grain_table, read_grain_table, write_atomic, write_grain_table,
};

const HEADER: &str = "id,x,y,r,vx,vy,omega,fixed";

fn awkward_records() -> Vec<GrainRecord> {
    let values = [
        0.1 + 0.2,
        1.0 / 3.0,
        -0.0,
        0.0,
        f64::MIN_POSITIVE,
        5e-324,
        f64::MAX,
        -f64::MAX,
        1e21,
        1e-7,
        123_456_789.123_456_79,
        -2.5,
        std::f64::consts::PI,
    ];
    (0..40u32)
        .map(|k| {
            let v = |j: usize| values[(k as usize * 7 + j * 3) % values.len()];
            GrainRecord {
                tag: k,
                x: v(0),
                y: v(1),
                r: v(2).abs().max(1e-300) + if k % 3 == 0 { 0.5 } else { 0.0 },
                vx: v(3),
                vy: v(4),
                omega: v(5),
                fixed: k % 4 == 1,
            }
        })
        .collect()
}

fn assert_bit_equal(a: &[GrainRecord], b: &[GrainRecord]) {
    assert_eq!(a.len(), b.len());
    for (p, q) in a.iter().zip(b) {
        assert_eq!(p.tag, q.tag);
        assert_eq!(p.fixed, q.fixed);
        for (u, v) in [(p.x, q.x), (p.y, q.y), (p.r, q.r), (p.vx, q.vx), (p.vy, q.vy), (p.omega, q.omega)] {
            assert_eq!(u.to_bits(), v.to_bits(), "{u:?} vs {v:?} (grain {})", p.tag);
        }
    }
}

#[test]
fn string_round_trip_is_bit_exact() {
    let recs = awkward_records();
    let text = grain_table_string(&recs);
    assert!(text.starts_with("id,x,y,r,vx,vy,omega,fixed\n"));
    assert_eq!(text.lines().count(), recs.len() + 1);
    for line in text.lines().skip(1) {
        assert_eq!(line.split(',').count(), 8, "no extra columns on write: {line}");
        assert!(line.ends_with(",0") || line.ends_with(",1"), "{line}");
    }
    let back = parse_grain_table(&text, "mem.csv").unwrap();
    assert_bit_equal(&recs, &back);
    assert_eq!(grain_table_string(&back), text);
}

#[test]
fn file_round_trip_is_bit_exact_and_atomic() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grains.csv");
    let recs = awkward_records();
    write_grain_table(&path, &recs).unwrap();
    let back = read_grain_table(&path).unwrap();
    assert_bit_equal(&recs, &back);
    // Overwriting replaces the whole file.
    write_grain_table(&path, &recs[..3]).unwrap();
    assert_eq!(read_grain_table(&path).unwrap().len(), 3);
    let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(names, ["grains.csv"]);
}

#[test]
fn write_atomic_leaves_the_old_contents_when_the_write_fails() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("grains.csv");
    write_atomic(&path, b"old").unwrap();
    // A folder in the way of the target makes the final rename fail: what is there stays,
    // and the temporary is removed.
    let blocked = dir.path().join("blocked.csv");
    std::fs::create_dir(&blocked).unwrap();
    std::fs::write(blocked.join("inside"), b"kept").unwrap();
    assert!(write_atomic(&blocked, b"new").is_err());
    assert_eq!(std::fs::read(blocked.join("inside")).unwrap(), b"kept");
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    let mut names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    names.sort();
    assert_eq!(names, ["blocked.csv", "grains.csv"], "temporary left behind");
}

#[test]
fn records_come_back_sorted_by_id_with_tag_id() {
    let text = format!("{HEADER}\n2,2.0,0,0.5,0,0,0,0\n0,0.0,0,0.5,0,0,0,1\n1,1.0,0,0.5,0,0,0,0\n");
    let recs = parse_grain_table(&text, "t.csv").unwrap();
    let tags: Vec<u32> = recs.iter().map(|r| r.tag).collect();
    assert_eq!(tags, [0, 1, 2]);
    for r in &recs {
        assert_eq!(r.x, r.tag as f64);
    }
    assert!(recs[0].fixed && !recs[1].fixed);
}

#[test]
fn extra_columns_are_accepted_and_ignored() {
    let text = "id,x,y,r,vx,vy,omega,fixed,label,z_depth\n\
                0,1.5,2.5,0.4,0.1,0.2,0.3,0,\"a, quoted \"\"label\"\"\",3.0\n\
                1,2.5,2.5,0.4,0,0,0,1,plain,not-a-number\n";
    let recs = parse_grain_table(text, "extra.csv").unwrap();
    assert_eq!(recs.len(), 2);
    assert_eq!((recs[0].x, recs[0].y, recs[0].r), (1.5, 2.5, 0.4));
    assert_eq!((recs[0].vx, recs[0].vy, recs[0].omega), (0.1, 0.2, 0.3));
    assert!(recs[1].fixed);
    // Written back without the extra columns.
    assert!(grain_table_string(&recs).starts_with("id,x,y,r,vx,vy,omega,fixed\n0,"));
}

#[test]
fn crlf_bom_blank_lines_and_spaces_are_tolerated() {
    let text =
        "\u{feff}id, x, y, r, vx, vy, omega, fixed\r\n\r\n0, 1.0, 2.0, 0.5, 0, 0, 0, 0\r\n\n1,3,2,0.5,-1e-3,+2,0,1\r\n";
    let recs = parse_grain_table(text, "win.csv").unwrap();
    assert_eq!(recs.len(), 2);
    assert_eq!(recs[1].vx, -1e-3);
    assert_eq!(recs[1].vy, 2.0);
}

/// The refusal of `text`, checked to be one line naming the file and (when given) the line,
/// and containing every fragment.
fn refusal(text: &str, line: Option<usize>, fragments: &[&str]) -> GrainTableError {
    let err = parse_grain_table(text, "bad/grains.csv").expect_err("accepted a bad table");
    let msg = err.to_string();
    assert!(!msg.contains('\n') && !msg.contains('\r'), "not one line: {msg:?}");
    assert!(msg.starts_with("bad/grains.csv: "), "file not named first: {msg}");
    if let Some(line) = line {
        assert!(msg.contains(&format!("line {line}:")), "line {line} not named: {msg}");
    }
    for f in fragments {
        assert!(msg.contains(f), "{f:?} missing from: {msg}");
    }
    err
}

fn table(rows: &[&str]) -> String {
    let mut t = format!("{HEADER}\n");
    for r in rows {
        t.push_str(r);
        t.push('\n');
    }
    t
}

const OK0: &str = "0,1.0,2.0,0.5,0,0,0,0";
const OK1: &str = "1,2.0,2.0,0.5,0,0,0,0";

#[test]
fn empty_tables_are_refused() {
    refusal("", None, &["empty"]);
    refusal("\n\n  \n", None, &["empty"]);
    refusal(&format!("{HEADER}\n"), Some(1), &["no grains"]);
}

#[test]
fn missing_or_wrong_header_is_refused_naming_the_column() {
    // No header: the first grain line is taken for one.
    let e = refusal(&format!("{OK0}\n{OK1}\n"), Some(1), &["column 1", "`0`", "`id`"]);
    assert!(matches!(e, GrainTableError::Header { column: 1, .. }));
    refusal("id,x,z,r,vx,vy,omega,fixed\n0,1,2,0.5,0,0,0,0\n", Some(1), &["column 3", "`z`", "`y`"]);
    refusal("id,x,y,r,vx,vy,omega\n0,1,2,0.5,0,0,0\n", Some(1), &["column 8", "missing", "`fixed`"]);
    refusal("ID,x,y,r,vx,vy,omega,fixed\n", Some(1), &["column 1", "`ID`"]);
    refusal("x,y,id,r,vx,vy,omega,fixed\n", Some(1), &["column 1", "`x`", "`id`"]);
    // The header line is counted after leading blank lines.
    refusal("\n\nid;x;y;r;vx;vy;omega;fixed\n", Some(3), &["column 1"]);
}

#[test]
fn wrong_number_of_fields_is_refused() {
    refusal(&table(&[OK0, "1,2.0,2.0,0.5,0,0,0"]), Some(3), &["7 fields", "expected 8"]);
    refusal(&table(&[OK0, "1,2.0,2.0,0.5,0,0,0,0,9"]), Some(3), &["9 fields", "expected 8"]);
    let extra = "id,x,y,r,vx,vy,omega,fixed,note\n0,1,2,0.5,0,0,0,0,a\n1,1,2,0.5,0,0,0,0\n";
    refusal(extra, Some(3), &["8 fields", "expected 9"]);
}

#[test]
fn non_numbers_are_refused_naming_column_and_value() {
    let cases = [
        ("0,abc,2.0,0.5,0,0,0,0", "`x`", "`abc`"),
        ("0,1.0,,0.5,0,0,0,0", "`y`", "``"),
        ("0,1.0,2.0,0.5,1.0.0,0,0,0", "`vx`", "`1.0.0`"),
        ("0,1.0,2.0,0.5,0,0x10,0,0", "`vy`", "`0x10`"),
        ("0,1.0,2.0,0.5,0,0,1,5,0", "", ""),
        ("0,1.0,2.0,0.5,0,0,w,0", "`omega`", "`w`"),
        ("0,1.0,2.0,big,0,0,0,0", "`r`", "`big`"),
        ("a,1.0,2.0,0.5,0,0,0,0", "`id`", "`a`"),
        ("-1,1.0,2.0,0.5,0,0,0,0", "`id`", "`-1`"),
        ("0.0,1.0,2.0,0.5,0,0,0,0", "`id`", "`0.0`"),
        ("99999999999,1.0,2.0,0.5,0,0,0,0", "`id`", "`99999999999`"),
    ];
    for (row, column, value) in cases {
        if column.is_empty() {
            refusal(&table(&[row]), Some(2), &["fields"]);
            continue;
        }
        let e = refusal(&table(&[row]), Some(2), &[column, value]);
        assert!(matches!(e, GrainTableError::Value { line: 2, .. }), "{e}");
    }
    refusal(&table(&[OK0, "1,2.0,2.0,0.5,0,0,0,yes"]), Some(3), &["`fixed`", "`yes`", "0 or 1"]);
}

#[test]
fn nan_and_infinite_values_are_refused() {
    for v in ["NaN", "nan", "inf", "-inf", "infinity", "+Infinity", "1e999"] {
        let row = format!("0,1.0,{v},0.5,0,0,0,0");
        refusal(&table(&[&row]), Some(2), &["`y`", &format!("`{v}`"), "not finite"]);
        let row = format!("0,1.0,2.0,0.5,0,0,{v},0");
        refusal(&table(&[&row]), Some(2), &["`omega`", "not finite"]);
    }
}

#[test]
fn non_positive_radius_is_refused() {
    for v in ["0", "0.0", "-0.0", "-0.5"] {
        let row = format!("1,2.0,2.0,{v},0,0,0,0");
        refusal(&table(&[OK0, &row]), Some(3), &["`r`", &format!("`{v}`"), "> 0"]);
    }
}

#[test]
fn fixed_other_than_0_or_1_is_refused() {
    for v in ["2", "-1", "true", "0.0", "1.0", ""] {
        let row = format!("1,2.0,2.0,0.5,0,0,0,{v}");
        refusal(&table(&[OK0, &row]), Some(3), &["`fixed`", &format!("`{v}`"), "0 or 1"]);
    }
}

#[test]
fn ids_must_be_exactly_0_to_n_minus_1() {
    // Duplicate.
    let e = refusal(&table(&[OK0, OK1, "1,3.0,2.0,0.5,0,0,0,0"]), Some(4), &["`id`", "duplicate id 1", "line 3"]);
    assert!(matches!(e, GrainTableError::Ids { line: 4, .. }));
    // Gap: 0, 2 (1 missing).
    refusal(&table(&[OK0, "2,3.0,2.0,0.5,0,0,0,0"]), Some(3), &["`id`", "id 2", "0..1", "id 1 is missing"]);
    // Not starting at 0.
    refusal(&table(&["1,1.0,2.0,0.5,0,0,0,0", "2,3.0,2.0,0.5,0,0,0,0"]), Some(3), &["id 2", "id 0 is missing"]);
    refusal(&table(&["7,1.0,2.0,0.5,0,0,0,0"]), Some(2), &["id 7", "id 0 is missing"]);
}

#[test]
fn line_numbers_count_physical_lines() {
    let text = format!("{HEADER}\n{OK0}\n\n\n1,2.0,oops,0.5,0,0,0,0\n");
    refusal(&text, Some(5), &["`y`", "`oops`"]);
}

#[test]
fn long_or_odd_values_stay_on_one_line() {
    let long = "9".repeat(500) + "x";
    let row = format!("0,{long},2.0,0.5,0,0,0,0");
    let e = refusal(&table(&[&row]), Some(2), &["`x`", "..."]);
    assert!(e.to_string().len() < 300, "{e}");
    let row = "0,1\u{7}\u{1b}[2J,2.0,0.5,0,0,0,0";
    refusal(&table(&[row]), Some(2), &["`x`"]);
    // A lone carriage return inside a line.
    let row = "0,1\r5,2.0,0.5,0,0,0,0";
    refusal(&table(&[row]), Some(2), &["`x`"]);
}

#[test]
fn read_errors_name_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.csv");
    let e = read_grain_table(&missing).unwrap_err();
    let msg = e.to_string();
    assert!(msg.contains("nope.csv") && !msg.contains('\n'), "{msg}");
    assert!(matches!(e, GrainTableError::Read { .. }));

    let bin = dir.path().join("bin.csv");
    std::fs::write(&bin, b"id,x,y,r,vx,vy,omega,fixed\n0,1,2,\xff,0,0,0,0\n").unwrap();
    let msg = read_grain_table(&bin).unwrap_err().to_string();
    assert!(msg.contains("bin.csv") && msg.contains("line 2") && msg.contains("UTF-8"), "{msg}");

    let bad = dir.path().join("bad.csv");
    std::fs::write(&bad, table(&[OK0, "1,2.0,2.0,-1,0,0,0,0"])).unwrap();
    let msg = read_grain_table(&bad).unwrap_err().to_string();
    assert!(msg.starts_with(&bad.display().to_string()) && msg.contains("line 3") && msg.contains("`r`"), "{msg}");
}

#[test]
fn error_is_usable_with_anyhow() {
    fn takes(_: &(dyn std::error::Error + Send + Sync + 'static)) {}
    let e = parse_grain_table("", "x.csv").unwrap_err();
    takes(&e);
    let a: anyhow::Error = e.into();
    assert!(a.to_string().starts_with("x.csv: "));
}
