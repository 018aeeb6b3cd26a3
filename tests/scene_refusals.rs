//! Every refusal of a scene names its key in a one-line `key: reason` message; the presets
//! are the paper's; the commented TOML printer round-trips every preset exactly and comments
//! every field.

use granresp::scene::{PRESETS, SCENE_VERSION, Scene, SceneError};
use std::f64::consts::PI;

/// The refusal of a TOML scene, checked to be one line that starts with `key: `.
fn refusal(text: &str, key: &str) -> SceneError {
    let err = match Scene::from_toml(text) {
        Ok(params) => {
            panic!("accepted a scene that must be refused for `{key}`:\n{text}\n{:?}", params.scene)
        }
        Err(e) => e,
    };
    let msg = err.to_string();
    assert!(!msg.contains('\n') && !msg.contains('\r'), "message is not one line: {msg:?}");
    assert_eq!(err.key, key, "wrong key in {msg:?}");
    assert!(msg.starts_with(&format!("{key}: ")), "message does not start with the key: {msg:?}");
    assert!(msg.len() > key.len() + 4, "no reason in {msg:?}");
    err
}

/// The refusal of an in-memory scene by `validate`, and of the same scene printed and read back.
fn refused(scene: &Scene, key: &str) -> SceneError {
    let err = scene.validate().expect_err(&format!("validate accepted a scene bad in `{key}`"));
    let msg = err.to_string();
    assert!(!msg.contains('\n'), "message is not one line: {msg:?}");
    assert_eq!(err.key, key, "wrong key in {msg:?}");
    assert!(msg.starts_with(&format!("{key}: ")), "{msg:?}");
    let via_toml = refusal(&scene.to_commented_toml("bad"), key);
    assert_eq!(via_toml, err, "from_toml and validate disagree");
    err
}

fn with(f: impl FnOnce(&mut Scene)) -> Scene {
    let mut s = Scene::default();
    f(&mut s);
    s
}

#[test]
fn default_and_presets_are_valid() {
    Scene::default().validate().unwrap();
    for (name, _) in PRESETS {
        Scene::preset(name).unwrap().validate().unwrap();
    }
}

#[test]
fn kn_negative_nan_infinite_and_zero_are_refused() {
    for kn in [-1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY, 0.0] {
        let err = refused(&with(|s| s.contact.kn = kn), "contact.kn");
        assert!(err.reason.contains("> 0"), "{err}");
    }
    // The same from hand-written TOML, with the TOML spellings of the special values.
    for v in ["-1000.0", "nan", "inf", "-inf", "+inf", "-5"] {
        refusal(&format!("version = 1\n[contact]\nkn = {v}\n"), "contact.kn");
    }
}

#[test]
fn kt_negative_is_refused() {
    refused(&with(|s| s.contact.kt = -750.0), "contact.kt");
    refusal("version = 1\n[contact]\nkt = -1\n", "contact.kt");
    // kt = 0 with friction cannot be a frictional contact; without friction it is fine.
    refused(&with(|s| s.contact.kt = 0.0), "contact.kt");
    with(|s| {
        s.contact.kt = 0.0;
        s.contact.mu = 0.0;
    })
    .validate()
    .unwrap();
}

#[test]
fn r_max_below_r_min_is_refused() {
    let err = refused(
        &with(|s| {
            s.grains.r_min = 0.5;
            s.grains.r_max = 0.4;
        }),
        "grains.r_max",
    );
    assert!(err.reason.contains("0.4") && err.reason.contains("0.5"), "{err}");
    refusal("version = 1\n[grains]\nr_min = 0.5\nr_max = 0.25\n", "grains.r_max");
    // Monodisperse is allowed.
    with(|s| {
        s.grains.r_min = 0.5;
        s.grains.r_max = 0.5;
    })
    .validate()
    .unwrap();
}

#[test]
fn negative_mu_is_refused() {
    refused(&with(|s| s.contact.mu = -0.1), "contact.mu");
    refusal("version = 1\n[contact]\nmu = -0.5\n", "contact.mu");
    refused(&with(|s| s.contact.mu = f64::NAN), "contact.mu");
}

#[test]
fn zero_grains_are_refused() {
    let err = refused(&with(|s| s.layer.n_rows = 0), "layer.n_rows");
    assert!(err.reason.contains("N = 0"), "{err}");
    let err = refused(&with(|s| s.layer.n_cols = 0), "layer.n_cols");
    assert!(err.reason.contains("N = 0"), "{err}");
    refusal("version = 1\n[layer]\nn_rows = 0\n", "layer.n_rows");
    refusal("version = 1\n[layer]\nn_cols = 0\n", "layer.n_cols");
}

#[test]
fn width_below_two_largest_grains_plus_skin_is_refused() {
    let base = Scene::default();
    let min_width = 4.0 * base.grains.r_max + base.numerics.skin;
    // Explicit width.
    let err = refused(&with(|s| s.layer.width = 0.99 * min_width), "layer.width");
    assert!(err.reason.contains("skin"), "{err}");
    refusal(&format!("version = 1\n[layer]\nwidth = {:?}\n", 0.99 * min_width), "layer.width");
    with(|s| s.layer.width = 1.01 * min_width).validate().unwrap();
    // Automatic width n_cols * 2 Rmax: one column is too narrow, two plus a skin... no (4 Rmax < 4 Rmax + skin).
    refused(&with(|s| s.layer.n_cols = 2), "layer.width");
    with(|s| s.layer.n_cols = 3).validate().unwrap();
    // A larger skin needs a wider layer.
    refused(
        &with(|s| {
            s.layer.width = 3.0;
            s.numerics.skin = 0.5;
        }),
        "layer.width",
    );
    refused(&with(|s| s.layer.width = -1.0), "layer.width");
}

/// The stability limit, computed from the formula of the doc comment of `TimeStep::choose`:
/// normal mode `omega_n^2 = kn / m_eff` with damping ratio `zeta`; tangential-rotational mode
/// (when `mu > 0` and `kt > 0`) `omega_t^2 = 3 kt / m_eff` with damping ratio
/// `gt / (2 sqrt(kt m_eff / 3))`; `m_eff = m_min / 2`, `m_min = rho pi Rmin^2`; the limit of a
/// mode is `2 (sqrt(1 + 4 zeta^2) - 2 zeta) / omega` (the integrator's, checked against the
/// engine in `tests/stability_limit.rs`), and the scene's is the smallest.
fn stability_limit(s: &Scene) -> f64 {
    let c = &s.contact;
    let m_min = s.grains.density * PI * s.grains.r_min * s.grains.r_min;
    let m_eff = m_min / 2.0;
    let mode_limit = |omega: f64, zeta: f64| 2.0 * ((1.0 + 4.0 * zeta * zeta).sqrt() - 2.0 * zeta) / omega;
    let normal = mode_limit((c.kn / m_eff).sqrt(), c.zeta);
    if c.mu > 0.0 && c.kt > 0.0 {
        let zeta_t = c.gt / (2.0 * (c.kt * m_eff / 3.0).sqrt());
        normal.min(mode_limit((3.0 * c.kt / m_eff).sqrt(), zeta_t))
    } else {
        normal
    }
}

#[test]
fn dt_above_the_stability_limit_is_refused_and_just_below_passes() {
    let cases: Vec<(&str, Scene)> = vec![
        ("paper values (normal mode limits)", Scene::default()),
        ("frictionless", with(|s| s.contact.mu = 0.0)),
        ("stiff tangential spring (tangential mode limits)", with(|s| s.contact.kt = 5000.0)),
        (
            "tangential damping",
            with(|s| {
                s.contact.kt = 5000.0;
                s.contact.gt = 3.0;
            }),
        ),
        ("undamped", with(|s| s.contact.zeta = 0.0)),
        (
            "other grains",
            with(|s| {
                s.grains.r_min = 0.1;
                s.grains.r_max = 0.3;
                s.grains.density = 2.5;
                s.contact.kn = 1e5;
                s.contact.zeta = 0.3;
            }),
        ),
    ];
    for (what, base) in cases {
        let limit = stability_limit(&base);
        assert!(limit.is_finite() && limit > 0.0, "{what}");
        let ts = base.validate().unwrap().dynamics.time_step;
        assert!((ts.limit - limit).abs() <= 1e-12 * limit, "{what}: engine limit {} vs {limit}", ts.limit);
        // Just below the limit, the layer's dt is valid; at the default factor 4 the response
        // runs would step above the limit, so they keep the layer's step.
        let below = with(|s| {
            *s = base.clone();
            s.numerics.dt = limit * (1.0 - 1e-9);
        });
        below.validate().unwrap_or_else(|e| panic!("{what}: dt just below the limit refused: {e}"));
        assert_eq!(below.response_time_step_factor(), 1.0, "{what}");
        assert_eq!(below.response_scene().numerics.dt, below.numerics.dt, "{what}");
        let back = Scene::from_toml(&below.to_commented_toml(what)).unwrap().scene;
        assert_eq!(back.numerics.dt, below.numerics.dt);
        let above = with(|s| {
            *s = base.clone();
            s.numerics.dt = limit * (1.0 + 1e-9);
        });
        let err = refused(&above, "numerics.dt");
        assert!(err.reason.contains("stability limit"), "{what}: {err}");
    }
}

#[test]
fn too_few_steps_per_contact_is_refused_naming_that_key() {
    // Automatic dt = t_c / steps_per_contact; t_c = pi / omega is above the limit 2 (sqrt(2)-1)/omega.
    refused(&with(|s| s.numerics.steps_per_contact = 1.0), "numerics.steps_per_contact");
    refused(&with(|s| s.numerics.steps_per_contact = 0.0), "numerics.steps_per_contact");
    refused(&with(|s| s.numerics.dt = -1e-3), "numerics.dt");
}

#[test]
fn unknown_keys_are_refused_naming_section_key_and_line() {
    let err = refusal("version = 1\n\n[contact]\nkn = 1000.0\nkk = 3\n", "contact.kk");
    assert!(err.reason.contains("line 5"), "{err}");
    assert!(err.reason.contains("unknown"), "{err}");
    assert!(err.reason.contains("kn") && err.reason.contains("kt"), "known keys listed: {err}");
    // Dotted and inline spellings of the same key.
    refusal("version = 1\ncontact.kk = 3\n", "contact.kk");
    refusal("version = 1\ncontact = { kn = 10.0, kk = 3 }\n", "contact.kk");
    // An unknown section, an unknown top-level key, and a key misplaced in another section.
    let err = refusal("version = 1\n[contacts]\nkn = 3.0\n", "contacts");
    assert!(err.reason.contains("line 2"), "{err}");
    refusal("version = 1\nseed = 3\n", "seed");
    let err = refusal("version = 1\n[grains]\nkn = 3.0\n", "grains.kn");
    assert!(err.reason.contains("[grains]"), "{err}");
}

#[test]
fn wrong_types_are_refused_naming_the_key() {
    let err = refusal("version = 1\n[contact]\nkn = \"stiff\"\n", "contact.kn");
    assert!(err.reason.contains("line 3"), "{err}");
    refusal("version = 1\n[layer]\nn_rows = 2.5\n", "layer.n_rows");
    refusal("version = 1\n[layer]\nn_rows = -3\n", "layer.n_rows");
    refusal("version = 1\n[contact]\nlimit_damping = 1\n", "contact.limit_damping");
    refusal("version = 1\ncontact = 3\n", "contact");
    refusal("version = 1\n[equilibrium]\nmax_steps = [1, 2]\n", "equilibrium.max_steps");
    // Integers are accepted where a float is expected.
    let s = Scene::from_toml("version = 1\n[contact]\nkn = 2000\n").unwrap().scene;
    assert_eq!(s.contact.kn, 2000.0);
}

#[test]
fn wrong_or_missing_version_is_refused() {
    let err = refusal("version = 2\n", "version");
    assert!(err.reason.contains('2') && err.reason.contains(&SCENE_VERSION.to_string()), "{err}");
    refusal("version = 0\n", "version");
    refusal("version = \"1\"\n", "version");
    let err = refusal("[contact]\nkn = 1000.0\n", "version");
    assert!(err.reason.contains("version = 1"), "{err}");
    refusal("", "version");
    let s = with(|s| s.version = SCENE_VERSION + 1);
    refusal(&s.to_commented_toml("future"), "version");
}

#[test]
fn syntax_errors_give_one_line_naming_the_line() {
    let err = refusal("version = 1\n[contact]\nkn = = 3\n", "line 3");
    assert!(!err.reason.is_empty());
    let err = refusal("version = 1\n[contact\n", "line 2");
    assert!(err.reason.contains("[contact"), "the offending text is quoted: {err}");
    // A key given twice.
    let err = refusal("version = 1\n[contact]\nkn = 1.0\nkn = 2.0\n", "line 4");
    assert!(err.reason.contains("kn = 2.0"), "the offending text is quoted: {err}");
}

#[test]
fn paper_1600_preset_has_the_paper_values() {
    let s = Scene::preset("paper-1600").unwrap();
    assert_eq!(s.layer.n_rows, 20);
    assert_eq!(s.layer.n_cols, 80);
    assert_eq!(s.n_mobile(), 1600);
    assert_eq!(s.contact.kn, 1000.0);
    assert_eq!(s.contact.kt, 750.0);
    assert_eq!(s.contact.mu, 0.5);
    assert_eq!(s.contact.zeta, 1.0);
    assert_eq!(s.grains.r_min, 1.0 / 3.0);
    assert_eq!(s.grains.r_max, 2.0 / 3.0);
    assert_eq!(s.grains.density, 1.0);
    assert_eq!(s.gravity.g, 1.0);
    assert_eq!(s.overload.f0, 5.0);
    assert_eq!(s.overload.ramp_steps, 10_000);
    assert_eq!(s.equilibrium.check_interval, 100);
    assert_eq!(s.equilibrium.bottom_force_tol, 1e-4);
    assert!((s.mean_diameter() - 1.0).abs() < 1e-15);
    assert!((s.mean_weight() - 7.0 * PI / 27.0).abs() < 1e-14);
    // W = 4 n_rows * 2 Rmax.
    assert!((s.width() - 80.0 * 2.0 * (2.0 / 3.0)).abs() < 1e-12);
}

#[test]
fn every_preset_is_n_rows_by_4_n_rows() {
    for (name, rows) in PRESETS {
        let s = Scene::preset(name).unwrap();
        assert_eq!(s.layer.n_rows, rows);
        assert_eq!(s.layer.n_cols, 4 * rows);
        assert_eq!(format!("paper-{}", s.n_mobile()), name);
    }
    let names: Vec<&str> = PRESETS.iter().map(|p| p.0).collect();
    assert_eq!(names, ["paper-100", "paper-400", "paper-1600", "paper-3600", "paper-6400"]);
    let err = Scene::preset("paper-1000").unwrap_err();
    assert_eq!(err.key, "preset");
    let msg = err.to_string();
    assert!(!msg.contains('\n') && msg.contains("paper-1000") && msg.contains("paper-6400"), "{msg}");
}

#[test]
fn commented_toml_round_trips_every_preset_exactly() {
    for (name, _) in PRESETS {
        let scene = Scene::preset(name).unwrap();
        let text = scene.to_commented_toml(name);
        let back = Scene::from_toml(&text).unwrap_or_else(|e| panic!("{name}: {e}\n{text}")).scene;
        assert_eq!(back, scene, "{name}");
        // Bit-exact, not only ==.
        assert_eq!(back.grains.r_min.to_bits(), scene.grains.r_min.to_bits());
        assert_eq!(back.grains.r_max.to_bits(), scene.grains.r_max.to_bits());
        // Printing is stable.
        assert_eq!(back.to_commented_toml(name), text);
    }
}

#[test]
fn commented_toml_round_trips_awkward_values() {
    let s = with(|s| {
        s.grains.r_min = 0.1 + 0.2;
        s.grains.r_max = 1.0 / 1.1;
        s.contact.kn = 1.0e7;
        s.contact.kt = 2.5e-3;
        s.contact.mu = 0.0;
        s.contact.limit_damping = false;
        s.layer.width = 123.456_789_012_345_67;
        s.layer.v0 = 0.0;
        s.equilibrium.kinetic_energy_tol = 1e-300;
        s.equilibrium.max_steps = u64::MAX;
        s.numerics.sort_every_rebuilds = 0;
        s.numerics.dt = 1e-6;
    });
    s.validate().unwrap();
    let back = Scene::from_toml(&s.to_commented_toml("awkward")).unwrap().scene;
    assert_eq!(back, s);
}

#[test]
fn every_field_is_printed_with_a_comment() {
    for (name, _) in PRESETS {
        let scene = Scene::preset(name).unwrap();
        let text = scene.to_commented_toml(name);
        let plain: toml::Table = toml::from_str(&toml::to_string(&scene).unwrap()).unwrap();
        let mut count = 0;
        for (key, value) in &plain {
            match value {
                toml::Value::Table(section) => {
                    let body = section_body(&text, key);
                    for (field, v) in section {
                        assert!(!v.is_table(), "nested table {key}.{field}");
                        assert_commented(body, field, &format!("{key}.{field}"));
                        count += 1;
                    }
                }
                _ => {
                    assert_commented(section_body(&text, ""), key, key);
                    count += 1;
                }
            }
        }
        assert!(count >= 27, "only {count} fields found");
    }
}

/// The lines of the section `[name]` (the top level for an empty name).
fn section_body<'a>(text: &'a str, name: &str) -> &'a str {
    let start = if name.is_empty() {
        0
    } else {
        let header = format!("\n[{name}]\n");
        text.find(&header).unwrap_or_else(|| panic!("no section [{name}] in\n{text}")) + header.len()
    };
    let rest = &text[start..];
    let end = rest.find("\n[").map_or(rest.len(), |k| k + 1);
    &rest[..end]
}

fn assert_commented(body: &str, field: &str, dotted: &str) {
    let line = body
        .lines()
        .find(|l| l.split('=').next().is_some_and(|k| k.trim() == field))
        .unwrap_or_else(|| panic!("{dotted} is not printed"));
    let comment = line.split_once('#').map(|(_, c)| c.trim()).unwrap_or("");
    assert!(comment.len() >= 5, "{dotted} has no comment: {line:?}");
}

#[test]
fn the_responses_static_solve_threshold_is_refused_unless_positive_and_left_out_at_its_default() {
    for v in [0.0, -1e-5, f64::NAN, f64::INFINITY] {
        refused(&with(|s| s.overload.static_solve_kinetic_energy = v), "overload.static_solve_kinetic_energy");
    }
    // At its default the key is not serialized (scenes and checkpoints keep their bytes); set,
    // it is, and it reads back.
    let plain: toml::Table = toml::from_str(&toml::to_string(&Scene::default()).unwrap()).unwrap();
    assert!(!plain["overload"].as_table().unwrap().contains_key("static_solve_kinetic_energy"), "{plain:?}");
    let s = with(|s| s.overload.static_solve_kinetic_energy = 1e-8);
    let text = toml::to_string(&s).unwrap();
    assert_eq!(Scene::from_toml(&text).unwrap().scene, s);
}

#[test]
fn the_response_time_step_factor_is_refused_out_of_range_or_unstable_and_left_out_at_its_default() {
    for v in [0.0, -2.0, f64::NAN, f64::INFINITY] {
        refused(&with(|s| s.overload.time_step_factor = v), "overload.time_step_factor");
    }
    // The paper's pair limit is t_c / 4.44 (the normal mode at zeta = 1, against t_c of the
    // tangential mode): a response step of t_c / 2 (50 / 25) would be unstable, so the factor
    // is lowered to the largest quarter below 0.8 of the limit, 50 * 0.8 / 4.44 = 9.0 ->
    // 9.0 (t_c / 5.56); the default t_c / 12.5 is kept.
    let fast = with(|s| s.overload.time_step_factor = 25.0);
    assert!(fast.validate().is_ok());
    let ts = fast.validate().unwrap().dynamics.time_step;
    let bound = 0.8 * ts.limit / ts.dt;
    let lowered = fast.response_time_step_factor();
    assert!(lowered <= bound && lowered > bound - 0.25 && (4.0 * lowered).fract() == 0.0, "{lowered} vs {bound}");
    assert_eq!(Scene::default().response_time_step_factor(), 4.0);
    let plain: toml::Table = toml::from_str(&toml::to_string(&Scene::default()).unwrap()).unwrap();
    assert!(!plain["overload"].as_table().unwrap().contains_key("time_step_factor"), "{plain:?}");
    let s = with(|s| s.overload.time_step_factor = 1.0);
    let text = toml::to_string(&s).unwrap();
    assert_eq!(Scene::from_toml(&text).unwrap().scene, s);
}

#[test]
fn the_response_scene_divides_the_protocol_step_counts_and_is_its_own_response_scene() {
    let s = Scene::default();
    let r = s.response_scene();
    assert_eq!(r.numerics.steps_per_contact, 12.5);
    assert_eq!(r.overload.ramp_steps, 2_500);
    assert_eq!(r.equilibrium.check_interval, 25);
    assert_eq!(r.equilibrium.max_steps, 5_000_000);
    assert_eq!(r.overload.time_step_factor, 1.0);
    assert_eq!(r.equilibrium.settle_time_step_factor, 1.0);
    assert_eq!(r.response_scene(), r);
    // Same physical time: dt x steps is kept (the time step of t_c / 12.5 is 4 x that of t_c / 50).
    let dt = |s: &Scene| s.validate().unwrap().dynamics.dt();
    assert!((dt(&r) / dt(&s) - 4.0).abs() < 1e-15);
    // An explicit dt is multiplied; the factor 1 changes nothing.
    let given = with(|s| s.numerics.dt = 1e-4);
    assert_eq!(given.response_scene().numerics.dt, 4e-4);
    let one = with(|s| s.overload.time_step_factor = 1.0);
    assert_eq!(one.response_scene(), one);
}

#[test]
fn the_settling_step_is_refused_out_of_range_lowered_where_unstable_and_left_out_at_1() {
    for v in [0.0, -4.0, f64::NAN, f64::INFINITY] {
        refused(&with(|s| s.equilibrium.settle_time_step_factor = v), "equilibrium.settle_time_step_factor");
    }
    for v in [0.0, -1e-2, f64::NAN] {
        refused(&with(|s| s.equilibrium.settle_kinetic_energy = v), "equilibrium.settle_kinetic_energy");
    }
    // t_c / 2 is above the paper's pair limit t_c / 4.44: the settling factor is lowered like
    // the response runs' one.
    let fast = with(|s| s.equilibrium.settle_time_step_factor = 25.0);
    assert_eq!(
        fast.settle_time_step_factor(),
        with(|s| s.overload.time_step_factor = 25.0).response_time_step_factor()
    );
    assert!(fast.settle_time_step_factor() < 25.0);
    // The default settles at up to 4 dt; the factor 1 (the protocol before) has no settling
    // step.
    let dt = Scene::default().validate().unwrap().dynamics.dt();
    let (fine, factor) = Scene::default().settling_steps().unwrap();
    assert_eq!((fine.dt, factor), (dt, 4.0));
    assert!((fine.scaled(factor).dt / dt - 4.0).abs() < 1e-15);
    let before = with(|s| s.equilibrium.settle_time_step_factor = 1.0);
    assert!(before.settling_steps().is_none());
    // Serialized: the default's key is written, the factor 1 is left out (the scenes and
    // checkpoints of the protocol before keep their bytes), the kinetic energy at its default too.
    let keys = |s: &Scene| -> toml::Table {
        let t: toml::Table = toml::from_str(&toml::to_string(s).unwrap()).unwrap();
        t["equilibrium"].as_table().unwrap().clone()
    };
    assert!(keys(&Scene::default()).contains_key("settle_time_step_factor"));
    assert!(
        !keys(&before).contains_key("settle_time_step_factor") && !keys(&before).contains_key("settle_kinetic_energy")
    );
    let s = with(|s| s.equilibrium.settle_time_step_factor = 3.0);
    assert_eq!(Scene::from_toml(&toml::to_string(&s).unwrap()).unwrap().scene, s);
}
