//! A batch of 64 is 64 independent worlds: same seeds, same actions, same bits, through
//! autoresets, whatever an env's position in the batch.

use crowdsim::{Batch, Outcome, SceneConfig, Stream, Vec2, World, EVENT_RESET, LASER_LEN, VECTOR_LEN};

const B: usize = 64;
const STEPS: usize = 150;

/// A varied but fixed action per env and step, so envs differ and episodes end in
/// every way (f32, as the batch takes them).
fn action(env: usize, step: usize, w: &World) -> [f32; 2] {
    let d = w.robot_goal() - w.robot_position();
    let turn = ((env * 7 + step * 3) % 11) as f64 * 0.1 - 0.5;
    [(d.x - turn * d.y) as f32, (d.y + turn * d.x) as f32]
}

fn check(config: SceneConfig, first_seed: u64) {
    let mut batch = Batch::new(config.clone(), Stream::Train, first_seed, B).unwrap();
    let mut singles: Vec<World> =
        (0..B).map(|i| World::new(config.clone(), Stream::Train, first_seed + i as u64).unwrap()).collect();
    let mut pending_reset = [false; B];
    let mut next_seed = first_seed + B as u64;
    let (mut laser, mut vector) = (vec![0.0f32; LASER_LEN], [0.0f32; VECTOR_LEN]);
    let mut ends = [0usize; 4];
    for step in 0..STEPS {
        let actions: Vec<f32> = singles.iter().enumerate().flat_map(|(i, w)| action(i, step, w)).collect();
        batch.step(&actions).unwrap();
        for (i, w) in singles.iter_mut().enumerate() {
            let (reward, event) = if pending_reset[i] {
                w.reset(next_seed).unwrap();
                next_seed += 1;
                pending_reset[i] = false;
                (0.0f32, EVENT_RESET)
            } else {
                let a = Vec2::new(f64::from(actions[2 * i]), f64::from(actions[2 * i + 1]));
                let r = w.step(a).unwrap();
                pending_reset[i] = r.outcome.is_done();
                ends[r.outcome as usize] += 1;
                assert_eq!(batch.option_done()[i], r.option.is_some());
                if let Some(o) = r.option {
                    assert_eq!(batch.option_values()[4 * i + 3].to_bits(), (o.reward as f32).to_bits());
                }
                (r.reward as f32, r.outcome as u8)
            };
            assert_eq!(batch.seeds()[i], w.scenario().seed, "env {i} step {step}");
            assert_eq!(batch.rewards()[i].to_bits(), reward.to_bits(), "env {i} step {step}");
            assert_eq!(batch.events()[i], event, "env {i} step {step}");
            assert_eq!(batch.terminated()[i], event == 1 || event == 2);
            assert_eq!(batch.truncated()[i], event == 3);
            let bw = &batch.worlds()[i];
            assert_eq!(bw.state_digest(), w.state_digest(), "env {i} step {step}");
            for (a, b) in bw.humans().iter().zip(w.humans()) {
                assert_eq!(a.position.x.to_bits(), b.position.x.to_bits());
                assert_eq!(a.velocity.y.to_bits(), b.velocity.y.to_bits());
            }
            w.observe(w.subgoal(), &mut laser, &mut vector).unwrap();
            let bl = &batch.laser()[i * LASER_LEN..(i + 1) * LASER_LEN];
            assert!(bl.iter().zip(&laser).all(|(a, b)| a.to_bits() == b.to_bits()), "laser env {i} step {step}");
            let bv = &batch.vector()[i * VECTOR_LEN..(i + 1) * VECTOR_LEN];
            assert!(bv.iter().zip(&vector).all(|(a, b)| a.to_bits() == b.to_bits()), "vector env {i} step {step}");
        }
    }
    // The run exercised resets: episodes ended (and at least two kinds of ending).
    assert!(ends[1..].iter().filter(|&&n| n > 0).count() >= 2, "{ends:?}");
    assert!(next_seed > first_seed + B as u64);
}

#[test]
fn batch_of_64_circle_equals_64_single_worlds() {
    check(SceneConfig::new("circle").unwrap(), 0);
}

#[test]
fn batch_of_64_square_with_visible_robot_equals_64_single_worlds() {
    let mut c = SceneConfig::new("square").unwrap();
    c.robot_visible = true;
    check(c, 1000);
}

#[test]
fn batch_of_64_circle_with_every_crowd_field_equals_64_single_worlds() {
    let mut c = SceneConfig::new("circle").unwrap();
    c.humans = 8;
    c.human_max_speed = 1.4;
    c.human_v_pref_max = Some(1.4);
    c.human_radius_max = Some(0.45);
    c.standing_share = 0.25;
    c.human_regoal = true;
    check(c, 2000);
}

#[test]
fn a_world_does_not_depend_on_its_batch_position_or_size() {
    let config = SceneConfig::new("concentric").unwrap();
    let mut small = Batch::new(config.clone(), Stream::Val, 40, 1).unwrap();
    let mut big = Batch::new(config, Stream::Val, 30, 16).unwrap();
    for _ in 0..30 {
        small.step(&[0.3, 0.9]).unwrap();
        big.step(&[0.3f32, 0.9].repeat(16)).unwrap();
    }
    // Seed 40 is env 10 of the big batch; nothing ended within 30 steps (7.5 s) for it.
    assert_eq!(big.seeds()[10], 40);
    assert_eq!(small.worlds()[0].outcome(), Outcome::Running);
    assert_eq!(small.worlds()[0].state_digest(), big.worlds()[10].state_digest());
    assert_eq!(small.laser(), &big.laser()[10 * LASER_LEN..11 * LASER_LEN]);
}

#[test]
fn step_into_caller_buffers_equals_step_into_own_buffers() {
    let config = SceneConfig::new("circle").unwrap();
    let mut own = Batch::new(config.clone(), Stream::Train, 5, 8).unwrap();
    let mut theirs = Batch::new(config, Stream::Train, 5, 8).unwrap();
    let (mut laser, mut vector) = (vec![0.0f32; 8 * LASER_LEN], vec![0.0f32; 8 * VECTOR_LEN]);
    for step in 0..120 {
        let actions: Vec<f32> = (0..16).map(|k| ((k * 5 + step) % 7) as f32 * 0.3 - 0.9).collect();
        own.step(&actions).unwrap();
        theirs.step_into(&actions, &mut laser, &mut vector).unwrap();
        assert_eq!(own.laser(), &laser[..], "step {step}");
        assert_eq!(own.vector(), &vector[..], "step {step}");
        assert_eq!(own.events(), theirs.events());
        assert_eq!(own.seeds(), theirs.seeds());
    }
    let err = theirs.step_into(&[0.0; 16], &mut laser[1..], &mut vector).unwrap_err();
    assert_eq!(err.field(), Some("laser"));
}

#[test]
fn reset_with_the_first_seeds_makes_the_batch_as_new() {
    let config = SceneConfig::new("square").unwrap();
    let mut used = Batch::new(config.clone(), Stream::Test, 100, 4).unwrap();
    for _ in 0..150 {
        used.step(&[1.0f32, 0.2].repeat(4)).unwrap();
    }
    assert!(used.next_seed() > 104, "some episodes ended and reset");
    used.reset(&[100, 101, 102, 103]).unwrap();
    let fresh = Batch::new(config, Stream::Test, 100, 4).unwrap();
    assert_eq!(used.next_seed(), fresh.next_seed());
    assert_eq!(used.laser(), fresh.laser());
    for (a, b) in used.worlds().iter().zip(fresh.worlds()) {
        assert_eq!(a.state_digest(), b.state_digest());
    }
    assert_eq!(used.reset(&[1, 2]).unwrap_err().field(), Some("seeds"));
}

#[test]
fn a_local_forward_action_points_at_the_subgoal() {
    let batch = Batch::new(SceneConfig::new("circle").unwrap(), Stream::Train, 0, 3).unwrap();
    let mut actions = [0.0f32, 1.0].repeat(3);
    batch.local_to_world(&mut actions).unwrap();
    for (w, a) in batch.worlds().iter().zip(actions.chunks_exact(2)) {
        let toward = (w.subgoal() - w.robot_position()).normalize();
        assert!((f64::from(a[0]) - toward.x).abs() < 1e-6 && (f64::from(a[1]) - toward.y).abs() < 1e-6);
    }
}
