use granresp::contact::Frictional;
use granresp::engine::{Dynamics, World};
use granresp::contact::ContactLaw;
use granresp::grains::Grains;
use granresp::integrate::TimeStep;
use granresp::protocol::*;
use granresp::scene::Scene;
fn main() { let t: usize = std::env::var("T").map(|v| v.parse().unwrap()).unwrap_or(2); rayon::ThreadPoolBuilder::new().num_threads(t).build().unwrap().install(main2) }
fn main2() {
    let name = std::env::args().nth(1).unwrap_or("paper-100".into());
    let scene = Scene::preset(&name).unwrap();
    scene.validate().unwrap();
    let ts = TimeStep::choose(&scene).unwrap();
    let mut rng = realization_rng(1);
    let recs = prepare(&scene, &mut rng);
    let g = Grains::from_records(&recs, scene.grains.density);
    let d = Dynamics { law: ContactLaw::new(&scene, ts.dt), width: scene.width(), gravity: scene.gravity.g, skin: scene.numerics.skin, sort_every_rebuilds: scene.numerics.sort_every_rebuilds };
    let mut w = World::<Frictional>::new(g, d);
    println!("dt {} {}", ts.dt, ts.reason);
    let t = std::time::Instant::now();
    let r = run_to_equilibrium(&mut w, &scene, 0.0, &mut |s| if s.step % 20000 == 0 { println!("{} {:?}", s.step, s.criteria) });
    let el = t.elapsed().as_secs_f64();
    println!("{:?} {:.2}s {:.3e} pst/s rebuilds {}", r, el, (w.step as f64 * w.grains.len() as f64)/el, w.counters.rebuilds);
    println!("{:?}", w.counters);
}
