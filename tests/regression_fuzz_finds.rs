//! Regression: what the fuzz harness (`tests/fuzz_cli.rs`) found. A command-line error of
//! clap took five lines on stderr; an input file that never ends (`/dev/zero` as a scene, a
//! sweep's `scene`, a grain table or a checkpoint) was hashed or read for ever; a checkpoint
//! (CRC recomputed) with decreasing neighbour-list offsets expanded a u32 underflow into 4e9
//! slots, and one with a negative inverse inertia ran without end. Each is now refused with
//! one line and exit status 2.

mod common;

use common::{assert_refused as refused, checkpoint_length_fields, fix_checkpoint_crc, granresp};
use std::path::Path;
use std::process::Output;

#[test]
fn command_line_errors_are_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("L");
    let o = out.to_str().unwrap();
    refused(
        &granresp(&["deposit", "--preset", "paper-100", "--seed", "-1", "--out", o]),
        &["'-1'", "granresp deposit"],
    );
    refused(&granresp(&["deposit", "--out", o, "--no-such-flag"]), &["--no-such-flag"]);
    refused(&granresp(&["respond", "--out", o]), &["--layer"]);
    assert!(!out.exists());
    // Help still prints in full, to stdout, with status 0.
    let help = granresp(&["deposit", "--help"]);
    assert!(help.status.success());
    assert!(String::from_utf8_lossy(&help.stdout).lines().count() > 5);
}

#[test]
fn inputs_that_never_end_are_refused_at_their_bound() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("O");
    let o = out.to_str().unwrap();
    refused(&granresp(&["deposit", "--scene", "/dev/zero", "--out", o]), &["/dev/zero", "longer than 1048576 bytes"]);
    refused(&granresp(&["study", "plan", "/dev/zero", "--out", o]), &["/dev/zero", "longer than"]);
    refused(&granresp(&["respond", "--layer", "/dev/zero", "--out", o]), &["/dev/zero", "not a granresp checkpoint"]);
    let grains = granresp(&["run", "--scene", "/dev/zero", "--grains", "/dev/zero", "--steps", "10", "--out", o]);
    refused(&grains, &["/dev/zero", "longer than"]);
    let sweep = dir.path().join("sweep.toml");
    std::fs::write(&sweep, "version = 1\nsizes = [4]\nrealizations = [1]\nscene = \"/dev/zero\"\nfirst_seed = 1\n")
        .unwrap();
    refused(&granresp(&["sweep", "--sweep", sweep.to_str().unwrap(), "--out", o]), &["/dev/zero", "longer than"]);
}

/// A deposited paper-100 layer's checkpoint bytes, edited by `edit` (given the offsets of
/// the length fields) with the CRC recomputed, and `respond`'s refusal of it.
fn respond_to_edited(dir: &Path, edit: impl FnOnce(&mut Vec<u8>, [usize; 7])) -> Output {
    let layer = dir.join("L");
    let o = granresp(&["deposit", "--preset", "paper-100", "--seed", "1", "--quiet", "--out", layer.to_str().unwrap()]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mut bytes = std::fs::read(layer.join("layer.ckpt")).unwrap();
    let fields = checkpoint_length_fields(&bytes, 0);
    edit(&mut bytes, fields);
    fix_checkpoint_crc(&mut bytes, 0);
    let bad = dir.join("edited.ckpt");
    std::fs::write(&bad, &bytes).unwrap();
    granresp(&["respond", "--no-figures", "--layer", bad.to_str().unwrap(), "--out", dir.join("R").to_str().unwrap()])
}

#[test]
fn decreasing_neighbour_list_offsets_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = respond_to_edited(dir.path(), |b, fields| {
        // offsets[1] = the pair count: the next row's start is then below it.
        let offsets = fields[3];
        let listed = u32::from_le_bytes(b[fields[4] - 4..fields[4]].try_into().unwrap());
        b[offsets + 12..offsets + 16].copy_from_slice(&listed.to_le_bytes());
    });
    refused(&out, &["edited.ckpt", "neighbour list does not fit the grains"]);
}

#[test]
fn a_negative_inverse_inertia_is_refused_naming_the_grain() {
    let dir = tempfile::tempdir().unwrap();
    let out = respond_to_edited(dir.path(), |b, fields| {
        let n_field = fields[1];
        let n = u64::from_le_bytes(b[n_field..n_field + 8].try_into().unwrap()) as usize;
        // Column 10 (inverse inertia), the first row holding a mobile grain.
        let column = n_field + 8 + 10 * 8 * n;
        let row = (0..n).find(|&k| b[column + 8 * k..column + 8 * k + 8] != [0; 8]).unwrap();
        let at = column + 8 * row;
        let v = -f64::from_le_bytes(b[at..at + 8].try_into().unwrap());
        b[at..at + 8].copy_from_slice(&v.to_le_bytes());
    });
    refused(&out, &["edited.ckpt", "inverse inertia -", "not those of a disk"]);
}

/// Column 12 (ext_fy) of the grain in storage row `pick(fixed rows, mobile rows)`, set to
/// `load`: a load that no deposition leaves.
fn with_load(b: &mut [u8], fields: [usize; 7], fixed: bool, load: f64) {
    let n_field = fields[1];
    let n = u64::from_le_bytes(b[n_field..n_field + 8].try_into().unwrap()) as usize;
    let inv_mass = n_field + 8 + 9 * 8 * n;
    let ext_fy = n_field + 8 + 12 * 8 * n;
    let row = (0..n).find(|&k| (b[inv_mass + 8 * k..inv_mass + 8 * k + 8] == [0; 8]) == fixed).unwrap();
    b[ext_fy + 8 * row..ext_fy + 8 * row + 8].copy_from_slice(&load.to_le_bytes());
}

#[test]
fn a_load_on_a_fixed_grain_is_refused_instead_of_a_run_to_the_step_budget() {
    // Found by the fuzz harness: -4.4e14 on a fixed grain; criterion 3 could never hold and
    // the reference ran its 2e7 steps.
    let dir = tempfile::tempdir().unwrap();
    let out = respond_to_edited(dir.path(), |b, fields| with_load(b, fields, true, -4.4e14));
    refused(&out, &["edited.ckpt", "a fixed grain carries an external load"]);
}

#[test]
fn a_layer_to_respond_that_carries_a_load_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = respond_to_edited(dir.path(), |b, fields| with_load(b, fields, false, -1.0));
    refused(&out, &["edited.ckpt", "carries an external load", "a layer to respond carries none"]);
}
