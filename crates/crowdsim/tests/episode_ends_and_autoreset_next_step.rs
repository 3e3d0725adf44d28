//! Episodes end by collision, success or timeout as SPEC section 1 says, metrics add up,
//! and a batch autoresets on the step after the end (Gymnasium NEXT_STEP).

use crowdsim::{Batch, Outcome, SceneConfig, Stream, Vec2, World, EVENT_RESET, LASER_LEN};

fn empty_square() -> SceneConfig {
    let mut c = SceneConfig::new("square").unwrap();
    c.humans = 0;
    c
}

#[test]
fn straight_walk_succeeds_with_energy_and_path_of_the_walk() {
    let mut world = World::new(empty_square(), Stream::Test, 3).unwrap();
    let start = world.robot_position();
    let dist = (world.robot_goal() - start).norm();
    while world.outcome() == Outcome::Running {
        let _ = world.step((world.robot_goal() - world.robot_position()) * 10.0).unwrap();
    }
    let m = *world.metrics();
    assert_eq!(m.outcome, Outcome::Success);
    // Full speed until within R: ceil((dist - R) / 0.25) steps at |v| = 1, each adding
    // |v|^2 = 1 to the energy, except a last step that may be shorter.
    let full = ((dist - 0.3) / 0.25).floor() as u32;
    assert!(m.steps == full || m.steps == full + 1, "{} vs {full}", m.steps);
    assert!(m.energy <= m.steps as f64 + 1e-9 && m.energy >= (m.steps - 1) as f64);
    assert!((m.path_length - (world.robot_position() - start).norm()).abs() < 1e-9, "straight line");
    assert!((m.time - m.steps as f64 * 0.25).abs() < 1e-12);
    assert!(m.min_distance.is_infinite(), "no humans");
}

#[test]
fn standing_still_times_out_at_twenty_five_seconds_for_size_eight() {
    let mut world = World::new(empty_square(), Stream::Test, 1).unwrap();
    assert_eq!(world.max_steps(), 100);
    for _ in 0..99 {
        assert_eq!(world.step(Vec2::zeros()).unwrap().outcome, Outcome::Running);
    }
    assert_eq!(world.step(Vec2::zeros()).unwrap().outcome, Outcome::Timeout);
    let mut c = empty_square();
    c.size = 16.0;
    assert_eq!(World::new(c, Stream::Test, 1).unwrap().max_steps(), 200, "50 s at 16 m");
}

#[test]
fn actions_are_clipped_to_v_pref_and_heading_follows_velocity() {
    let mut world = World::new(empty_square(), Stream::Test, 2).unwrap();
    let to_goal = (world.robot_goal() - world.robot_position()).normalize();
    assert!((world.heading() - to_goal).norm() < 1e-12, "initial heading toward the goal");
    let _ = world.step(Vec2::new(3.0, 4.0)).unwrap();
    let v = world.robot_velocity();
    assert!((v - Vec2::new(0.6, 0.8)).norm() < 1e-12, "{v:?}");
    let _ = world.step(Vec2::zeros()).unwrap();
    assert!((world.heading() - Vec2::new(0.6, 0.8)).norm() < 1e-12, "zero velocity keeps the heading");
}

#[test]
fn collision_ends_with_terminated_and_the_next_step_resets() {
    let mut c = SceneConfig::new("squeeze").unwrap();
    c.orca_protection = false;
    let mut batch = Batch::new(c, Stream::Test, 0, 4).unwrap();
    let mut seen_end = false;
    for _ in 0..200 {
        // Walk into the human: toward it at full speed.
        let actions: Vec<f32> = batch
            .worlds()
            .iter()
            .flat_map(|w| {
                let d = w.humans()[0].position - w.robot_position();
                [d.x as f32, d.y as f32]
            })
            .collect();
        let ended_before: Vec<bool> = batch.needs_reset().to_vec();
        let digests: Vec<u64> = batch.worlds().iter().map(|w| w.state_digest()).collect();
        batch.step(&actions).unwrap();
        for i in 0..4 {
            if ended_before[i] {
                // NEXT_STEP: this step reset env i.
                assert_eq!(batch.events()[i], EVENT_RESET);
                assert_eq!(batch.rewards()[i], 0.0);
                assert!(!batch.terminated()[i] && !batch.truncated()[i]);
                assert_eq!(batch.worlds()[i].steps(), 0);
                assert_ne!(batch.worlds()[i].state_digest(), digests[i]);
                seen_end = true;
            } else if batch.events()[i] == Outcome::Collision as u8 {
                assert!(batch.terminated()[i] && !batch.truncated()[i]);
                assert_eq!(batch.rewards()[i], -3.0);
                // The ended world stays readable until the next step.
                assert_eq!(batch.worlds()[i].outcome(), Outcome::Collision);
                assert!(batch.worlds()[i].d_min() < 0.0);
                let mut metrics = vec![0.0; 4 * 7];
                batch.write_metrics(&mut metrics).unwrap();
                assert_eq!(metrics[7 * i], 2.0);
            }
        }
    }
    assert!(seen_end);
    assert!(batch.next_seed() > 4);
}

#[test]
fn setting_subgoals_rerenders_the_low_level_frame() {
    let mut batch = Batch::new(SceneConfig::new("circle").unwrap(), Stream::Test, 0, 2).unwrap();
    let before = batch.laser().to_vec();
    let mut states = vec![0.0; 2 * 9];
    batch.write_robot_states(&mut states).unwrap();
    // Sub-goal for env 1 only: 2 m to the side of its robot.
    let points = [0.0, 0.0, states[9] + 2.0, states[10]];
    batch.set_subgoals(&points, Some(&[false, true])).unwrap();
    assert_eq!(&batch.laser()[..LASER_LEN], &before[..LASER_LEN], "env 0 untouched");
    assert_ne!(&batch.laser()[LASER_LEN..], &before[LASER_LEN..], "env 1 in a new frame");
    assert!((batch.vector()[5 + 1] - 2.0).abs() < 1e-6, "target 2 m along +y");
    let mut hl = vec![0.0f32; 2 * LASER_LEN];
    let mut hv = vec![0.0f32; 10];
    batch.observe(crowdsim::Target::Goal, &mut hl, &mut hv, None).unwrap();
    assert_eq!(&hl[..LASER_LEN], &before[..LASER_LEN], "goal frame = initial low-level frame");
    let mut humans = vec![0.0; 2 * 5 * 6];
    batch.write_human_states(&mut humans).unwrap();
    assert_eq!(humans[0], batch.worlds()[0].humans()[0].position.x);
}

#[test]
fn a_batch_without_humans_steps_and_observes_open_space() {
    let mut batch = Batch::new(empty_square(), Stream::Train, 0, 3).unwrap();
    batch.step(&[1.0; 6]).unwrap();
    assert!(batch.laser().iter().all(|&r| r == 6.0));
    let mut humans: Vec<f64> = vec![];
    batch.write_human_states(&mut humans).unwrap();
}
