//! Throughput and latency of the pair kernel's expensive AVX-512 instructions on this core
//! (PERF.md, "The physical limit"): `cargo run --release --example divider_throughput`.
//! Cycles are CPU time (`/proc/thread-self/schedstat`) x 2.6 GHz (the nominal clock), best of
//! 3; the transpose is the kernel's own (`granresp::engine::force::lanes::transpose_m512`).

#[cfg(target_feature = "avx512f")]
mod avx512 {
    use granresp::engine::force::lanes::transpose_m512;
    use std::arch::x86_64::*;

    fn cpu_ns() -> u64 {
        let s = std::fs::read_to_string("/proc/thread-self/schedstat").expect("schedstat");
        s.split_whitespace().next().and_then(|v| v.parse().ok()).expect("schedstat field")
    }

    /// Eight independent chains of `vsqrtpd zmm`.
    #[inline(never)]
    fn sqrt_chains(n: u64, v: &mut [__m512d; 8]) {
        // SAFETY: AVX-512F is enabled at compile time (the module's cfg); registers only.
        unsafe {
            for _ in 0..n {
                for x in v.iter_mut() {
                    *x = _mm512_sqrt_pd(*x);
                }
            }
        }
    }

    /// Eight independent chains of `vdivpd zmm`.
    #[inline(never)]
    fn div_chains(n: u64, v: &mut [__m512d; 8]) {
        // SAFETY: AVX-512F is enabled at compile time (the module's cfg); registers only.
        unsafe {
            let one = _mm512_set1_pd(1.0);
            for _ in 0..n {
                for x in v.iter_mut() {
                    *x = _mm512_div_pd(one, *x);
                }
            }
        }
    }

    /// Eight independent chains of the kernel's `1 / sqrt(d2)`.
    #[inline(never)]
    fn sqrt_div_chains(n: u64, v: &mut [__m512d; 8]) {
        // SAFETY: AVX-512F is enabled at compile time (the module's cfg); registers only.
        unsafe {
            let one = _mm512_set1_pd(1.0);
            for _ in 0..n {
                for x in v.iter_mut() {
                    *x = _mm512_div_pd(one, _mm512_sqrt_pd(*x));
                }
            }
        }
    }

    /// One chain of `1 / sqrt(d2)`: its latency.
    #[inline(never)]
    fn sqrt_div_latency(n: u64, v: &mut [__m512d; 8]) {
        // SAFETY: AVX-512F is enabled at compile time (the module's cfg); registers only.
        unsafe {
            let one = _mm512_set1_pd(1.0);
            for _ in 0..n {
                v[0] = _mm512_div_pd(one, _mm512_sqrt_pd(v[0]));
            }
        }
    }

    /// The kernel's 8x8 transpose as a dependent chain.
    #[inline(never)]
    fn transposes(n: u64, v: &mut [__m512d; 8]) {
        for _ in 0..n {
            *v = transpose_m512(*v);
        }
    }

    pub fn main() {
        let hz = 2.6e9;
        let n = 20_000_000u64;
        // SAFETY: AVX-512F is enabled at compile time (the module's cfg).
        let mut v = [unsafe { _mm512_set1_pd(1.7) }; 8];
        type Kernel = fn(u64, &mut [__m512d; 8]);
        let kernels: [(&str, Kernel, f64); 5] = [
            ("8x8 transpose (24 shuffles, dependent)", transposes, 1.0),
            ("vsqrtpd zmm (8 chains)", sqrt_chains, 8.0),
            ("vdivpd zmm (8 chains)", div_chains, 8.0),
            ("vsqrtpd + vdivpd zmm (8 chains)", sqrt_div_chains, 8.0),
            ("vsqrtpd -> vdivpd zmm latency (1 chain)", sqrt_div_latency, 1.0),
        ];
        for (name, kernel, per) in kernels {
            let mut best = f64::MAX;
            for _ in 0..3 {
                let t = cpu_ns();
                kernel(n / 8, &mut v);
                best = best.min((cpu_ns() - t) as f64 * 1e-9 * hz / ((n / 8) as f64 * per));
            }
            println!("{name}: {best:.1} cycles per instruction (or group)");
        }
        let mut out = [0.0f64; 8];
        // SAFETY: an unaligned store of one register into a local array of eight f64.
        unsafe { _mm512_storeu_pd(out.as_mut_ptr(), v[0]) };
        eprintln!("(checksum {})", out[0]);
    }
}

fn main() {
    #[cfg(target_feature = "avx512f")]
    avx512::main();
    #[cfg(not(target_feature = "avx512f"))]
    eprintln!("divider_throughput needs an AVX-512 build (-C target-cpu=native on an AVX-512 CPU)");
}
