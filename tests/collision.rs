mod common;
use granresp::contact::Frictionless;
use granresp::scene::Scene;

struct Outcome { e: f64, duration: f64, separated: bool, omega0: f64 }

fn collide(zeta: f64, limit: bool, spc: f64, phase: f64) -> Outcome {
    let mut scene = Scene::default();
    scene.contact.zeta = zeta; scene.contact.mu = 0.0; scene.contact.limit_damping = limit;
    scene.gravity.g = 0.0; scene.layer.width = 50.0;
    scene.grains.r_min = 0.5; scene.grains.r_max = 0.5;
    scene.numerics.steps_per_contact = spc;
    let ts = granresp::integrate::TimeStep::choose(&scene).unwrap();
    let dt = ts.dt;
    let r = 0.5; let v = 1.0;
    let m = common::disk_mass(1.0, r); let m_eff = 0.5 * m;
    let omega0 = (scene.contact.kn / m_eff).sqrt();
    let gap = (3.0 + phase) * v * dt;
    let recs = [common::mobile(0, 20.0, 5.0, r, 0.5 * v, 0.0, 0.0), common::mobile(1, 20.0 + 2.0 * r + gap, 5.0, r, -0.5 * v, 0.0, 0.0)];
    let mut w = common::world::<Frictionless>(&scene, &recs);
    let overlap = |w: &granresp::engine::World<Frictionless>| { let (a, b) = (common::row(w, 0), common::row(w, 1)); 2.0 * r - (w.grains.x[b] - w.grains.x[a]).hypot(w.grains.y[b] - w.grains.y[a]) };
    let mut prev = overlap(&w); let mut t_in = None; let mut t_out = None;
    let max = (20.0 * ts.t_c / dt) as u64;
    for n in 0..max {
        w.step();
        let d = overlap(&w);
        let t0 = n as f64 * dt;
        if t_in.is_none() && prev <= 0.0 && d > 0.0 { t_in = Some(t0 + dt * (-prev) / (d - prev)); }
        if t_in.is_some() && prev > 0.0 && d <= 0.0 { t_out = Some(t0 + dt * prev / (prev - d)); break; }
        prev = d;
    }
    let (a, b) = (common::row(&w, 0), common::row(&w, 1));
    let vrel = w.grains.vx[b] - w.grains.vx[a];
    Outcome { e: vrel / v, duration: t_out.unwrap_or(f64::NAN) - t_in.unwrap(), separated: t_out.is_some(), omega0 }
}

#[test]
fn explore() {
    for &limit in &[false, true] {
    for &z in &[0.1f64, 0.3, 0.7, 1.0] {
        if !limit && z >= 1.0 { continue; }
        let s = (1.0 - z * z).sqrt();
        let (ea, ta) = if !limit { ((-std::f64::consts::PI * z / s).exp(), std::f64::consts::PI / s) } else if z < 1.0 { let phi = 2.0 * z.acos(); ((-z * phi / s).exp(), phi / s + 2.0 * z) } else { ((-2.0f64).exp(), 4.0) };
        for &spc in &[50.0, 100.0, 200.0] {
            let mut line = format!("limit {limit} z {z} spc {spc}:");
            for k in 0..8 {
                let o = collide(z, limit, spc, k as f64 / 8.0);
                line += &format!(" [{:+.2e} {:+.2e}]", o.e / ea - 1.0, o.duration * o.omega0 / ta - 1.0);
                assert!(o.separated);
            }
            println!("{line}");
        }
    }}
}
