//! Bad input gives an error that names the field, never a panic.

use crowdsim::{Batch, SceneConfig, SimError, Stream, Vec2, World};

fn field_of(e: &SimError) -> String {
    e.field().unwrap_or("").to_owned()
}

#[test]
fn unknown_scene_and_stream_names() {
    let e = SceneConfig::new("corridor").unwrap_err();
    assert_eq!(field_of(&e), "scene");
    assert!(e.to_string().contains("corridor"));
    let e = "prod".parse::<Stream>().unwrap_err();
    assert_eq!(field_of(&e), "stream");
}

#[test]
fn non_positive_or_nan_fields_are_named() {
    for (field, value) in [
        ("size", 0.0),
        ("size", -1.0),
        ("dt", f64::NAN),
        ("laser_range", 0.0),
        ("human_radius", f64::INFINITY),
        ("time_limit", -3.0),
    ] {
        let mut c = SceneConfig::new("circle").unwrap();
        c.set(field, value).unwrap();
        let e = World::new(c, Stream::Train, 0).unwrap_err();
        assert_eq!(field_of(&e), field, "{e}");
        assert!(e.to_string().starts_with(field), "{e}");
    }
    let mut c = SceneConfig::new("circle").unwrap();
    c.set("orca_responsibility", 1.5).unwrap();
    assert_eq!(field_of(&c.validate().unwrap_err()), "orca_responsibility");
}

#[test]
fn set_rejects_unknown_fields_and_wrong_kinds() {
    let mut c = SceneConfig::new("square").unwrap();
    assert_eq!(field_of(&c.set("humanz", 3.0).unwrap_err()), "humanz");
    assert_eq!(field_of(&c.set("humans", 2.5).unwrap_err()), "humans");
    assert_eq!(field_of(&c.set("robot_visible", 1.0).unwrap_err()), "robot_visible");
    c.set("humans", 7.0).unwrap();
    c.set("robot_visible", true).unwrap();
    c.set("time_limit", crowdsim::ConfigValue::Auto).unwrap();
    assert_eq!((c.humans, c.robot_visible, c.time_limit), (7, true, None));
    for name in SceneConfig::FIELDS.iter().filter(|&&n| n != "scene") {
        // Every listed field is settable by name with some value kind.
        let mut c = SceneConfig::new("circle").unwrap();
        let ok = c.set(name, 1.0).is_ok() || c.set(name, true).is_ok();
        assert!(ok, "{name}");
    }
}

#[test]
fn impossible_density_is_reported_on_humans() {
    let mut c = SceneConfig::new("circle").unwrap();
    c.humans = 200;
    c.max_tries = 200;
    let e = World::new(c, Stream::Test, 0).unwrap_err();
    assert!(matches!(e, SimError::TooDense { .. }), "{e}");
    assert_eq!(field_of(&e), "humans");
}

#[test]
fn bad_actions_and_buffers_name_the_input_and_env() {
    let mut world = World::new(SceneConfig::new("circle").unwrap(), Stream::Test, 0).unwrap();
    let e = world.step(Vec2::new(f64::NAN, 0.0)).unwrap_err();
    assert_eq!(field_of(&e), "action");
    let mut short = vec![0.0f32; 10];
    let mut vector = [0.0f32; 5];
    assert_eq!(field_of(&world.observe(Vec2::zeros(), &mut short, &mut vector).unwrap_err()), "laser");

    let mut batch = Batch::new(SceneConfig::new("circle").unwrap(), Stream::Test, 0, 3).unwrap();
    let e = batch.step(&[0.0; 5]).unwrap_err();
    assert_eq!(e, SimError::BufferLength { field: "actions", expected: 6, got: 5 });
    let e = batch.step(&[0.0, 0.0, 0.0, 0.0, f32::INFINITY, 0.0]).unwrap_err();
    assert_eq!(e, SimError::NonFiniteInput { field: "action", env: 2 });
    assert_eq!(batch.worlds()[0].steps(), 0, "nothing moved on error");
    assert_eq!(field_of(&Batch::new(SceneConfig::default(), Stream::Test, 0, 0).unwrap_err()), "num_envs");
    assert_eq!(field_of(&batch.reset_env(3, 0).unwrap_err()), "env");
}

#[test]
fn stepping_a_finished_episode_is_an_error() {
    let mut c = SceneConfig::new("circle").unwrap();
    c.time_limit = Some(0.5);
    let mut world = World::new(c, Stream::Test, 0).unwrap();
    let _ = world.step(Vec2::zeros()).unwrap();
    let _ = world.step(Vec2::zeros()).unwrap();
    assert_eq!(world.step(Vec2::zeros()).unwrap_err(), SimError::EpisodeOver);
}

#[test]
fn config_json_round_trips_and_unknown_json_fields_are_named() {
    let mut c = SceneConfig::new("concentric").unwrap();
    c.robot_visible = true;
    let text = serde_json::to_string(&c).unwrap();
    let back: SceneConfig = serde_json::from_str(&text).unwrap();
    assert_eq!(back, c);
    let bad = text.replacen("\"size\"", "\"sise\"", 1);
    let e = serde_json::from_str::<SceneConfig>(&bad).unwrap_err();
    assert!(e.to_string().contains("sise"), "{e}");
}

#[test]
fn absurd_sizes_are_refused_before_they_hang_or_exhaust_memory() {
    let mut c = SceneConfig::new("circle").unwrap();
    c.time_limit = Some(1e10);
    assert_eq!(c.validate().unwrap_err().field(), Some("time_limit"));
    let mut c = SceneConfig::new("circle").unwrap();
    c.dt = 1e-10;
    assert_eq!(c.validate().unwrap_err().field(), Some("time_limit"));
    let mut c = SceneConfig::new("circle").unwrap();
    c.size = 1e308 * 10.0;
    assert!(c.validate().is_err());
    let mut c = SceneConfig::new("square").unwrap();
    c.humans = 1 << 31;
    assert_eq!(c.validate().unwrap_err().field(), Some("humans"));
}

#[test]
fn a_seed_schedule_past_64_bits_is_refused() {
    let c = SceneConfig::new("circle").unwrap();
    let err = crowdsim::Batch::new(c.clone(), crowdsim::Stream::Train, u64::MAX, 2).unwrap_err();
    assert_eq!(err.field(), Some("seed"));
    let mut b = crowdsim::Batch::new(c, crowdsim::Stream::Train, 0, 1).unwrap();
    assert_eq!(b.reset(&[u64::MAX]).unwrap_err().field(), Some("seeds"));
}

#[test]
fn an_impossible_autoreset_leaves_the_whole_batch_as_it_was() {
    // A crowd so dense that some seeds cannot be laid out: a feasible seed followed by an
    // infeasible one, so the first autoreset must fail.
    let mut c = SceneConfig::new("circle").unwrap();
    c.humans = 14;
    c.max_tries = 3;
    let feasible = |seed| World::new(c.clone(), Stream::Train, seed).is_ok();
    let first = (0..10_000u64).find(|&s| feasible(s) && !feasible(s + 1)).expect("a seed pattern");
    let mut batch = Batch::new(c, Stream::Train, first, 1).unwrap();
    let mut steps = 0;
    while !batch.needs_reset()[0] {
        batch.step(&[0.0; 2]).unwrap();
        steps += 1;
        assert!(steps <= 100, "the episode ends by the time limit at the latest");
    }
    let digest = batch.worlds()[0].state_digest();
    let (next, laser, events) = (batch.next_seed(), batch.laser().to_vec(), batch.events().to_vec());
    let err = batch.step(&[0.0; 2]).unwrap_err();
    assert_eq!(err.field(), Some("humans"));
    assert_eq!(batch.worlds()[0].state_digest(), digest, "nothing stepped");
    assert_eq!(batch.next_seed(), next, "no seed consumed");
    assert_eq!((batch.laser(), batch.events()), (&laser[..], &events[..]));
}
