//! The complete scene as commented TOML: the starting point of a user's own scene.

use crate::scene::format::Scene;
use std::fmt::Write as _;

impl Scene {
    /// The complete scene as commented TOML, every parameter with its value and meaning:
    /// the starting point of a user's own scene (`granresp scene --preset NAME`).
    pub fn to_commented_toml(&self, title: &str) -> String {
        // Shortest round-trip form, so that reading the text back gives the same bits; NaN
        // spelt as TOML spells it (`inf`, `-inf` already are).
        let f = |v: f64| {
            if v.is_nan() { "nan".to_string() } else { format!("{v:?}") }
        };
        let mut out = format!(
            "# granresp scene: {title}\n# Every parameter with its value; lengths in units where <D> = Rmin + Rmax.\n"
        );
        let section = |o: &mut String, name: &str| {
            let _ = writeln!(o, "\n[{name}]");
        };
        let kv = |o: &mut String, key: &str, value: String, doc: &str| {
            let _ = writeln!(o, "{key} = {value:<22} # {doc}");
        };
        kv(&mut out, "version", self.version.to_string(), "scene format version");
        let g = &self.grains;
        section(&mut out, "grains");
        kv(&mut out, "r_min", f(g.r_min), "smallest radius Rmin; radii uniform in [Rmin, Rmax]");
        kv(&mut out, "r_max", f(g.r_max), "largest radius Rmax (paper: 2 Rmin)");
        kv(&mut out, "density", f(g.density), "areal density: m = density*pi*r^2, I = m r^2/2");
        let c = &self.contact;
        section(&mut out, "contact");
        kv(&mut out, "kn", f(c.kn), "normal stiffness (paper: 1000)");
        kv(&mut out, "kt", f(c.kt), "tangential stiffness (paper: 750)");
        kv(&mut out, "mu", f(c.mu), "Coulomb friction; 0 = frictionless (no history, no rotation)");
        kv(&mut out, "zeta", f(c.zeta), "normal damping ratio, gn = 2 zeta sqrt(m_eff kn); 1 = critical");
        kv(&mut out, "gt", f(c.gt), "tangential viscous damping (force per velocity)");
        kv(&mut out, "limit_damping", c.limit_damping.to_string(), "clip fn >= 0 (no cohesion)");
        section(&mut out, "gravity");
        kv(&mut out, "g", f(self.gravity.g), "gravity (0, -g)");
        let l = &self.layer;
        section(&mut out, "layer");
        kv(&mut out, "n_rows", l.n_rows.to_string(), "rows of the initial grid");
        kv(&mut out, "n_cols", l.n_cols.to_string(), "columns of the initial grid (paper: 4 n_rows)");
        kv(&mut out, "v0", f(l.v0), "initial velocity components uniform in [-v0, v0]");
        kv(&mut out, "width", f(l.width), "periodic width W; 0 = n_cols * 2 Rmax");
        let n = &self.numerics;
        section(&mut out, "numerics");
        kv(&mut out, "dt", f(n.dt), "time step; 0 = t_c / steps_per_contact (stiffest mode)");
        kv(&mut out, "steps_per_contact", f(n.steps_per_contact), "steps per undamped contact duration t_c");
        kv(&mut out, "skin", f(n.skin), "Verlet skin; rebuild when a grain moved skin/2");
        kv(
            &mut out,
            "sort_every_rebuilds",
            n.sort_every_rebuilds.to_string(),
            "Morton re-sort every this many rebuilds (0 = never)",
        );
        kv(
            &mut out,
            "max_overlap_fraction",
            f(n.max_overlap_fraction),
            "blow-up: overlap above this fraction of the smaller radius",
        );
        let e = &self.equilibrium;
        section(&mut out, "equilibrium");
        kv(
            &mut out,
            "check_interval",
            e.check_interval.to_string(),
            "steps between tests of the five criteria (paper: 100)",
        );
        kv(
            &mut out,
            "bottom_force_tol",
            f(e.bottom_force_tol),
            "criterion 3: |F_bottom - weight - loads| / (weight + loads)",
        );
        kv(
            &mut out,
            "kinetic_energy_tol",
            f(e.kinetic_energy_tol),
            "criterion 5: kinetic energy per grain / (<m> g <D>)",
        );
        kv(&mut out, "min_contacts", e.min_contacts.to_string(), "criterion 4: least contacts of every mobile grain");
        kv(&mut out, "max_steps", e.max_steps.to_string(), "give up after this many steps");
        kv(
            &mut out,
            "static_solve_quiet_tests",
            e.static_solve_quiet_tests.to_string(),
            "deposition: static solve after this many quiet tests (0 = MD to the end, the old protocol)",
        );
        kv(
            &mut out,
            "static_solve_kinetic_energy",
            f(e.static_solve_kinetic_energy),
            "... and kinetic energy per grain below this (<m> g <D>)",
        );
        kv(
            &mut out,
            "static_solve_creep",
            e.static_solve_creep.to_string(),
            "static solves (deposition and responses) let contacts creeping at the Coulomb limit finish their slip",
        );
        kv(
            &mut out,
            "settle_time_step_factor",
            f(e.settle_time_step_factor),
            "deposition: step at up to this multiple of dt once settling, as the contact network allows (1 = never, the protocol before session 10)",
        );
        kv(
            &mut out,
            "settle_kinetic_energy",
            f(e.settle_kinetic_energy),
            "... settling: kinetic energy per grain below this (<m> g <D>)",
        );
        let ov = &self.overload;
        section(&mut out, "overload");
        kv(&mut out, "f0", f(ov.f0), "overload F0 in mean grain weights <m> g");
        kv(
            &mut out,
            "ramp_steps",
            ov.ramp_steps.to_string(),
            "steps of the linear ramp 0 -> F0, at the layer's dt (the runs take ramp_steps / time_step_factor)",
        );
        kv(&mut out, "sum_rule_tol", f(ov.sum_rule_tol), "tolerance of |integral of delta sigma_zz dx - F0| / F0");
        kv(
            &mut out,
            "kinetic_energy_tol",
            f(ov.kinetic_energy_tol),
            "criterion 5 of the response runs (KE per grain / <m> g <D>)",
        );
        kv(
            &mut out,
            "static_solve_quiet_tests",
            ov.static_solve_quiet_tests.to_string(),
            "response runs: static solve after this many quiet tests (0 = MD)",
        );
        kv(
            &mut out,
            "static_solve_kinetic_energy",
            f(ov.static_solve_kinetic_energy),
            "... and kinetic energy per grain below this (<m> g <D>; 1e-8 before session 8)",
        );
        kv(
            &mut out,
            "time_step_factor",
            f(ov.time_step_factor),
            "response runs step at this multiple of dt; ramp, test interval and max_steps divided by it (1 before session 9)",
        );
        let p = &self.preparation;
        section(&mut out, "preparation");
        let kind = toml::Value::try_from(p.kind).expect("a preparation kind serializes to a string").to_string();
        kv(
            &mut out,
            "kind",
            kind,
            "rain | oblique-rain | crystal | sheared | compressed (README, Preparation histories)",
        );
        kv(&mut out, "vx_over_sqrt_gd", f(p.vx_over_sqrt_gd), "oblique-rain: mean horizontal velocity / sqrt(g <D>)");
        kv(&mut out, "vacancies", f(p.vacancies), "crystal: fraction of empty lattice sites");
        kv(&mut out, "shear_strain", f(p.shear_strain), "sheared: simple shear gamma, top towards +x if > 0");
        kv(&mut out, "max_fall_speed", f(p.max_fall_speed), "rain kinds: fall speed cap / sqrt(g <D>), 0 = free fall");
        out
    }
}
