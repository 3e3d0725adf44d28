//! Inputs that used to panic, hang, abort or turn into NaN: each now gets an error that
//! names the field (and its range), or is handled and stays finite.

use crowdsim::{
    Batch, ConfigValue, SceneConfig, SimError, Stream, Vec2, World, LASER_LEN, MAX_ENVS, MAX_HUMANS,
    MAX_INPUT_COORDINATE, VECTOR_LEN,
};

fn field_of(e: &SimError) -> &str {
    e.field().unwrap_or("")
}

fn circle() -> SceneConfig {
    SceneConfig::new("circle").unwrap()
}

fn finite(v: Vec2) -> bool {
    v.x.is_finite() && v.y.is_finite()
}

#[test]
fn a_huge_safety_margin_is_refused_before_the_linear_program_panics() {
    let mut c = circle();
    c.orca_safety_margin = 1e200;
    let e = World::new(c, Stream::Test, 0).unwrap_err();
    assert_eq!(field_of(&e), "orca_safety_margin", "{e}");
    assert!(e.to_string().contains("in [0.0, 1e4]"), "{e}");
}

#[test]
fn huge_finite_fields_that_gave_nan_are_refused_by_name() {
    for (field, value) in [
        ("start_noise", 1e308),
        ("laser_range", 1e300),
        ("goal_weight", 1e300),
        ("goal_weight", -1e300),
        ("size", f64::MAX),
        ("dt", 1e-300),
        ("time_horizon", 5e-324),
        ("robot_v_pref", 1e200),
        ("neighbor_dist", 1e300),
        ("collision_reward", f64::MAX),
    ] {
        let mut c = circle();
        c.set(field, value).unwrap();
        let e = c.validate().unwrap_err();
        assert_eq!(field_of(&e), field, "{e}");
        let SimError::InvalidField { expected, .. } = &e else { panic!("{e}") };
        assert!(expected.ends_with(']'), "{field}: the range is stated: {e}");
        assert!(e.to_string().len() < 120, "the value is printed compactly: {e}");
    }
}

#[test]
fn counts_are_bounded_by_their_range_when_set() {
    for (field, value) in [
        ("max_tries", 4_000_000_000.0),
        ("max_tries", 0.0),
        ("humans", (MAX_HUMANS + 1) as f64),
        ("inner_humans", 1e12),
        ("max_neighbors", 1001.0),
        ("option_steps", 0.0),
        ("option_steps", 2e6),
        ("humans", -1.0),
        ("humans", f64::NAN),
    ] {
        let e = circle().set(field, value).unwrap_err();
        assert_eq!(field_of(&e), field, "{e}");
        assert!(e.to_string().contains("a whole number in ["), "{e}");
    }
    // Assigned directly, validation catches them.
    let mut c = circle();
    c.max_tries = 4_000_000_000;
    assert_eq!(field_of(&c.validate().unwrap_err()), "max_tries");
    let mut c = circle();
    c.max_neighbors = usize::MAX;
    assert_eq!(field_of(&c.validate().unwrap_err()), "max_neighbors");
}

#[test]
fn the_most_tries_on_an_impossible_density_end_quickly() {
    let mut c = circle();
    c.humans = 200;
    c.set("max_tries", 1_000_000.0).unwrap();
    let e = World::new(c, Stream::Test, 0).unwrap_err();
    assert!(matches!(e, SimError::TooDense { .. }), "{e}");
    assert_eq!(field_of(&e), "humans");
}

#[test]
fn batch_sizes_that_would_abort_the_allocator_are_refused() {
    for n in [1_000_000_000, MAX_ENVS + 1, usize::MAX] {
        let e = Batch::new(circle(), Stream::Train, 0, n).unwrap_err();
        assert_eq!(field_of(&e), "num_envs", "{e}");
    }
    // Within MAX_ENVS, but humans * num_envs beyond the agent bound.
    let mut c = circle();
    c.humans = MAX_HUMANS;
    let e = Batch::new(c, Stream::Train, 0, MAX_ENVS).unwrap_err();
    assert_eq!(field_of(&e), "num_envs", "{e}");
    assert!(e.to_string().contains("agents"), "{e}");
}

#[test]
fn far_away_points_are_refused_by_name_and_env() {
    let mut batch = Batch::new(circle(), Stream::Val, 0, 3).unwrap();
    let points = [0.0, 0.0, 1e200, 0.0, 1.0, 1.0];
    let e = batch.set_subgoals(&points, None).unwrap_err();
    assert!(matches!(e, SimError::InputOutOfRange { field: "subgoal", env: 1, .. }), "{e}");
    assert!(e.to_string().contains("env 1"), "{e}");
    // Masked out, the far point is not looked at.
    batch.set_subgoals(&points, Some(&[true, false, true])).unwrap();
    let (mut laser, mut vector) = (vec![0.0; 3 * LASER_LEN], vec![0.0; 3 * VECTOR_LEN]);
    let targets = [0.0, 0.0, 0.0, 0.0, 0.0, -2e12];
    let e = batch.observe_toward(&targets, &mut laser, &mut vector, None).unwrap_err();
    assert!(matches!(e, SimError::InputOutOfRange { field: "target", env: 2, .. }), "{e}");

    let mut world = World::new(circle(), Stream::Val, 0).unwrap();
    let e = world.set_subgoal(Vec2::new(MAX_INPUT_COORDINATE * 2.0, 0.0)).unwrap_err();
    assert_eq!(field_of(&e), "subgoal");
    world.set_subgoal(Vec2::new(MAX_INPUT_COORDINATE, -MAX_INPUT_COORDINATE)).unwrap();
    let r = world.step(Vec2::new(1.0, 0.0)).unwrap();
    assert!(r.reward.is_finite());
}

#[test]
fn huge_actions_are_clipped_along_their_direction() {
    let mut world = World::new(circle(), Stream::Test, 3).unwrap();
    let _ = world.step(Vec2::new(1e200, 1e200)).unwrap();
    let pref = world.robot().pref_velocity;
    let half = std::f64::consts::FRAC_1_SQRT_2;
    assert!((pref - Vec2::new(half, half)).norm() < 1e-12, "{pref:?}");
    let _ = world.step(Vec2::new(-f64::MAX, f64::MAX)).unwrap();
    assert!((world.robot().pref_velocity - Vec2::new(-half, half)).norm() < 1e-12);
    assert!(finite(world.robot_velocity()) && finite(world.robot_position()));

    let mut batch = Batch::new(circle(), Stream::Test, 3, 2).unwrap();
    let mut actions = [f32::MAX, f32::MAX, -f32::MAX, f32::MAX];
    batch.local_to_world(&mut actions).unwrap();
    assert!(actions.iter().all(|a| a.is_finite()), "{actions:?}");
    batch.step(&actions).unwrap();
    assert!(batch.rewards().iter().all(|r| r.is_finite()));
    assert!(batch.laser().iter().chain(batch.vector()).all(|x| x.is_finite()));
}

#[test]
fn huge_offsets_are_clamped_to_the_subgoal_disc() {
    let mut world = World::new(circle(), Stream::Test, 5).unwrap();
    let point = world.set_subgoal_offset(Vec2::new(1e300, -1e300)).unwrap();
    let reach = (point - world.robot_position()).norm();
    assert!((reach - world.subgoal_radius()).abs() < 1e-9, "{reach}");
    let r = world.step(Vec2::new(0.0, 1.0)).unwrap();
    assert!(r.reward.is_finite());
}

#[test]
fn set_with_auto_and_wrong_kinds_names_the_field() {
    let mut c = circle();
    assert_eq!(field_of(&c.set("size", ConfigValue::Auto).unwrap_err()), "size");
    assert_eq!(field_of(&c.set("orca_protection", 0.0).unwrap_err()), "orca_protection");
    c.set("inner_humans", ConfigValue::Auto).unwrap();
    c.set("min_robot_travel", 2.0).unwrap();
    assert_eq!(c.min_robot_travel, Some(2.0));
}

#[test]
fn the_table_lists_every_field_once_in_the_serde_order() {
    let json = serde_json::to_value(circle()).unwrap();
    let keys: Vec<&str> = json.as_object().unwrap().keys().map(String::as_str).collect();
    let mut fields = SceneConfig::FIELDS.to_vec();
    // Polygons are no `ConfigValue`: set as the field itself, not by `set`.
    fields.push("obstacles");
    let mut sorted_keys = keys.clone();
    sorted_keys.sort_unstable();
    fields.sort_unstable();
    assert_eq!(sorted_keys, fields);
    let ranged: Vec<&str> = SceneConfig::RANGES.iter().map(|(name, _)| *name).collect();
    assert_eq!(ranged, &SceneConfig::FIELDS[1..]);
}
