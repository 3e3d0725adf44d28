//! `World::write_human_futures`: the humans' positions over the coming steps, read
//! before the robot moves, equal to the bit what the crowd then does whatever the robot
//! does; refused where a human reacts to the robot.

use crowdsim::{Batch, Outcome, SceneConfig, SimError, Stream, Vec2, World};

fn config(scene: &str, humans: usize, edit: impl FnOnce(&mut SceneConfig)) -> SceneConfig {
    let mut c = SceneConfig::new(scene).unwrap();
    c.humans = humans;
    edit(&mut c);
    c
}

/// A robot that wanders: a different heading every few steps, from the seed.
fn wander(seed: u64, step: usize) -> Vec2 {
    let k = (seed as usize * 7 + step / 3) % 8;
    let a = k as f64 * std::f64::consts::FRAC_PI_4;
    Vec2::new(a.cos(), a.sin())
}

fn positions(w: &World) -> Vec<f64> {
    w.humans().iter().flat_map(|h| [h.position.x, h.position.y]).collect()
}

/// Plays the episode under a wandering robot and compares every step's humans with the
/// futures read at its start; returns how many steps were compared.
fn check_episode(c: &SceneConfig, seed: u64) -> usize {
    let mut w = World::new(c.clone(), Stream::Val, seed).unwrap();
    let n = w.humans().len();
    let steps = w.max_steps() as usize;
    let mut futures = vec![0.0; steps * n * 2];
    w.write_human_futures(steps, &mut futures).unwrap();
    for (k, want) in futures.chunks_exact(n * 2).enumerate() {
        let outcome = w.step(wander(seed, k)).unwrap().outcome;
        let got = positions(&w);
        for (i, (g, f)) in got.iter().zip(want).enumerate() {
            assert_eq!(g.to_bits(), f.to_bits(), "seed {seed}, step {k}, human {}: {g} against {f}", i / 2);
        }
        if outcome != Outcome::Running {
            return k + 1;
        }
    }
    steps
}

#[test]
fn futures_equal_the_stepped_crowd_bit_for_bit() {
    let worlds = [
        config("circle", 20, |_| {}),
        config("circle", 10, |c| c.human_regoal = true),
        config("square", 10, |c| {
            c.human_max_speed = 1.5;
            c.human_v_pref_max = Some(1.5);
            c.human_radius_max = Some(0.4);
            c.standing_share = 0.3;
        }),
        config("pillars", 10, |c| c.human_regoal = true),
        config("circle", 10, |c| c.humans_min = Some(3)),
    ];
    for c in &worlds {
        let compared: usize = (0..20).map(|seed| check_episode(c, seed)).sum();
        assert!(compared > 20 * 8, "{} with {} humans: only {compared} steps compared", c.scene, c.humans);
    }
}

#[test]
fn a_batch_writes_each_envs_future() {
    let c = config("circle", 5, |_| {});
    let batch = Batch::new(c.clone(), Stream::Test, 3, 4).unwrap();
    let steps = 12;
    let mut all = vec![0.0; 4 * steps * 5 * 2];
    batch.write_human_futures(steps, &mut all).unwrap();
    for (env, got) in all.chunks_exact(steps * 5 * 2).enumerate() {
        let mut want = vec![0.0; steps * 5 * 2];
        World::new(c.clone(), Stream::Test, 3 + env as u64).unwrap().write_human_futures(steps, &mut want).unwrap();
        assert_eq!(got, &want[..], "env {env}");
    }
}

#[test]
fn worlds_where_a_human_reacts_to_the_robot_are_refused_by_name() {
    let cases = [
        (config("circle", 5, |c| c.robot_visible = true), "robot_visible"),
        (config("circle", 10, |c| c.robot_seen_share = 0.5), "robot_seen_share"),
        (config("circle", 10, |c| c.human_entry_share = 0.5), "human_entry_share"),
    ];
    for (c, field) in cases {
        let w = World::new(c, Stream::Train, 0).unwrap();
        let mut out = vec![0.0; 4 * w.humans().len() * 2];
        match w.write_human_futures(4, &mut out) {
            Err(e @ SimError::InvalidField { .. }) => {
                assert_eq!(e.field(), Some(field));
                assert!(e.to_string().contains("depends on the robot"), "{e}");
            }
            other => panic!("{field}: expected a refusal, got {other:?}"),
        }
    }
}

#[test]
fn steps_past_the_episode_and_short_buffers_are_refused() {
    let w = World::new(config("circle", 5, |_| {}), Stream::Train, 0).unwrap();
    let past = w.max_steps() as usize + 1;
    let mut out = vec![0.0; past * 10];
    let e = w.write_human_futures(past, &mut out).unwrap_err();
    assert_eq!(e.field(), Some("steps"), "{e}");
    let e = w.write_human_futures(3, &mut [0.0; 5]).unwrap_err();
    assert!(matches!(e, SimError::BufferLength { expected: 30, got: 5, .. }), "{e:?}");
}
