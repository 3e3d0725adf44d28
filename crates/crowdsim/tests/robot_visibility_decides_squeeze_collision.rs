//! A robot standing still in squeeze is run into by a human that cannot see it, and
//! avoided by one that can.

use crowdsim::{Outcome, SceneConfig, Stream, Vec2, World};

/// Distance from `p` to the segment `a..b`.
fn segment_distance(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
    (a + ab * t - p).norm()
}

fn still_robot(visible: bool) -> SceneConfig {
    let mut config = SceneConfig::new("squeeze").unwrap();
    config.robot_visible = visible;
    config.orca_protection = false;
    config
}

/// The first test-stream seed whose human walks straight through the robot's start.
fn crossing_seed() -> u64 {
    (0..5000u64)
        .find(|&seed| {
            let w = World::new(still_robot(false), Stream::Test, seed).unwrap();
            let h = &w.humans()[0];
            segment_distance(w.robot_position(), h.position, w.human_goals()[0]) < 0.3
        })
        .expect("some seed crosses")
}

fn run(visible: bool, seed: u64) -> World {
    let mut world = World::new(still_robot(visible), Stream::Test, seed).unwrap();
    while world.outcome() == Outcome::Running {
        let _ = world.step(Vec2::zeros()).unwrap();
    }
    world
}

#[test]
fn invisible_robot_standing_still_is_hit() {
    let seed = crossing_seed();
    let world = run(false, seed);
    assert_eq!(world.outcome(), Outcome::Collision, "seed {seed}");
    assert_eq!(world.robot_position(), World::new(still_robot(false), Stream::Test, seed).unwrap().robot_position());
}

#[test]
fn visible_robot_standing_still_is_avoided() {
    let seed = crossing_seed();
    let world = run(true, seed);
    assert_eq!(world.outcome(), Outcome::Timeout, "seed {seed}");
    assert!(world.metrics().min_distance >= 0.0);
    // The human did come close: it had to go around.
    assert!(world.metrics().min_distance < 0.5, "min distance {}", world.metrics().min_distance);
}
