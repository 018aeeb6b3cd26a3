//! Run summaries (SPEC section 8): one JSON document per run with the field names scripts
//! rely on, and the same facts as human-readable terminal lines. Owns the document only: the
//! facts come from the layer, its world and [`LayerGeometry`]; nothing here computes physics.

use crate::io::provenance::Provenance;
use crate::protocol::Criteria;
use crate::scene::{Scene, Units};
use crate::stress::fabric::{FabricPair, fabric};
use crate::stress::geometry::LayerGeometry;
use serde::Serialize;
use std::path::Path;

/// Neighbour-list statistics of a run.
#[derive(Clone, Debug, Serialize)]
pub struct NeighborReport {
    /// Neighbour-list rebuilds since the layer was prepared.
    pub rebuilds: u64,
    /// Steps per rebuild on average.
    pub mean_rebuild_interval_steps: f64,
    /// Morton re-orderings of the grains since the layer was prepared.
    pub morton_sorts: u64,
    /// Verlet skin of the neighbour list (length units of the scene).
    pub skin: f64,
    /// Listed pairs at the end.
    pub listed_pairs: usize,
}

/// Seconds spent in each stage of the step.
#[derive(Clone, Debug, Serialize)]
pub struct StageSeconds {
    /// Wall seconds in the contact-force computation.
    pub force: f64,
    /// Wall seconds in neighbour-list rebuilds and Morton sorts.
    pub neighbor: f64,
    /// Wall seconds in the time integration.
    pub integrate: f64,
}

/// `summary.json` of a deposition, a plain run, or any run to equilibrium.
#[derive(Clone, Debug, Serialize)]
pub struct RunSummary {
    /// The command that ran: the subcommand and its main arguments.
    pub command: String,
    /// The granresp version that wrote the summary.
    pub version: String,
    /// The build and the invocation that produced this summary.
    pub provenance: Provenance,
    /// Seed of the layer's random stream.
    pub seed: u64,
    /// Mobile grains.
    pub n_grains: usize,
    /// Fixed bottom grains.
    pub n_fixed: usize,
    /// Steps of this run.
    pub steps: u64,
    /// Steps since the layer was prepared.
    pub total_steps: u64,
    /// Simulated time since the layer was prepared (time units of the scene): `total_steps * dt`,
    /// or the sum over the stretches where the time step changed ([`crate::engine::World::time`]).
    pub simulated_time: f64,
    /// Time step (time units of the scene).
    pub dt: f64,
    /// Why this time step: automatic as a fraction of `t_c`, or given in the scene.
    pub dt_reason: String,
    /// Stability limit of the time step (time units of the scene).
    pub dt_stability_limit: f64,
    /// The largest time step of the settling stage of a run to equilibrium,
    /// `equilibrium.settle_time_step_factor` times `dt`, taken once the kinetic energy per
    /// grain fell below `equilibrium.settle_kinetic_energy` where the contact network allows
    /// it, less where it does not (log.csv's times show the steps taken; absent: no settling
    /// stage).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settle_dt: Option<f64>,
    /// Wall-clock seconds of this run.
    pub wall_s: f64,
    /// CPU seconds of the process (user + system, all threads), where the platform reports them.
    pub cpu_s: Option<f64>,
    /// (mobile + fixed grains) x steps / wall time.
    pub particle_steps_per_s: f64,
    /// Worker threads of the run.
    pub threads: usize,
    /// Which parts of the physics are active (frictional or frictionless contacts).
    pub physics: String,
    /// Layer thickness `h` from the top of the bottom line to the mean top surface (length units).
    pub h: f64,
    /// Thickness in mean diameters, `h / <D>`.
    pub h_over_mean_d: f64,
    /// Thickness in largest diameters, `h / Dmax`.
    pub h_over_max_d: f64,
    /// Periodic width `W` of the layer (length units).
    pub width: f64,
    /// Aspect ratio `W / h`.
    pub width_over_h: f64,
    /// Vertical force on the fixed bottom grains at the end, downward positive (force units).
    pub bottom_force: f64,
    /// Total weight `sum m g` of the mobile grains (force units).
    pub total_weight: f64,
    /// The equilibrium criteria at the last test, for runs to equilibrium.
    pub criteria: Option<Criteria>,
    /// The contact fabric at the end (`F_ab = <n_a n_b>` in the paper's axes, its anisotropy
    /// and major-axis angle from the depth axis towards +x), plain and force-weighted; null
    /// without contacts.
    pub fabric: Option<FabricPair>,
    /// Neighbour-list statistics.
    pub neighbor: NeighborReport,
    /// Wall seconds per stage of the step.
    pub stage_seconds: StageSeconds,
    /// The unit symbols of the outputs (README, Output files) with this scene's `<D>` and `<m> g`.
    pub units: Units,
    /// The full scene of the layer.
    pub scene: Scene,
}

impl RunSummary {
    /// Builds the geometry fields from a measured layer.
    pub fn set_geometry(&mut self, geo: &LayerGeometry) {
        self.h = geo.h;
        self.h_over_mean_d = geo.h_over_mean_d;
        self.h_over_max_d = geo.h_over_max_d;
        self.width_over_h = geo.width_over_h;
    }

    /// Human-readable report lines.
    pub fn terminal_lines(&self) -> Vec<String> {
        let mut v = vec![format!(
            "{}: {} steps (t = {:.3}), {:.2} s wall, {:.3e} particle-steps/s on {} thread{}",
            self.command,
            self.steps,
            self.simulated_time,
            self.wall_s,
            self.particle_steps_per_s,
            self.threads,
            if self.threads == 1 { "" } else { "s" }
        )];
        v.push(format!("  physics: {}", self.physics));
        v.push(format!("  dt = {:.4e} ({}; stability limit {:.4e})", self.dt, self.dt_reason, self.dt_stability_limit));
        if let Some(settle) = self.settle_dt {
            v.push(format!(
                "  settling at up to dt = {settle:.4e} ({:.3} x dt, less where the contact network's stability limit needs it) once the kinetic energy fell below equilibrium.settle_kinetic_energy",
                settle / self.dt
            ));
        }
        v.push(format!(
            "  layer: {} mobile + {} fixed grains, h = {:.3} = {:.2} <D> = {:.2} Dmax, W = {:.3} = {:.2} h",
            self.n_grains, self.n_fixed, self.h, self.h_over_mean_d, self.h_over_max_d, self.width, self.width_over_h
        ));
        if let Some(c) = &self.criteria {
            let e = &self.scene.equilibrium;
            let mark = |ok: bool| if ok { "ok" } else { "NOT MET" };
            v.push(format!(
                "  criteria ({}): 1 contacts changed {} [{}] | 2 sliding {} [{}] | 3 bottom force rel. error {:.2e} (tol {:.0e}) [{}] | 4 min contacts {} [{}] | 5 KE/grain {:.2e} <m>g<D> (tol {:.0e}) [{}]",
                if c.all_hold { "all hold" } else { "not all hold" },
                c.contacts_changed,
                mark(c.contacts_changed == 0),
                c.sliding_contacts,
                mark(c.sliding_contacts == 0),
                c.bottom_force_rel_error,
                e.bottom_force_tol,
                mark(c.bottom_force_rel_error <= e.bottom_force_tol),
                c.min_contacts,
                mark(c.min_contacts >= e.min_contacts),
                c.kinetic_energy_per_grain,
                e.kinetic_energy_tol,
                mark(c.kinetic_energy_per_grain <= e.kinetic_energy_tol),
            ));
        }
        if let Some(f) = &self.fabric {
            let (c, w) = (&f.contacts, &f.force_weighted);
            v.push(format!(
                "  fabric of {} contacts: F_xx {:.4} F_xz {:+.4} F_zz {:.4}, anisotropy {:.4} at {:+.1} deg from z towards +x; force-weighted: anisotropy {:.4} at {:+.1} deg",
                c.contacts, c.f_xx, c.f_xz, c.f_zz, c.anisotropy, c.angle_deg, w.anisotropy, w.angle_deg
            ));
        }
        v.push(format!(
            "  neighbours: {} rebuilds, one every {:.0} steps; {} Morton sorts; {} listed pairs; time force {:.2} s, neighbour {:.2} s, integrate {:.2} s",
            self.neighbor.rebuilds,
            self.neighbor.mean_rebuild_interval_steps,
            self.neighbor.morton_sorts,
            self.neighbor.listed_pairs,
            self.stage_seconds.force,
            self.stage_seconds.neighbor,
            self.stage_seconds.integrate
        ));
        v
    }
}

/// Writes any serialisable value as pretty JSON, atomically.
pub fn write_json<T: Serialize>(path: &Path, value: &T) -> std::io::Result<()> {
    let mut text = serde_json::to_string_pretty(value).map_err(std::io::Error::other)?;
    text.push('\n');
    crate::io::atomic::write_atomic(path, text.as_bytes())
}

/// What a finished run was, for [`summarize`].
pub struct RunFacts<'a> {
    /// The command that ran: the subcommand and its main arguments.
    pub command: &'a str,
    /// Steps of this run.
    pub steps: u64,
    /// Wall-clock seconds of this run.
    pub wall_s: f64,
    /// CPU seconds of the process (user + system, all threads), where known.
    pub cpu_s: Option<f64>,
    /// Worker threads of the run.
    pub threads: usize,
    /// The equilibrium criteria at the last test, for runs to equilibrium.
    pub criteria: Option<Criteria>,
    /// The build and invocation, recorded as is.
    pub provenance: &'a Provenance,
}

/// The summary of a layer after a run.
pub fn summarize(layer: &crate::protocol::Layer, facts: RunFacts) -> RunSummary {
    let scene = &layer.scene;
    crate::with_world!(&layer.world, w => {
        let g = w.grains();
        let n_fixed = (0..g.len()).filter(|&k| g.is_fixed(k)).count();
        let geo = LayerGeometry::measure(g, w.width(), scene.mean_diameter(), 2.0 * scene.grains.r_max);
        let total_weight = w.mobile_weight();
        let c = w.counters();
        let mut s = RunSummary {
            command: facts.command.to_string(),
            version: env!("CARGO_PKG_VERSION").to_string(),
            provenance: facts.provenance.clone(),
            seed: layer.seed,
            n_grains: g.len() - n_fixed,
            n_fixed,
            steps: facts.steps,
            total_steps: w.step_count(),
            simulated_time: w.time(),
            dt: w.dt(),
            dt_reason: w.time_step().to_string(),
            dt_stability_limit: w.time_step().limit,
            settle_dt: scene.settling_steps().filter(|_| facts.criteria.is_some()).map(|(t, f)| t.scaled(f).dt),
            wall_s: facts.wall_s,
            cpu_s: facts.cpu_s,
            particle_steps_per_s: g.len() as f64 * facts.steps as f64 / facts.wall_s.max(1e-12),
            threads: facts.threads,
            physics: layer.world.physics().to_string(),
            h: 0.0,
            h_over_mean_d: 0.0,
            h_over_max_d: 0.0,
            width: w.width(),
            width_over_h: 0.0,
            bottom_force: w.bottom_force(),
            total_weight,
            criteria: facts.criteria,
            fabric: fabric(&w.contacts()),
            neighbor: NeighborReport {
                rebuilds: c.rebuilds,
                mean_rebuild_interval_steps: w.step_count() as f64 / c.rebuilds.max(1) as f64,
                morton_sorts: c.sorts,
                skin: w.dynamics().skin,
                listed_pairs: w.listed_pairs(),
            },
            stage_seconds: StageSeconds {
                force: c.t_force.as_secs_f64(),
                neighbor: c.t_neighbor.as_secs_f64(),
                integrate: c.t_integrate.as_secs_f64(),
            },
            units: Units::of(scene),
            scene: scene.clone(),
        };
        s.set_geometry(&geo);
        s
    })
}
