//! Figures: both files written, of the stated size, with the title; bad input gives Err.

use std::path::{Path, PathBuf};

use granresp::io::figures::{
    Curve, FigureError, NETWORK_MIN_HEIGHT_PX, NETWORK_WIDTH_PX, PROFILE_SIZE_PX, Segment, force_network, network_size,
    profiles, response_network,
};

const COLS: usize = 6;
const ROWS: usize = 5;
const WIDTH: f64 = COLS as f64;

/// A hexagonal crystal of 30 touching grains (diameter 1) in a periodic box of width 6.
fn crystal() -> Vec<(f64, f64, f64)> {
    let dy = 3f64.sqrt() / 2.0;
    let mut g = Vec::new();
    for row in 0..ROWS {
        for col in 0..COLS {
            let x = col as f64 + if row % 2 == 1 { 0.5 } else { 0.0 } + 0.25;
            g.push((x, 0.5 + row as f64 * dy, 0.5));
        }
    }
    g
}

/// Contacts between touching grains (minimum image in x), unwrapped across the boundary;
/// `value(i, j, xm, ym)` gives each segment's value.
fn contacts(g: &[(f64, f64, f64)], value: impl Fn(f64, f64) -> f64) -> Vec<Segment> {
    let mut s = Vec::new();
    for i in 0..g.len() {
        for j in i + 1..g.len() {
            let mut dx = g[j].0 - g[i].0;
            dx -= WIDTH * (dx / WIDTH).round();
            let dy = g[j].1 - g[i].1;
            if (dx * dx + dy * dy).sqrt() < 1.0 + 1e-9 {
                let (x1, y1) = (g[i].0 + dx, g[j].1);
                s.push(Segment {
                    x0: g[i].0,
                    y0: g[i].1,
                    x1,
                    y1,
                    value: value(0.5 * (g[i].0 + x1), 0.5 * (g[i].1 + y1)),
                });
            }
        }
    }
    s
}

/// A deterministic pseudo-random number in [0, 1) from a position.
fn hash01(x: f64, y: f64) -> f64 {
    let mut h = (x.to_bits() ^ y.to_bits().rotate_left(29)).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    h ^= h >> 31;
    h = h.wrapping_mul(0xBF58_476D_1CE4_E5B9);
    h ^= h >> 29;
    (h >> 11) as f64 / (1u64 << 53) as f64
}

fn gaussian_curves() -> Vec<Curve> {
    let x: Vec<f64> = (0..41).map(|k| -2.0 + 0.1 * k as f64).collect();
    let make = |label: &str, w: f64, a: f64| {
        let y: Vec<f64> = x.iter().map(|x| a * (-x * x / (2.0 * w * w)).exp()).collect();
        let err = y.iter().map(|y| 0.04 + 0.1 * y).collect();
        Curve { label: label.to_string(), x: x.clone(), y, err: Some(err) }
    };
    vec![make("N = 400", 0.4, 1.0), make("N = 1600", 0.6, 0.7)]
}

/// Width and height from a PNG's signature and IHDR chunk.
fn png_size(path: &Path) -> (u32, u32) {
    let b = std::fs::read(path).unwrap();
    assert!(b.len() > 24, "{} too short", path.display());
    assert_eq!(&b[..8], b"\x89PNG\r\n\x1a\n", "PNG signature of {}", path.display());
    assert_eq!(&b[12..16], b"IHDR");
    let w = u32::from_be_bytes(b[16..20].try_into().unwrap());
    let h = u32::from_be_bytes(b[20..24].try_into().unwrap());
    (w, h)
}

/// Check an SVG's root element, stated size and title text.
fn check_svg(path: &Path, size: (u32, u32), title: &str) {
    let s = std::fs::read_to_string(path).unwrap();
    let body = s.trim_start();
    let body = if body.starts_with("<?xml") { body[body.find("?>").unwrap() + 2..].trim_start() } else { body };
    assert!(body.starts_with("<svg"), "{} does not start with <svg", path.display());
    assert!(s.contains(&format!("width=\"{}\"", size.0)), "SVG width");
    assert!(s.contains(&format!("height=\"{}\"", size.1)), "SVG height");
    assert!(s.contains(title), "SVG lacks the title {title:?}");
}

fn check_pair(paths: &[PathBuf; 2], stem: &Path, size: (u32, u32), title: &str) {
    assert_eq!(paths[0], PathBuf::from(format!("{}.svg", stem.display())));
    assert_eq!(paths[1], PathBuf::from(format!("{}.png", stem.display())));
    for p in paths {
        assert!(p.is_file(), "{} missing", p.display());
    }
    check_svg(&paths[0], size, title);
    assert_eq!(png_size(&paths[1]), size, "PNG size of {}", paths[1].display());
    // No temporaries left behind.
    for e in std::fs::read_dir(stem.parent().unwrap()).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().into_owned();
        assert!(!name.contains(".tmp"), "{name} left behind");
    }
}

fn keep(dir: &Path) {
    // Set GRANRESP_KEEP_FIGURES=DIR to copy the figures there for a look.
    if let Ok(dst) = std::env::var("GRANRESP_KEEP_FIGURES") {
        std::fs::create_dir_all(&dst).unwrap();
        for e in std::fs::read_dir(dir).unwrap() {
            let p = e.unwrap().path();
            std::fs::copy(&p, Path::new(&dst).join(p.file_name().unwrap())).unwrap();
        }
    }
}

#[test]
fn force_network_writes_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let g = crystal();
    assert_eq!(g.len(), 30);
    let top = g.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    // Load growing with depth times a broad (exponential-like) spread, as in a real packing.
    let segs = contacts(&g, |x, y| (top + 1.0 - y) * -(0.05 + 0.9 * hash01(x, y)).ln());
    assert!(segs.iter().any(|s| s.x1 < 0.0 || s.x1 > WIDTH), "a segment crosses the boundary");
    let stem = dir.path().join("force");
    let title = "Force chains, hexagonal crystal";
    let paths = force_network(&stem, title, WIDTH, &g, &segs).unwrap();
    let size = network_size(WIDTH, &g, None).unwrap();
    assert_eq!(size.0, NETWORK_WIDTH_PX);
    assert!(size.1 >= NETWORK_MIN_HEIGHT_PX);
    check_pair(&paths, &stem, size, title);
    keep(dir.path());
}

#[test]
fn response_network_writes_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let g = crystal();
    let top = g.iter().map(|p| p.1).fold(f64::MIN, f64::max);
    let segs = contacts(&g, |x, y| {
        let depth = top + 0.5 - y;
        let cone = (-(x - 3.25).powi(2) / (0.3 + 0.5 * depth)).exp() / (1.0 + depth);
        cone * if hash01(x, y) < 0.3 { -0.7 } else { 1.0 } - 0.05 * hash01(y, x)
    });
    assert!(segs.iter().any(|s| s.value > 0.0) && segs.iter().any(|s| s.value < 0.0));
    let stem = dir.path().join("response.n30");
    let title = "Response to a point overload";
    let mark = Some((3.25, top));
    let paths = response_network(&stem, title, WIDTH, &g, &segs, mark).unwrap();
    let size = network_size(WIDTH, &g, mark).unwrap();
    check_pair(&paths, &stem, size, title);
    // The mark makes room for the arrow: taller than without.
    assert!(size.1 > network_size(WIDTH, &g, None).unwrap().1);
    keep(dir.path());
}

#[test]
fn wide_flat_layer_gets_minimum_height() {
    let dir = tempfile::tempdir().unwrap();
    let g: Vec<_> = (0..40).map(|i| (i as f64 + 0.5, 0.5, 0.5)).collect();
    let segs = contacts(&g, |_, _| 1.0);
    let stem = dir.path().join("flat");
    let paths = force_network(&stem, "flat", 40.0, &g, &segs).unwrap();
    check_pair(&paths, &stem, (NETWORK_WIDTH_PX, NETWORK_MIN_HEIGHT_PX), "flat");
}

#[test]
fn profiles_write_svg_and_png() {
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("profiles");
    let title = "Bottom response profiles";
    let paths = profiles(&stem, title, "x / h", "h Δσ_zz / F0", &gaussian_curves()).unwrap();
    check_pair(&paths, &stem, PROFILE_SIZE_PX, title);
    keep(dir.path());
}

#[test]
fn degenerate_profiles_still_draw() {
    let dir = tempfile::tempdir().unwrap();
    // All y equal, one point, no band, no label: ranges are widened, no panic.
    let flat = Curve { label: String::new(), x: vec![1.0, 2.0, 3.0], y: vec![0.0; 3], err: None };
    let single = Curve { label: "one point".into(), x: vec![5.0], y: vec![5.0], err: Some(vec![0.0]) };
    let stem = dir.path().join("flat");
    profiles(&stem, "flat", "x", "y", std::slice::from_ref(&flat)).unwrap();
    let stem = dir.path().join("single");
    let paths = profiles(&stem, "single", "x", "y", &[single]).unwrap();
    check_pair(&paths, &stem, PROFILE_SIZE_PX, "single");
}

fn no_files_in(dir: &Path) {
    let left: Vec<_> = std::fs::read_dir(dir).unwrap().collect();
    assert!(left.is_empty(), "files left after an error: {left:?}");
}

#[test]
fn bad_profile_input_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("bad");
    let e = profiles(&stem, "t", "x", "y", &[]).unwrap_err();
    assert!(matches!(e, FigureError::Empty { .. }), "{e}");
    assert!(e.to_string().contains("bad.svg"), "{e}");
    assert!(!e.to_string().contains('\n'));

    let mut c = gaussian_curves();
    c[1].y[7] = f64::NAN;
    let e = profiles(&stem, "t", "x", "y", &c).unwrap_err();
    assert!(matches!(e, FigureError::NonFinite { .. }), "{e}");

    let mut c = gaussian_curves();
    c[0].x[0] = f64::INFINITY;
    assert!(profiles(&stem, "t", "x", "y", &c).is_err());

    let mut c = gaussian_curves();
    c[0].err.as_mut().unwrap()[3] = f64::NAN;
    assert!(profiles(&stem, "t", "x", "y", &c).is_err());

    let mut c = gaussian_curves();
    c[0].y.pop();
    assert!(matches!(profiles(&stem, "t", "x", "y", &c), Err(FigureError::Invalid { .. })));

    let c = vec![Curve { label: "empty".into(), x: vec![], y: vec![], err: None }];
    assert!(matches!(profiles(&stem, "t", "x", "y", &c), Err(FigureError::Empty { .. })));

    let c = vec![Curve { label: "huge".into(), x: vec![-f64::MAX, f64::MAX], y: vec![0.0, 1.0], err: None }];
    assert!(profiles(&stem, "t", "x", "y", &c).is_err());
    no_files_in(dir.path());
}

#[test]
fn bad_network_input_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("bad");
    let g = crystal();
    let segs = contacts(&g, |_, _| 1.0);

    assert!(matches!(force_network(&stem, "t", WIDTH, &[], &segs), Err(FigureError::Empty { .. })));
    let mut bad = segs.clone();
    bad[2].value = f64::NAN;
    assert!(matches!(force_network(&stem, "t", WIDTH, &g, &bad), Err(FigureError::NonFinite { .. })));
    let mut bad = segs.clone();
    bad[0].x1 = f64::NEG_INFINITY;
    assert!(response_network(&stem, "t", WIDTH, &g, &bad, None).is_err());
    let mut bg = g.clone();
    bg[4].1 = f64::NAN;
    assert!(force_network(&stem, "t", WIDTH, &bg, &segs).is_err());
    let mut bg = g.clone();
    bg[4].2 = 0.0;
    assert!(matches!(force_network(&stem, "t", WIDTH, &bg, &segs), Err(FigureError::Invalid { .. })));
    assert!(force_network(&stem, "t", f64::NAN, &g, &segs).is_err());
    assert!(force_network(&stem, "t", 0.0, &g, &segs).is_err());
    assert!(response_network(&stem, "t", WIDTH, &g, &segs, Some((f64::NAN, 1.0))).is_err());
    assert!(network_size(f64::NAN, &g, None).is_none());
    no_files_in(dir.path());

    // Zero values and no segments are fine: the grains alone.
    let zero = contacts(&g, |_, _| 0.0);
    response_network(&stem, "zero", WIDTH, &g, &zero, None).unwrap();
    force_network(&stem, "none", WIDTH, &g, &[]).unwrap();
}

#[test]
fn unwritable_directory_is_an_error() {
    let dir = tempfile::tempdir().unwrap();
    let stem = dir.path().join("no/such/dir/fig");
    let e = profiles(&stem, "t", "x", "y", &gaussian_curves()).unwrap_err();
    // The temporary beside the figure cannot be created: an I/O error naming the file.
    assert!(matches!(e, FigureError::Io { .. }), "{e}");
    assert!(e.to_string().contains("no/such/dir/fig.svg"), "{e}");
    assert!(!e.to_string().contains('\n'));
}

/// Plot text comes from the font embedded in the binary (DejaVu Sans through plotters'
/// `ab_glyph`): the binary links no font library and needs none at run time. Skipped only
/// where `ldd` is missing.
#[test]
fn the_binary_links_no_font_library() {
    let bin = env!("CARGO_BIN_EXE_granresp");
    let Ok(out) = std::process::Command::new("ldd").arg(bin).output() else {
        eprintln!("skipped: no ldd on this machine");
        return;
    };
    let libs = String::from_utf8_lossy(&out.stdout).to_lowercase();
    let err = String::from_utf8_lossy(&out.stderr).to_lowercase();
    // A static binary ("not a dynamic executable") links nothing at all.
    assert!(out.status.success() || err.contains("not a dynamic"), "ldd failed: {err}");
    for lib in ["fontconfig", "freetype"] {
        assert!(!libs.contains(lib), "the binary links {lib}:\n{libs}");
    }
}

/// A response network is keyed (`|Δf_n|` in `<m> g`) and labelled in mean diameters from the
/// loaded grain; a force network keys `f_n`.
#[test]
fn networks_have_a_force_key_and_axes_in_mean_diameters() {
    let dir = tempfile::tempdir().unwrap();
    let g = crystal();
    let segs = contacts(&g, |x, _| x - 3.0);
    let stem = dir.path().join("resp");
    let paths = response_network(&stem, "keyed", WIDTH, &g, &segs, Some((5.0, 4.0))).unwrap();
    let svg = std::fs::read_to_string(&paths[0]).unwrap();
    for text in ["|Δf_n|:", "&lt;m&gt; g", "x − x_load / &lt;D&gt;", "y / &lt;D&gt;"] {
        assert!(svg.contains(text), "the response network lacks {text:?}");
    }
    let stem = dir.path().join("force");
    let paths = force_network(&stem, "keyed", WIDTH, &g, &contacts(&g, |_, _| 2.0)).unwrap();
    let svg = std::fs::read_to_string(&paths[0]).unwrap();
    for text in ["f_n:", "0.200 &lt;m&gt; g", "x / &lt;D&gt;"] {
        assert!(svg.contains(text), "the force network lacks {text:?}");
    }
}
