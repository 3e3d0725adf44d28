//! Every config field pushed through extreme values: either a named error, or a world
//! that steps (huge actions, far sub-goals and offsets included) with only finite
//! observations, rewards and metrics.

use crowdsim::{
    Batch, ConfigValue, SceneConfig, SimError, Stream, Vec2, World, EVENT_RESET, LASER_LEN, OPTION_VALUES, VECTOR_LEN,
};
use proptest::prelude::*;

const EXTREMES: [f64; 19] = [
    0.0,
    -0.0,
    5e-324,
    1e-310,
    1e-300,
    1e-3,
    0.5,
    1.0,
    3.0,
    1e4,
    1e6,
    4e9,
    1e300,
    f64::MAX,
    -1.0,
    -1e300,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// The error must name `field` (or, for a rule between fields, one it takes part in).
fn assert_named(e: &SimError, field: &str) {
    let named = e.field().unwrap_or("");
    let related = match field {
        "dt" | "size" => ["time_limit", "min_robot_travel", "humans"].contains(&named),
        "humans" => named == "inner_humans",
        _ => false,
    };
    let too_dense = matches!(e, SimError::TooDense { .. });
    assert!(named == field || related || too_dense, "setting {field} gave an error naming {named}: {e}");
}

/// Steps the world and a two-env batch of `config` a few times with hostile per-step
/// input, asserting every output is finite.
fn exercise(config: &SceneConfig, label: &str) {
    let mut world = match World::new(config.clone(), Stream::Val, 1) {
        Ok(w) => w,
        Err(e) => {
            assert!(matches!(e, SimError::TooDense { .. }), "{label}: {e}");
            return;
        }
    };
    // Without humans in the world (none at all, or all absent) distances are infinite.
    let nobody_here = |w: &World| w.human_presence().iter().all(|p| !p.is_present());
    let mut anybody_was_here = false;
    let (mut laser, mut vector) = (vec![0.0f32; LASER_LEN], [0.0f32; VECTOR_LEN]);
    let actions = [Vec2::new(1.0, 0.0), Vec2::new(1e200, 1e200), Vec2::new(-f64::MAX, 3.0), Vec2::zeros()];
    for (k, &action) in actions.iter().enumerate() {
        if world.outcome().is_done() {
            break;
        }
        match k {
            1 => assert!(world.set_subgoal(Vec2::new(1e200, 0.0)).is_err(), "{label}"),
            2 => {
                let p = world.set_subgoal_offset(Vec2::new(1e300, -1e300)).unwrap();
                assert!(p.x.is_finite() && p.y.is_finite(), "{label}: {p:?}");
            }
            3 => world.set_subgoal(Vec2::new(-1e6, 1e6)).unwrap(),
            _ => {}
        }
        let r = world.step(action).unwrap();
        let no_humans = nobody_here(&world);
        anybody_was_here |= !no_humans;
        assert!(r.reward.is_finite(), "{label}: reward {}", r.reward);
        assert!(r.d_min.is_finite() || (no_humans && r.d_min == f64::INFINITY), "{label}: d_min {}", r.d_min);
        if let Some(o) = r.option {
            let values = [o.unit_goal, o.extra_path, o.close_dist, o.reward];
            assert!(values.iter().all(|x| x.is_finite()), "{label}: {o:?}");
        }
        for target in [world.subgoal(), world.robot_goal(), world.robot_position()] {
            world.observe(target, &mut laser, &mut vector).unwrap();
            assert!(laser.iter().chain(&vector).all(|x| x.is_finite()), "{label}: observation");
        }
        let mut metrics = [0.0; 7];
        world.metrics().write(&mut metrics);
        for (i, m) in metrics.iter().enumerate() {
            // Index 5 is the minimum distance, infinite by definition without humans.
            assert!(m.is_finite() || (i == 5 && !anybody_was_here), "{label}: metric {i} = {m}");
        }
    }

    let mut batch = match Batch::new(config.clone(), Stream::Val, 1, 2) {
        Ok(b) => b,
        Err(e) => {
            // Seed 2 may be too dense where seed 1 was not.
            assert!(matches!(e, SimError::TooDense { .. }), "{label}: {e}");
            return;
        }
    };
    let flat = [1e30f32, -1e30, f32::MAX, f32::MAX];
    for _ in 0..3 {
        let mut actions = flat;
        batch.local_to_world(&mut actions).unwrap();
        match batch.step(&actions) {
            Ok(()) => {}
            // An autoreset lays out the batch's next seed, which may be too dense too.
            Err(SimError::TooDense { .. }) => return,
            Err(e) => panic!("{label}: {e}"),
        }
        let outputs = batch.laser().iter().chain(batch.vector()).chain(batch.rewards());
        assert!(outputs.copied().all(f32::is_finite), "{label}: batch outputs");
        for (i, done) in batch.option_done().iter().enumerate() {
            if *done {
                let o = &batch.option_values()[i * OPTION_VALUES..(i + 1) * OPTION_VALUES];
                assert!(o.iter().all(|x| x.is_finite()), "{label}: {o:?}");
            }
        }
        let live: Vec<bool> = batch.events().iter().map(|&e| e != EVENT_RESET).collect();
        assert!(batch.set_subgoals(&[1e200, 0.0, 0.0, 1e200], None).is_err());
        batch.set_subgoal_offsets(&[f32::MAX, -f32::MAX, 0.0, f32::MAX], Some(&live)).unwrap();
        let mut states = vec![0.0; 2 * 9];
        batch.write_robot_states(&mut states).unwrap();
        assert!(states.iter().all(|x| x.is_finite()), "{label}: {states:?}");
    }
}

#[test]
fn every_field_at_every_extreme() {
    for scene in ["circle", "square", "concentric", "squeeze"] {
        for &field in SceneConfig::FIELDS.iter().filter(|&&f| f != "scene") {
            let mut values: Vec<ConfigValue> = EXTREMES.iter().map(|&x| ConfigValue::Number(x)).collect();
            values.extend([ConfigValue::Bool(true), ConfigValue::Bool(false), ConfigValue::Auto]);
            for value in values {
                let mut config = SceneConfig::new(scene).unwrap();
                let label = format!("{scene} {field} = {value:?}");
                if let Err(e) = config.set(field, value) {
                    assert_named(&e, field);
                    continue;
                }
                if let Err(e) = config.validate() {
                    assert_named(&e, field);
                    assert!(matches!(e, SimError::InvalidField { .. }), "{label}: {e}");
                    continue;
                }
                exercise(&config, &label);
            }
        }
    }
}

/// The `[lo, hi]` of a range's text (`in [a, b]`, `in (a, b]`, `0 or in [a, b]`, ...).
fn bounds(text: &str) -> Option<(f64, f64, bool)> {
    let open = text.find(['[', '('])?;
    let close = text.find(']')?;
    let (lo, hi) = text[open + 1..close].split_once(", ")?;
    Some((lo.trim().parse().ok()?, hi.trim().parse().ok()?, text.as_bytes()[open] == b'('))
}

fn with_bounds_of(field: &str) -> (f64, f64) {
    let (_, text) = SceneConfig::RANGES.iter().find(|(name, _)| *name == field).unwrap();
    let (lo, hi, open) = bounds(text).unwrap_or_else(|| panic!("{field}: {text}"));
    (if open { lo + f64::from_bits(1).max(lo * 1e-12) } else { lo }, hi)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Every number at a random end of its range at once: the ranges alone keep the
    /// arithmetic finite (counts kept small so that layouts stay quick).
    #[test]
    fn all_fields_at_their_bounds_together(
        picks in prop::collection::vec(0usize..3, SceneConfig::FIELDS.len()),
        scene in prop::sample::select(vec!["circle", "square", "concentric", "squeeze"]),
        flags in prop::collection::vec(any::<bool>(), 3),
    ) {
        let mut config = SceneConfig::new(scene).unwrap();
        for (i, &field) in SceneConfig::FIELDS[1..].iter().enumerate() {
            let value = match field {
                "robot_visible" | "orca_protection" | "orca_margin_scales_with_speed" | "human_regoal" => {
                    ConfigValue::Bool(flags[i % 3])
                }
                "human_v_pref_max" | "human_radius_max" if picks[i] == 0 => ConfigValue::Auto,
                "humans" => ConfigValue::Number([0.0, 3.0, 12.0][picks[i]]),
                "inner_humans" | "humans_min" | "min_robot_travel" | "time_limit" if picks[i] == 0 => ConfigValue::Auto,
                "inner_humans" | "humans_min" => ConfigValue::Number(picks[i] as f64),
                "max_tries" => ConfigValue::Number([1.0, 50.0, 300.0][picks[i]]),
                _ => {
                    let (lo, hi) = with_bounds_of(field);
                    ConfigValue::Number([lo, hi, (0.5 * (lo + hi)).floor()][picks[i]])
                }
            };
            config.set(field, value).unwrap();
        }
        match config.validate() {
            Err(e) => prop_assert!(matches!(e, SimError::InvalidField { .. }), "{}", e),
            Ok(()) => exercise(&config, &format!("{config:?}")),
        }
    }
}
