//! The CPU features this binary was compiled for, and the ones the running CPU lacks.
//!
//! The crate is built with `-C target-cpu=native` (`.cargo/config.toml`), so the compiler may
//! use every vector extension of the build machine anywhere in the code. A binary copied to a
//! CPU without one of them dies of an illegal instruction; [`missing_features`] lets the
//! program refuse to start instead, with a message that names what is missing.

/// The x86-64 features that matter for vector code, each with whether the binary was
/// compiled for it (`cfg!(target_feature)`) and whether the running CPU has it (run-time
/// detection, which lives in the standard library and needs none of the features).
macro_rules! x86_features {
    ($($name:tt),* $(,)?) => {
        /// `(feature, compiled for it, this CPU has it)` for every listed feature.
        #[cfg(target_arch = "x86_64")]
        fn feature_table() -> Vec<(&'static str, bool, bool)> {
            vec![$(($name, cfg!(target_feature = $name), std::arch::is_x86_feature_detected!($name))),*]
        }
        /// The listed features the binary was compiled for.
        #[cfg(target_arch = "x86_64")]
        fn compiled() -> Vec<&'static str> {
            let mut v = Vec::new();
            $(if cfg!(target_feature = $name) { v.push($name); })*
            v
        }
    };
}

x86_features!(
    "sse2",
    "sse3",
    "ssse3",
    "sse4.1",
    "sse4.2",
    "popcnt",
    "avx",
    "avx2",
    "fma",
    "f16c",
    "bmi1",
    "bmi2",
    "lzcnt",
    "movbe",
    "avx512f",
    "avx512dq",
    "avx512cd",
    "avx512bw",
    "avx512vl",
    "avx512vnni",
    "avx512ifma",
    "avx512vbmi",
    "avx512vbmi2",
    "avx512bitalg",
    "avx512vpopcntdq",
    "avx512bf16",
    "avx512fp16",
    "gfni",
    "vaes",
    "vpclmulqdq",
);

/// The SIMD and bit-manipulation target features this binary was compiled for (empty on
/// architectures other than x86-64).
pub fn built_features() -> Vec<&'static str> {
    #[cfg(target_arch = "x86_64")]
    return compiled();
    #[cfg(not(target_arch = "x86_64"))]
    return Vec::new();
}

/// The features of `built` for which `has` is false, in the order of `built`.
pub fn missing_from<'a>(built: &[&'a str], has: impl Fn(&str) -> bool) -> Vec<&'a str> {
    built.iter().copied().filter(|f| !has(f)).collect()
}

/// The features this binary was compiled for that the running CPU lacks (empty when it can
/// run here).
#[inline(never)]
pub fn missing_features() -> Vec<&'static str> {
    #[cfg(target_arch = "x86_64")]
    {
        let table = feature_table();
        let built: Vec<&str> = table.iter().filter(|t| t.1).map(|t| t.0).collect();
        missing_from(&built, |f| table.iter().any(|t| t.0 == f && t.2))
    }
    #[cfg(not(target_arch = "x86_64"))]
    Vec::new()
}

/// The one-line refusal for a CPU that lacks `missing`.
pub fn refusal(missing: &[&str]) -> String {
    format!(
        "this binary was built for CPU features {} that this CPU lacks; rebuild on this machine or with \
         RUSTFLAGS=\"-C target-cpu=x86-64-v3\" (see README, Building for a cluster)",
        missing.join(", ")
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_cpu_without_avx512_is_told_which_features_it_lacks() {
        let built = ["sse4.2", "avx", "avx2", "fma", "avx512f", "avx512dq"];
        let older = ["sse4.2", "avx", "avx2", "fma"]; // an x86-64-v3 node
        let missing = missing_from(&built, |f| older.contains(&f));
        assert_eq!(missing, ["avx512f", "avx512dq"]);
        assert_eq!(
            refusal(&missing),
            "this binary was built for CPU features avx512f, avx512dq that this CPU lacks; rebuild on this \
             machine or with RUSTFLAGS=\"-C target-cpu=x86-64-v3\" (see README, Building for a cluster)"
        );
        assert!(missing_from(&built, |_| true).is_empty());
        assert_eq!(missing_from(&built, |_| false), built);
    }

    #[test]
    fn the_build_machine_runs_its_own_binary() {
        // Tests run on the machine that compiled them, which has every feature it built for.
        assert!(missing_features().is_empty(), "{:?}", missing_features());
        #[cfg(target_arch = "x86_64")]
        assert!(built_features().contains(&"sse2"), "x86-64 always has sse2");
    }
}
