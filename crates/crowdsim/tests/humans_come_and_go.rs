//! Humans that are not always there: a human count drawn per episode (`humans_min`)
//! and humans entering from the scene's edge and leaving at their goal
//! (`human_entry_share`). Absent humans read NaN, nothing sees them, and the defaults
//! draw nothing.

use crowdsim::{
    entering_count, scan_discs, LocalFrame, Outcome, Presence, SceneConfig, SimError, Stream, Vec2, World, BEAMS,
    LASER_LEN, VECTOR_LEN,
};

fn config(scene: &str, humans: usize, edit: impl FnOnce(&mut SceneConfig)) -> SceneConfig {
    let mut c = SceneConfig::new(scene).unwrap();
    c.humans = humans;
    edit(&mut c);
    c
}

fn toward_goal(w: &World) -> Vec2 {
    let d = w.robot_goal() - w.robot_position();
    Vec2::new(f64::from(d.x as f32), f64::from(d.y as f32))
}

fn present(w: &World) -> Vec<bool> {
    w.human_presence().iter().map(|p| p.is_present()).collect()
}

/// The `now` channel of the low-level observation.
fn now_channel(w: &World) -> Vec<f32> {
    let (mut laser, mut vector) = (vec![0.0f32; LASER_LEN], [0.0f32; VECTOR_LEN]);
    w.observe(w.subgoal(), &mut laser, &mut vector).unwrap();
    laser[5 * BEAMS..6 * BEAMS].to_vec()
}

/// The `now` channel as the laser sees the present humans alone.
fn expected_now_channel(w: &World) -> Vec<f32> {
    let frame = LocalFrame::toward(w.robot_position(), w.subgoal(), w.heading());
    let mut out = vec![0.0f32; BEAMS];
    let discs = w
        .humans()
        .iter()
        .zip(present(w))
        .filter(|(_, here)| *here)
        .map(|(h, _)| (frame.point_to_local(h.position), h.params.radius));
    scan_discs(discs, w.config().laser_range, &mut out);
    out
}

#[test]
fn the_episode_count_covers_its_range_and_the_slots_past_it_are_absent() {
    let c = config("circle", 10, |c| c.humans_min = Some(3));
    let mut seen = [0usize; 11];
    for seed in 0..400 {
        let w = World::new(c.clone(), Stream::Train, seed).unwrap();
        let here = present(&w);
        let k = here.iter().filter(|&&p| p).count();
        assert!(here[..k].iter().all(|&p| p) && here[k..].iter().all(|&p| !p), "seed {seed}: absent slots come last");
        for (h, p) in w.humans().iter().zip(w.human_presence()) {
            assert_eq!(h.position.x.is_nan(), *p == Presence::Absent);
        }
        seen[k] += 1;
    }
    assert!(seen[..3].iter().all(|&n| n == 0));
    assert!(seen[3..].iter().all(|&n| n > 20), "every count of 3..=10 is drawn: {seen:?}");
}

#[test]
fn absent_humans_are_neither_seen_nor_collided_with() {
    let c = config("circle", 6, |c| c.humans_min = Some(0));
    for seed in 0..30 {
        let mut w = World::new(c.clone(), Stream::Test, seed).unwrap();
        while w.outcome() == Outcome::Running && w.steps() < 30 {
            assert_eq!(now_channel(&w), expected_now_channel(&w), "seed {seed}, step {}", w.steps());
            let _ = w.step(toward_goal(&w)).unwrap();
        }
        assert!(w.d_min().is_finite() || present(&w).iter().all(|&p| !p));
        let absent = present(&w).iter().filter(|&&p| !p).count();
        assert!(w.humans().iter().filter(|h| h.position.x.is_nan()).count() == absent);
    }
}

#[test]
fn a_count_range_of_one_value_draws_nothing() {
    let plain = config("circle", 5, |_| {});
    let ranged = config("circle", 5, |c| c.humans_min = Some(5));
    for seed in 0..5 {
        let (mut a, mut b) = (
            World::new(plain.clone(), Stream::Val, seed).unwrap(),
            World::new(ranged.clone(), Stream::Val, seed).unwrap(),
        );
        while a.outcome() == Outcome::Running && a.steps() < 20 {
            let (_, _) = (a.step(toward_goal(&a)).unwrap(), b.step(toward_goal(&b)).unwrap());
        }
        assert_eq!(a.state_digest(), b.state_digest());
    }
}

/// Steps a world with a robot that stays put, so the crowd's own coming and going shows.
fn standing_robot_run(c: &SceneConfig, seed: u64, steps: u32) -> Vec<World> {
    let mut w = World::new(c.clone(), Stream::Train, seed).unwrap();
    let mut frames = vec![w.clone()];
    while w.steps() < steps && w.outcome() == Outcome::Running {
        let _ = w.step(Vec2::zeros()).unwrap();
        frames.push(w.clone());
    }
    frames
}

#[test]
fn entering_humans_start_away_enter_at_the_edge_clear_of_everybody_and_leave_at_their_goal() {
    let mut c = config("circle", 10, |c| {
        c.human_entry_share = 0.5;
        c.human_entry_window = 4.0;
        c.time_limit = Some(200.0);
    });
    c.robot_radius = 0.2;
    assert_eq!(entering_count(&c, 10, 10), 5);
    let (mut entries, mut leavings) = (0, 0);
    for seed in 0..10 {
        let frames = standing_robot_run(&c, seed, 400);
        let first = &frames[0];
        let waiting = first.human_presence().iter().filter(|p| matches!(p, Presence::Waiting { .. })).count();
        assert_eq!(waiting, 5, "seed {seed}: half the crowd waits to enter");
        for pair in frames.windows(2) {
            let (before, after) = (&pair[0], &pair[1]);
            for i in 0..10 {
                let (was, is) = (before.human_presence()[i], after.human_presence()[i]);
                if matches!(was, Presence::Waiting { .. }) && is == Presence::Passing {
                    entries += 1;
                    // It entered on the circle, at rest, and moved one step from there.
                    let h = &after.humans()[i];
                    let start = h.position - h.velocity * c.dt;
                    assert!((start.norm() - 4.0).abs() < 1e-9, "seed {seed}: entered at {start}");
                    // Everybody there when it entered: those of lower index that left
                    // this step had gone, those of higher index had not yet.
                    for (j, o) in before.humans().iter().enumerate() {
                        let stayed = after.human_presence()[j].is_present() || j > i;
                        if j != i && before.human_presence()[j].is_present() && stayed {
                            assert!((o.position - start).norm() >= 0.3 + o.params.radius + c.separation_margin - 1e-9);
                        }
                    }
                    assert!((after.human_goals()[i] + start).norm() < 1e-9, "goal at the antipode");
                }
                if was == Presence::Passing && matches!(is, Presence::Waiting { .. }) {
                    leavings += 1;
                    assert!((before.humans()[i].position - before.human_goals()[i]).norm() < 0.3 + 1.0 * c.dt);
                    assert!(after.humans()[i].position.x.is_nan() && after.human_goals()[i].x.is_nan());
                }
                assert!(was != Presence::Resident || is == Presence::Resident, "residents stay");
            }
        }
    }
    assert!(entries > 50 && leavings > 30, "{entries} entries, {leavings} leavings");
}

#[test]
fn a_crowd_of_entering_humans_never_clears() {
    // Nobody stays: every human enters, crosses and leaves, again and again.
    let c = config("square", 8, |c| {
        c.human_entry_share = 1.0;
        c.human_entry_window = 3.0;
        c.time_limit = Some(120.0);
    });
    for seed in 0..5 {
        let frames = standing_robot_run(&c, seed, 400);
        let late: Vec<usize> = frames[200..].iter().map(|w| present(w).iter().filter(|&&p| p).count()).collect();
        assert!(late.iter().all(|&n| n >= 1), "seed {seed}: somebody is always crossing");
        assert!(late.iter().any(|&n| n != late[0]), "seed {seed}: the crowd changes");
    }
}

#[test]
fn entering_humans_keep_out_of_obstacles() {
    for scene in ["crossing", "doorway", "pillars"] {
        let c = config(scene, 10, |c| {
            c.human_entry_share = 0.6;
            c.human_entry_window = 2.0;
            c.time_limit = Some(60.0);
        });
        for seed in 0..5 {
            for w in standing_robot_run(&c, seed, 240) {
                for (h, p) in w.humans().iter().zip(w.human_presence()) {
                    if p.is_present() {
                        assert!(!w.obstacles().contains(h.position), "{scene} seed {seed}: inside a wall");
                    }
                }
            }
        }
    }
}

#[test]
fn standing_humans_never_enter_and_bad_values_are_refused_by_name() {
    let c = config("circle", 10, |c| {
        c.standing_share = 0.4;
        c.human_entry_share = 0.6;
    });
    for seed in 0..10 {
        let w = World::new(c.clone(), Stream::Val, seed).unwrap();
        for (standing, p) in w.human_standing().iter().zip(w.human_presence()) {
            assert!(!(*standing && matches!(p, Presence::Waiting { .. })));
        }
        assert_eq!(w.human_presence().iter().filter(|p| matches!(p, Presence::Waiting { .. })).count(), 6);
    }
    let refused = |c: SceneConfig| match c.validate() {
        Err(e @ SimError::InvalidField { .. }) => e.to_string(),
        other => panic!("expected a refusal, got {other:?}"),
    };
    let too_many = config("circle", 5, |c| c.humans_min = Some(6));
    assert_eq!(refused(too_many), "humans_min must be <= humans, got 6");
    let both = config("circle", 5, |c| (c.standing_share, c.human_entry_share) = (0.5, 0.6));
    assert_eq!(refused(both), "human_entry_share must be <= 1 - standing_share (an entering human walks), got 0.6");
    let mut never = config("circle", 5, |_| {});
    assert!(never.set("human_entry_window", 0.0).is_ok());
    assert_eq!(refused(never), "human_entry_window must be in (0.0, 1e3], got 0");
}
