//! `orca_safety_margin`: the robot's ORCA protection keeps that much more clearance from
//! the humans; the humans' own avoidance never sees it, and 0 is the spec's protection.

use crowdsim::{Outcome, SceneConfig, Stream, World};

/// The ORCA baseline (straight-at-the-goal preferred velocity) played to the end on
/// `(stream, seed)`: the finished world.
fn orca_baseline_episode(config: &SceneConfig, stream: Stream, seed: u64) -> World {
    let mut world = World::new(config.clone(), stream, seed).unwrap();
    while world.outcome() == Outcome::Running {
        let to_goal = world.robot_goal() - world.robot_position();
        let _ = world.step(to_goal / to_goal.norm().max(1e-9)).unwrap();
    }
    world
}

/// [`orca_baseline_episode`] on seeds `0..episodes`.
fn orca_baseline_episodes(config: &SceneConfig, stream: Stream, episodes: u64) -> Vec<World> {
    (0..episodes).map(|seed| orca_baseline_episode(config, stream, seed)).collect()
}

/// The ORCA baseline on circle test seeds `0..episodes`: (collisions, mean of each
/// episode's smallest surface distance).
fn orca_baseline(margin: f64, episodes: u64) -> (usize, f64) {
    let mut config = SceneConfig::new("circle").unwrap();
    config.orca_safety_margin = margin;
    let worlds = orca_baseline_episodes(&config, Stream::Test, episodes);
    let collisions = worlds.iter().filter(|w| w.outcome() == Outcome::Collision).count();
    let closest: f64 = worlds.iter().map(|w| w.metrics().min_distance.max(-0.6)).sum();
    (collisions, closest / episodes as f64)
}

#[test]
fn a_margin_keeps_the_protected_robot_further_from_the_humans() {
    let (bare_collisions, bare_closest) = orca_baseline(0.0, 60);
    let (padded_collisions, padded_closest) = orca_baseline(0.2, 60);
    assert!(padded_collisions < bare_collisions, "collisions {padded_collisions} vs {bare_collisions}");
    assert!(padded_closest > bare_closest + 0.05, "closest {padded_closest} vs {bare_closest}");
}

#[test]
fn only_the_robot_carries_the_margin() {
    let mut config = SceneConfig::new("circle").unwrap();
    config.orca_safety_margin = 0.2;
    assert_eq!(config.robot_params().safety_margin, 0.2);
    assert_eq!(config.human_params().safety_margin, 0.0);
    assert_eq!(config.robot_params().radius, config.robot_radius, "the body itself does not grow");
    config.orca_safety_margin = -0.1;
    let err = config.validate().unwrap_err();
    assert!(err.to_string().starts_with("orca_safety_margin"), "{err}");
}

#[test]
fn the_default_is_the_specs_protection() {
    assert_eq!(SceneConfig::new("circle").unwrap().orca_safety_margin, 0.0);
}

/// The ORCA baseline on square val seeds `0..episodes` with a 0.3 m margin: timeouts.
fn square_timeouts(scaled: bool, episodes: u64) -> usize {
    let mut config = SceneConfig::new("square").unwrap();
    config.orca_safety_margin = 0.3;
    config.orca_margin_scales_with_speed = scaled;
    let worlds = orca_baseline_episodes(&config, Stream::Val, episodes);
    worlds.iter().filter(|w| w.outcome() == Outcome::Timeout).count()
}

#[test]
fn a_speed_scaled_margin_does_not_wedge_the_robot_between_standing_humans() {
    // Humans stand still at their goals; a fixed margin around them closes gaps the
    // robot fits through, and straight-at-the-goal ORCA waits there until time runs out.
    let (fixed, scaled) = (square_timeouts(false, 60), square_timeouts(true, 60));
    assert!(fixed >= 2, "a fixed margin times out in the gaps: {fixed}");
    assert_eq!(scaled, 0, "scaled by speed, standing humans get no margin");
}

#[test]
fn only_the_robot_scales_its_margin_and_the_default_does_not() {
    let mut config = SceneConfig::new("square").unwrap();
    assert!(!config.orca_margin_scales_with_speed, "the default keeps a fixed margin");
    config.set("orca_margin_scales_with_speed", true).unwrap();
    assert!(config.robot_params().margin_scales_with_speed);
    assert!(!config.human_params().margin_scales_with_speed);
    let err = config.set("orca_margin_scales_with_speed", 1.0).unwrap_err();
    assert!(err.to_string().contains("orca_margin_scales_with_speed"), "{err}");
}

/// Straight-at-the-goal ORCA on square val seed 852 under a 0.4 m margin scaled by
/// speed, looking `imminent_horizon` ahead: how the episode ends.
fn square_val_852(imminent_horizon: f64) -> Outcome {
    let mut config = SceneConfig::new("square").unwrap();
    config.orca_safety_margin = 0.4;
    config.orca_margin_scales_with_speed = true;
    config.set("orca_imminent_horizon", imminent_horizon).unwrap();
    orca_baseline_episode(&config, Stream::Val, 852).outcome()
}

#[test]
fn an_imminent_horizon_keeps_a_chased_robot_off_a_standing_human() {
    // A human at full speed behind the robot pushes it on; plain ORCA trades that off
    // against the human standing just ahead, and walks into it.
    assert_eq!(square_val_852(0.0), Outcome::Collision);
    assert_eq!(square_val_852(0.5), Outcome::Success);
}

#[test]
fn only_the_robot_looks_for_imminent_contacts_and_the_default_does_not() {
    let mut config = SceneConfig::new("square").unwrap();
    assert_eq!(config.orca_imminent_horizon, 0.0, "the spec's protection");
    config.set("orca_imminent_horizon", 0.5).unwrap();
    assert_eq!(config.robot_params().imminent_horizon, 0.5);
    assert_eq!(config.human_params().imminent_horizon, 0.0);
    config.orca_imminent_horizon = -1.0;
    let err = config.validate().unwrap_err();
    assert!(err.to_string().starts_with("orca_imminent_horizon"), "{err}");
}
