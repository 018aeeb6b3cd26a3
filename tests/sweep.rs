//! `granresp sweep`: deposits, responds and averages per size; independent realizations and
//! points run in parallel, with results identical to one thread; figures are written.

use std::path::Path;
use std::process::Command;

fn sweep(dir: &Path, threads: &str, figures: bool) {
    let spec = dir.join("sweep.toml");
    std::fs::write(&spec, "version = 1\nsizes = [100, 196]\nrealizations = [2, 1]\nfirst_seed = 5\n").unwrap();
    let out = dir.join(format!("S{threads}"));
    let mut args = vec![
        "sweep",
        "--sweep",
        spec.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        threads,
        "--quiet",
    ];
    if !figures {
        args.push("--no-figures");
    }
    let o = Command::new(env!("CARGO_BIN_EXE_granresp")).args(&args).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

/// PNG signature and IHDR size.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "{} is not a PNG", path.display());
    let be = |o: usize| u32::from_be_bytes(b[o..o + 4].try_into().unwrap());
    (be(16), be(20))
}

#[test]
fn sweep_is_identical_on_one_and_two_threads_and_writes_the_collapse() {
    let dir = tempfile::tempdir().unwrap();
    sweep(dir.path(), "1", false);
    sweep(dir.path(), "2", true);
    for n in ["N100", "N196"] {
        for f in ["ensemble.csv", "points.csv"] {
            let a = std::fs::read(dir.path().join("S1").join(n).join(f)).unwrap();
            let b = std::fs::read(dir.path().join("S2").join(n).join(f)).unwrap();
            assert!(a == b, "{n}/{f} differs between 1 and 2 threads");
        }
    }
    let s2 = dir.path().join("S2");
    for stem in
        ["collapse_bottom", "collapse_bulk", "N100/response_sigma_zz", "N100/force_network", "N100/response_network"]
    {
        let png = s2.join(format!("{stem}.png"));
        let svg = std::fs::read_to_string(s2.join(format!("{stem}.svg"))).unwrap();
        let (w, h) = png_size(&png);
        assert!(svg.contains(&format!("width=\"{w}\"")) && svg.contains(&format!("height=\"{h}\"")), "{stem}");
    }
    assert_eq!(png_size(&s2.join("collapse_bottom.png")), granresp::io::figures::PROFILE_SIZE_PX);
    let csv = std::fs::read_to_string(s2.join("sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3, "{csv}");
    // A second run reuses the deposited layers (and refuses none of them).
    sweep(dir.path(), "2", false);
}
