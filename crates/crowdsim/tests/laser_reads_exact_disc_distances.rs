//! The laser reads exact ray-disc distances in the requested frame, and culling changes
//! nothing.

use crowdsim::{
    scan, scan_unculled, LocalFrame, SceneConfig, Stream, Vec2, World, BEAMS, CHANNELS, LASER_LEN, VECTOR_LEN,
};

const R: f64 = 0.3;
const RANGE: f64 = 6.0;

#[test]
fn disc_straight_ahead_reads_distance_minus_radius_on_beam_0_and_range_behind() {
    let mut out = [0.0f32; BEAMS];
    scan([Vec2::new(0.0, 3.0)], R, RANGE, &mut out);
    assert!((f64::from(out[0]) - 2.7).abs() < 1e-6, "beam 0 read {}", out[0]);
    assert_eq!(out[180], RANGE as f32, "behind");
    assert_eq!(out[90], RANGE as f32, "left");
    assert_eq!(out[270], RANGE as f32, "right");
    // The disc subtends asin(0.3 / 3) = 5.74 degrees each side: beams 1..=5 and
    // 355..=359 hit it, beam 6 and 354 miss.
    for k in (1..=5).chain(355..360) {
        assert!(out[k] < RANGE as f32 && out[k] > 2.7, "beam {k} read {}", out[k]);
    }
    assert_eq!(out[6], RANGE as f32);
    assert_eq!(out[354], RANGE as f32);
}

#[test]
fn beams_turn_counter_clockwise_from_plus_y() {
    let mut out = [0.0f32; BEAMS];
    // A disc on local -x, i.e. 90 degrees counter-clockwise from +y.
    scan([Vec2::new(-2.0, 0.0)], R, RANGE, &mut out);
    assert!((f64::from(out[90]) - 1.7).abs() < 1e-6, "beam 90 read {}", out[90]);
    assert_eq!(out[270], RANGE as f32);
}

#[test]
fn disc_covering_the_robot_reads_zero_on_every_beam() {
    let mut out = [1.0f32; BEAMS];
    scan([Vec2::new(4.0, 4.0), Vec2::new(0.1, -0.1)], R, RANGE, &mut out);
    assert!(out.iter().all(|&r| r == 0.0));
}

#[test]
fn disc_beyond_range_reads_range() {
    let mut out = [0.0f32; BEAMS];
    scan([Vec2::new(0.0, RANGE + R + 0.01)], R, RANGE, &mut out);
    assert!(out.iter().all(|&r| r == RANGE as f32));
    // Partly in range: the nearest point at 5.9 m is seen.
    scan([Vec2::new(0.0, 6.2)], R, RANGE, &mut out);
    assert!((f64::from(out[0]) - 5.9).abs() < 1e-5);
}

#[test]
fn culled_scan_equals_every_beam_against_every_disc_bit_for_bit() {
    // Deterministic pseudo-random discs at all bearings and distances, including
    // near-touching ones and ones straddling beam 0.
    let mut state = 0x1234_5678_9abc_def0u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut culled = [0.0f32; BEAMS];
    let mut full = [0.0f32; BEAMS];
    for case in 0..2000 {
        let n = 1 + case % 12;
        let discs: Vec<Vec2> = (0..n)
            .map(|_| {
                let a = next() * std::f64::consts::TAU;
                let d = 0.3001 + next() * 7.0;
                Vec2::new(d * a.cos(), d * a.sin())
            })
            .collect();
        scan(discs.iter().copied(), R, RANGE, &mut culled);
        scan_unculled(discs.iter().copied(), R, RANGE, &mut full);
        for k in 0..BEAMS {
            assert_eq!(culled[k].to_bits(), full[k].to_bits(), "case {case} beam {k}");
        }
    }
}

#[test]
fn frame_points_plus_y_at_target_and_falls_back_to_heading() {
    let f = LocalFrame::toward(Vec2::new(1.0, 1.0), Vec2::new(4.0, 1.0), Vec2::new(0.0, 1.0));
    let l = f.point_to_local(Vec2::new(4.0, 1.0));
    assert!(l.x.abs() < 1e-12 && (l.y - 3.0).abs() < 1e-12);
    // +x is +y turned clockwise: target along world +x, so world -y is local +x.
    let l = f.point_to_local(Vec2::new(1.0, 0.0));
    assert!((l.x - 1.0).abs() < 1e-12 && l.y.abs() < 1e-12);
    let g = LocalFrame::toward(Vec2::new(1.0, 1.0), Vec2::new(1.0, 1.0), Vec2::new(-1.0, 0.0));
    assert_eq!(g.y_axis(), Vec2::new(-1.0, 0.0));
}

#[test]
fn predicted_frames_move_by_velocity_times_dt() {
    let mut config = SceneConfig::new("squeeze").unwrap();
    config.orca_protection = false;
    let mut world = World::new(config, Stream::Test, 11).unwrap();
    // Wait until the human is well within range (and has a velocity).
    for _ in 0..3 {
        let _ = world.step(Vec2::zeros()).unwrap();
    }
    while (world.humans()[0].position - world.robot_position()).norm() > 4.0 {
        let _ = world.step(Vec2::zeros()).unwrap();
    }
    let h = world.humans()[0];
    let v = h.velocity;
    assert!(v.norm() > 0.5, "the human walks");
    let robot = world.robot_position();
    // Look straight at the human's predicted positions: aim the frame at each one and
    // beam 0 must read its distance minus R.
    for k in 1..=3 {
        let predicted = h.position + v * (k as f64 * world.config().dt);
        let mut laser = vec![0.0f32; LASER_LEN];
        let mut vector = [0.0f32; VECTOR_LEN];
        world.observe(predicted, &mut laser, &mut vector).unwrap();
        let expect = (predicted - robot).norm() - R;
        let channel = 5 + k;
        let got = f64::from(laser[channel * BEAMS]);
        assert!(expect > 0.0 && expect < RANGE);
        assert!((got - expect).abs() < 1e-5, "channel {channel}: {got} vs {expect}");
        // The current frame (channel 5) sees the human where it is now, not there.
        let now = f64::from(laser[5 * BEAMS]);
        assert!((now - expect).abs() > 1e-3, "channel 5 should differ from prediction {k}");
    }
}

#[test]
fn history_repeats_the_oldest_frame_until_six_steps_exist() {
    let mut world = World::new(SceneConfig::new("circle").unwrap(), Stream::Test, 2).unwrap();
    let mut laser = vec![0.0f32; LASER_LEN];
    let mut vector = [0.0f32; VECTOR_LEN];
    let goal = world.robot_goal();
    world.observe(goal, &mut laser, &mut vector).unwrap();
    let ch = |l: &[f32], c: usize| l[c * BEAMS..(c + 1) * BEAMS].to_vec();
    for c in 1..6 {
        assert_eq!(ch(&laser, 0), ch(&laser, c), "at reset all history frames are the start");
    }
    for _ in 0..2 {
        let _ = world.step(Vec2::zeros()).unwrap();
    }
    world.observe(goal, &mut laser, &mut vector).unwrap();
    // Frames t-5..t-2 are all the start; t-1 and t differ.
    for c in 1..4 {
        assert_eq!(ch(&laser, 0), ch(&laser, c));
    }
    assert_ne!(ch(&laser, 3), ch(&laser, 4));
    assert_ne!(ch(&laser, 4), ch(&laser, 5));
    assert_eq!(laser.len(), CHANNELS * BEAMS);
}

#[test]
fn vector_part_is_target_velocity_and_goal_distance_in_the_frame() {
    let mut world = World::new(SceneConfig::new("square").unwrap(), Stream::Val, 4).unwrap();
    let _ = world.step(Vec2::new(0.3, -0.4)).unwrap();
    let target = world.robot_position() + Vec2::new(2.0, 0.0);
    let mut laser = vec![0.0f32; LASER_LEN];
    let mut vector = [0.0f32; VECTOR_LEN];
    world.observe(target, &mut laser, &mut vector).unwrap();
    assert!(vector[0].abs() < 1e-6 && (vector[1] - 2.0).abs() < 1e-6, "target at (0, 2): {vector:?}");
    // Frame +y = world +x, +x = world -y.
    let v = world.robot_velocity();
    assert!((f64::from(vector[2]) + v.y).abs() < 1e-6 && (f64::from(vector[3]) - v.x).abs() < 1e-6);
    let d = (world.robot_goal() - world.robot_position()).norm();
    assert!((f64::from(vector[4]) - d).abs() < 1e-5);
}
