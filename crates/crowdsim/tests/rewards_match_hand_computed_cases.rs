//! Each reward formula of SPEC section 4 on cases computed by hand.

use crowdsim::{clamp_offset, low_level_reward, OptionEnd, OptionTracker, SceneConfig, Stream, Vec2, World};

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn collision_costs_three() {
    let c = SceneConfig::default();
    let r = low_level_reward(&c, true, -0.1, Vec2::zeros(), Vec2::new(1.0, 0.0), Vec2::new(5.0, 0.0));
    assert_eq!(r, -3.0);
}

#[test]
fn discomfort_is_minus_point_six_plus_half_d_min() {
    let c = SceneConfig::default();
    let r = low_level_reward(&c, false, 0.1, Vec2::zeros(), Vec2::new(1.0, 0.0), Vec2::new(5.0, 0.0));
    assert!(close(r, -0.55), "{r}");
    let r = low_level_reward(&c, false, 0.0, Vec2::zeros(), Vec2::new(1.0, 0.0), Vec2::new(5.0, 0.0));
    assert!(close(r, -0.6), "{r}");
}

#[test]
fn progress_is_rewarded_at_two_and_a_half_per_metre() {
    let c = SceneConfig::default();
    // From 5 m to 4 m of the sub-goal: +2.5. At d_min exactly 0.2 there is no discomfort.
    let r = low_level_reward(&c, false, 0.2, Vec2::zeros(), Vec2::new(1.0, 0.0), Vec2::new(5.0, 0.0));
    assert!(close(r, 2.5), "{r}");
    // Moving away: from distance 3 to 5 is 2.5 * -2 = -5.
    let r = low_level_reward(&c, false, 1.0, Vec2::new(0.0, 0.0), Vec2::new(0.0, -2.0), Vec2::new(0.0, 3.0));
    assert!(close(r, -5.0), "{r}");
}

#[test]
fn option_components_on_an_l_shaped_path() {
    let c = SceneConfig::default();
    // Start at origin, final goal G = (0, 10). Steps: (0,0)->(1,0)->(1,1) with
    // surface distances 0.1 then 0.3. c_L = 2.
    let mut o = OptionTracker::new(Vec2::zeros(), Vec2::new(1.0, 1.0));
    o.record(&c, Vec2::zeros(), Vec2::new(1.0, 0.0), 0.1);
    o.record(&c, Vec2::new(1.0, 0.0), Vec2::new(1.0, 1.0), 0.3);
    let s = o.summarize(&c, Vec2::new(1.0, 1.0), Vec2::new(0.0, 10.0), OptionEnd::ReachedSubgoal);
    // UnitGoal = ((1,1).(0,10)/10) / 2 = 0.5.
    assert!(close(s.unit_goal, 0.5), "{}", s.unit_goal);
    // ExtraPath = 2 - sqrt(2).
    assert!(close(s.extra_path, 2.0 - 2f64.sqrt()), "{}", s.extra_path);
    // CloseDist = (0.1 - 0.25) = -0.15; 0.3 is not close.
    assert!(close(s.close_dist, -0.15), "{}", s.close_dist);
    let r = 0.8 * 0.5 - 0.5 * (2.0 - 2f64.sqrt()) + 0.4 * -0.15;
    assert!(close(s.reward, r), "{} vs {r}", s.reward);
    assert_eq!(s.steps, 2);
}

#[test]
fn subgoal_offsets_are_clamped_to_five_metres() {
    let v = clamp_offset(Vec2::new(6.0, 8.0), 5.0);
    assert!(close(v.x, 3.0) && close(v.y, 4.0));
    assert_eq!(clamp_offset(Vec2::new(1.0, 2.0), 5.0), Vec2::new(1.0, 2.0));
}

#[test]
fn world_options_end_after_twenty_steps_and_report_their_reward() {
    let mut config = SceneConfig::new("square").unwrap();
    config.humans = 0;
    let mut world = World::new(config, Stream::Test, 0).unwrap();
    let start = world.robot_position();
    // A sub-goal 5 m away on the high level's +x (beside the goal direction).
    let subgoal = world.set_subgoal_offset(Vec2::new(30.0, 0.0)).unwrap();
    assert!(close((subgoal - start).norm(), 5.0));
    let mut finished = None;
    for k in 1..=20 {
        // Walk at half speed toward the sub-goal: 20 steps cover 2.5 m, not enough.
        let dir = (subgoal - world.robot_position()).normalize() * 0.5;
        let r = world.step(dir).unwrap();
        if k < 20 {
            assert!(r.option.is_none(), "step {k}");
        } else {
            finished = r.option;
        }
    }
    let s = finished.expect("option ends at c = 20");
    assert_eq!(s.end, OptionEnd::StepLimit);
    assert_eq!(s.steps, 20);
    // Straight walk: no extra path, no close calls; UnitGoal is the progress toward G per step.
    assert!(s.extra_path.abs() < 1e-9);
    assert_eq!(s.close_dist, 0.0);
    let g = world.robot_goal() - start;
    let expect = (world.robot_position() - start).dot(&g) / g.norm() / 20.0;
    assert!(close(s.unit_goal, expect));
    assert!(close(s.reward, 0.8 * expect - 0.5 * s.extra_path));
}

#[test]
fn options_end_on_reaching_the_subgoal() {
    let mut config = SceneConfig::new("square").unwrap();
    config.humans = 0;
    let mut world = World::new(config, Stream::Test, 1).unwrap();
    let p = world.robot_position();
    world.set_subgoal(p + Vec2::new(0.7, 0.0)).unwrap();
    let r1 = world.step(Vec2::new(1.0, 0.0)).unwrap();
    assert!(r1.option.is_none());
    // Reward: from 0.7 m to 0.45 m of the sub-goal: 2.5 * 0.25.
    assert!(close(r1.reward, 0.625), "{}", r1.reward);
    let r2 = world.step(Vec2::new(1.0, 0.0)).unwrap();
    let s = r2.option.expect("reached");
    assert_eq!(s.end, OptionEnd::ReachedSubgoal);
    assert_eq!(s.steps, 2);
}
