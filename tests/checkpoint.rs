//! Checkpoints: save, load and continue is bit-identical to not stopping; truncated,
//! corrupted and foreign files are refused with a message naming the file.

use granresp::io::checkpoint::{self, from_bytes, to_bytes};
use granresp::protocol::layer::Layer;
use granresp::scene::Scene;
use granresp::with_world;

fn layer_after(steps: u64, mu: f64) -> Layer {
    let mut scene = Scene::preset("paper-100").unwrap();
    scene.contact.mu = mu;
    let mut layer = Layer::prepare(&scene, 11).unwrap();
    with_world!(&mut layer.world, w => w.run(steps));
    layer
}

#[test]
fn save_load_continue_is_bit_identical() {
    for mu in [0.5, 0.0] {
        let mut straight = layer_after(12_000, mu);
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("layer.ckpt");
        let mut stopped = layer_after(6_000, mu);
        checkpoint::save(&stopped, &path).unwrap();
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
        assert_eq!(names, ["layer.ckpt"], "temporary file left behind");
        let mut resumed = checkpoint::load(&path).unwrap();
        assert_eq!(to_bytes(&resumed), to_bytes(&stopped), "round trip changes the state");
        with_world!(&mut resumed.world, w => w.run(6_000));
        with_world!(&mut stopped.world, w => w.run(6_000));
        with_world!(&mut straight.world, w => w.run(0));
        assert_eq!(to_bytes(&resumed), to_bytes(&straight), "mu = {mu}: resumed run differs");
        assert_eq!(to_bytes(&stopped), to_bytes(&straight), "mu = {mu}: in-memory run differs");
    }
}

#[test]
fn truncated_corrupted_and_foreign_files_are_refused() {
    let bytes = to_bytes(&layer_after(100, 0.5));
    let cut = from_bytes(&bytes[..bytes.len() - 10], "L/layer.ckpt").unwrap_err().to_string();
    assert!(cut.contains("L/layer.ckpt") && cut.contains("truncated"), "{cut}");
    let header_only = from_bytes(&bytes[..20], "x.ckpt").unwrap_err().to_string();
    assert!(header_only.contains("truncated"), "{header_only}");
    let mut bad = bytes.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x40;
    let corrupt = from_bytes(&bad, "L/layer.ckpt").unwrap_err().to_string();
    assert!(corrupt.contains("corrupted"), "{corrupt}");
    let foreign = from_bytes(b"id,x,y,r,vx,vy,omega,fixed\n0,1,2,3,4,5,6,0\n", "grains.csv").unwrap_err().to_string();
    assert!(foreign.contains("not a granresp checkpoint"), "{foreign}");
    let mut future = bytes.clone();
    future[16] = 99;
    let version = from_bytes(&future, "v.ckpt").unwrap_err().to_string();
    assert!(version.contains("version 99"), "{version}");
    for msg in [cut, corrupt, foreign, version] {
        assert!(!msg.contains('\n'), "message is not one line: {msg}");
    }
}

#[test]
fn missing_file_names_the_path() {
    let err = checkpoint::load(std::path::Path::new("/nonexistent/layer.ckpt")).unwrap_err().to_string();
    assert!(err.contains("/nonexistent/layer.ckpt"), "{err}");
}
