//! The SIMD pair kernel against the scalar reference kernel on random dense clouds: both
//! perform the same IEEE operations in the same order, so forces, torques, histories,
//! normal forces and sliding flags must agree **bit for bit** (documented tolerance: 0).
//! Clouds mix touching and separated pairs, sticking and sliding contacts (large random
//! histories), fixed grains, and the periodic seam; both friction kinds and both dashpot
//! clips are covered.

use granresp::engine::contact::law::PackedGrain;
use granresp::engine::force::accum::Accum;
use granresp::engine::force::kernel::{KernelCounts, KernelInput, KernelOut, SlotConstants, scalar_pairs, simd_pairs};
use granresp::engine::neighbors::NeighborList;
use granresp::engine::{ContactLaw, Friction, Frictional, Frictionless, GrainRecord, Grains};
use proptest::prelude::*;

struct Outputs {
    acc: Vec<Accum>,
    s: Vec<f64>,
    sliding: Vec<u8>,
    f_n: Vec<f64>,
    counts: KernelCounts,
}

/// The kernels compared: the scalar reference, and the SIMD kernel without and with the
/// prefetching of the partners' rows that worlds out of cache use, all reporting contacts
/// (normal forces and sliding flags); and the SIMD kernel and the scalar reference as the
/// evaluations inside a run call them, which write neither.
#[derive(Clone, Copy, Debug)]
enum Kernel {
    Scalar,
    Simd,
    SimdPrefetching,
    SimdSilent,
    ScalarSilent,
}

impl Kernel {
    fn reports_contacts(self) -> bool {
        !matches!(self, Kernel::SimdSilent | Kernel::ScalarSilent)
    }
}

/// What a kernel that does not report contacts must leave in the normal forces and sliding
/// flags: the values before the call.
const UNWRITTEN_F_N: f64 = -7.25;
const UNWRITTEN_SLIDING: u8 = 9;

fn run<F: Friction>(inp: &KernelInput, s0: &[f64], kernel: Kernel) -> Outputs {
    let n = inp.r.len();
    let m = inp.nl.len();
    let hist = if F::ON { m } else { 0 };
    let mut o = Outputs {
        acc: vec![Accum::default(); n],
        s: if F::ON { s0.to_vec() } else { Vec::new() },
        sliding: vec![UNWRITTEN_SLIDING; hist],
        f_n: vec![UNWRITTEN_F_N; hist],
        counts: KernelCounts::default(),
    };
    let mut out = KernelOut { acc: o.acc.as_mut_slice().into(), s: &mut o.s, sliding: &mut o.sliding, f_n: &mut o.f_n };
    o.counts = match kernel {
        Kernel::Scalar => scalar_pairs::<F, true>(inp, 0..m, 0, &mut out),
        Kernel::Simd => simd_pairs::<F, false, true>(inp, 0..m, 0, &mut out),
        Kernel::SimdPrefetching => simd_pairs::<F, true, true>(inp, 0..m, 0, &mut out),
        Kernel::SimdSilent => simd_pairs::<F, false, false>(inp, 0..m, 0, &mut out),
        Kernel::ScalarSilent => scalar_pairs::<F, false>(inp, 0..m, 0, &mut out),
    };
    o
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// A cloud of `n` grains in a `width x height` box from a seed (LCG, independent of the code
/// under test), every fifth one fixed, with random velocities, spins and predicted kicks.
fn cloud(seed: u64, n: usize, width: f64, height: f64) -> (Grains, Vec<PackedGrain>) {
    let mut st = seed.wrapping_mul(2862933555777941757).wrapping_add(3037000493);
    let mut next = move || {
        st = st.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        (st >> 11) as f64 / (1u64 << 53) as f64
    };
    let recs: Vec<GrainRecord> = (0..n as u32)
        .map(|tag| GrainRecord {
            tag,
            x: next() * width,
            y: next() * height,
            r: 0.35 + 0.15 * next(),
            vx: next() - 0.5,
            vy: next() - 0.5,
            omega: 2.0 * next() - 1.0,
            fixed: tag % 5 == 0,
        })
        .collect();
    let g = Grains::from_records(&recs, 1.0);
    let pack = (0..n)
        .map(|k| {
            let kick = 0.01 * (next() - 0.5);
            PackedGrain::new(g.x[k], g.y[k], g.vx[k], g.vy[k], g.omega[k], g.r[k], kick, -kick, 3.0 * kick)
        })
        .collect();
    (g, pack)
}

/// A cloud with its list, a law and the slot constants the kernels read.
struct Scene {
    g: Grains,
    pack: Vec<PackedGrain>,
    nl: NeighborList,
    law: ContactLaw,
    slot: SlotConstants,
    width: f64,
}

impl Scene {
    /// The cloud of `n` grains from `seed` in a `width x 6` box, listed with skin 0.1.
    fn new(seed: u64, n: usize, width: f64, limit_damping: bool) -> Scene {
        let (mut g, pack) = cloud(seed, n, width, 6.0);
        let mut nl = NeighborList::default();
        nl.build(&mut g, width, 0.1, &mut bumpalo::Bump::new());
        let law = ContactLaw {
            kn: 1e5,
            kt: 5e4,
            mu: 0.5,
            two_zeta_sqrt_kn: 2.0 * 0.5 * 1e5f64.sqrt(),
            gt: 3.0,
            limit_damping,
        };
        let mut slot = SlotConstants::default();
        slot.derive(&law, &g, &nl);
        Scene { g, pack, nl, law, slot, width }
    }

    fn input(&self) -> KernelInput<'_> {
        KernelInput {
            row0: 0,
            pack: self.pack.as_slice().into(),
            r: &self.g.r,
            nl: &self.nl,
            slot: &self.slot,
            law: &self.law,
            dt: 1e-3,
            width: self.width,
        }
    }
}

fn compare<F: Friction>(seed: u64, n: usize, width: f64, limit_damping: bool) {
    let scene = Scene::new(seed, n, width, limit_damping);
    let inp = scene.input();
    // Histories from -0.2 to 0.2 diameters: many beyond the Coulomb limit (mu fn / kt).
    let s0: Vec<f64> = (0..scene.nl.len()).map(|k| 0.4 * ((k as f64 * 0.618_033_988_7).fract() - 0.5)).collect();
    let a = run::<F>(&inp, &s0, Kernel::Scalar);
    assert!(a.counts.touching > 8, "the cloud must have contacts ({} touching)", a.counts.touching);
    if F::ON {
        assert!(a.counts.sliding > 0 && a.counts.sliding < a.counts.touching, "mix of sliding and sticking");
    }
    assert!(a.sliding.iter().all(|&f| f <= 1), "the reference writes every slot's flag");
    for kernel in [Kernel::Simd, Kernel::SimdPrefetching, Kernel::SimdSilent, Kernel::ScalarSilent] {
        let b = run::<F>(&inp, &s0, kernel);
        assert_eq!(a.counts, b.counts, "{kernel:?}");
        for c in 0..3 {
            let col = |o: &Outputs| bits(&o.acc.iter().map(|a| a.0[c]).collect::<Vec<f64>>());
            assert_eq!(col(&a), col(&b), "{kernel:?}: {}", ["fx", "fy", "torque"][c]);
        }
        assert_eq!(bits(&a.s), bits(&b.s), "{kernel:?}: tangential history");
        if kernel.reports_contacts() {
            assert_eq!(bits(&a.f_n), bits(&b.f_n), "{kernel:?}: normal force");
            assert_eq!(a.sliding, b.sliding, "{kernel:?}: sliding flags");
        } else {
            assert!(b.f_n.iter().all(|&f| f == UNWRITTEN_F_N), "{kernel:?}: normal forces left alone");
            assert!(b.sliding.iter().all(|&f| f == UNWRITTEN_SLIDING), "{kernel:?}: sliding flags left alone");
        }
    }
}

/// A cloud with several report windows of slots (the proptest clouds have fewer slots than
/// the prefetch distance, so there the prefetching kernel prefetches nothing): the
/// prefetches reach the partners of slots far ahead, up to the run's last slot.
#[test]
fn prefetching_kernel_equals_scalar_on_a_large_cloud() {
    compare::<Frictional>(17, 4000, 130.0, true);
    compare::<Frictionless>(18, 4000, 130.0, false);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    #[test]
    fn simd_equals_scalar_frictional(seed in any::<u64>(), n in 100usize..300, clip in any::<bool>()) {
        // width 7: pairs across the periodic seam in every cloud.
        compare::<Frictional>(seed, n, 7.0, clip);
    }

    #[test]
    fn simd_equals_scalar_frictionless(seed in any::<u64>(), n in 100usize..300, clip in any::<bool>()) {
        compare::<Frictionless>(seed, n, 7.0, clip);
    }
}

/// Runs the SIMD kernel on a cloud whose slot constants `corrupt` has changed.
fn run_corrupted(corrupt: impl Fn(&mut SlotConstants, usize)) {
    let mut scene = Scene::new(5, 200, 7.0, true);
    corrupt(&mut scene.slot, scene.g.len());
    run::<Frictional>(&scene.input(), &vec![0.0; scene.nl.len()], Kernel::Simd);
}

/// The kernel indexes its rows by the slots' byte offsets without a check per lane, after one
/// check of the whole run: an offset past the grains, or one that is not a whole row (it would
/// misalign the accumulators' aligned loads), is refused before any access.
#[test]
#[should_panic(expected = "kernel input does not cover its slots")]
fn an_offset_past_the_grains_is_refused() {
    run_corrupted(|slot, n| slot.offset_j[3] = (n * std::mem::size_of::<Accum>()) as u32);
}

#[test]
#[should_panic(expected = "kernel input does not cover its slots")]
fn an_offset_inside_a_row_is_refused() {
    run_corrupted(|slot, _| slot.offset_i[5] += 8);
}
