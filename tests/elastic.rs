use granresp::elastic::*;
#[test]
fn explore() {
    for (name, nu) in [("1/3", 1.0/3.0), ("plane strain 1/3 -> 0.5", 0.5), ("0.2", 0.2), ("0", 0.0), ("0.25", 0.25), ("0.45", 0.45)] {
        for b in [Bottom::NoSlip, Bottom::Frictionless] {
            for l in [0.0, 0.77] {
                let t = std::time::Instant::now();
                let p = peak(&Medium::isotropic(nu), b, 1.0, l).unwrap();
                println!("nu {name} {:?} l={l}: peak {:.4} at {:.3} fwhm {:.4}  ({:?})", b, p.height, p.x_over_h, p.fwhm_over_h, t.elapsed());
            }
        }
    }
}
