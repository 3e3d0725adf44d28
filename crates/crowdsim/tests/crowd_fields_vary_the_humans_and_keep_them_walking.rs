//! The crowd fields (`human_v_pref_max`, `human_radius_max`, `standing_share`,
//! `human_regoal`): off by default without a single draw, each human's drawn values in
//! their ranges and used everywhere, standing humans staying put, and re-goaling
//! humans never clearing the way.

use std::path::PathBuf;

use crowdsim::{scan_discs, seeing_count, standing_count, Outcome, SceneConfig, SceneKind, Stream, Vec2, World, BEAMS};
use serde_json::Value;

/// A config with every crowd field set to its default value by name.
fn explicit_defaults(scene: SceneKind) -> SceneConfig {
    let mut c = SceneConfig::for_scene(scene);
    c.set("human_v_pref_max", crowdsim::ConfigValue::Auto).unwrap();
    c.set("human_radius_max", crowdsim::ConfigValue::Auto).unwrap();
    c.set("standing_share", 0.0).unwrap();
    c.set("human_regoal", false).unwrap();
    c.set("robot_seen_share", 0.0).unwrap();
    c.set("humans_min", crowdsim::ConfigValue::Auto).unwrap();
    c.set("human_entry_share", 0.0).unwrap();
    c.set("human_entry_window", 10.0).unwrap();
    c
}

/// The golden file's action rule (see `golden_files_pin_trajectories.rs`).
fn toward_goal(w: &World) -> Vec2 {
    let d = w.robot_goal() - w.robot_position();
    Vec2::new(f64::from(d.x as f32), f64::from(d.y as f32))
}

/// State digest (16 hex digits) after the golden rule's steps, as the golden file writes it.
fn digest_after(config: SceneConfig, stream: Stream, seed: u64, steps: u32) -> String {
    let mut w = World::new(config, stream, seed).unwrap();
    while w.steps() < steps && w.outcome() == Outcome::Running {
        let _ = w.step(toward_goal(&w)).unwrap();
    }
    format!("{:016x}", w.state_digest())
}

#[test]
fn every_crowd_field_at_its_default_reproduces_the_golden_worlds() {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden/crowdsim_scenarios.json");
    let golden: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let steps = golden["steps"].as_u64().unwrap() as u32;
    let mut checked = 0;
    for case in golden["cases"].as_array().unwrap() {
        if !case["overrides"].as_object().unwrap().is_empty() {
            continue;
        }
        let s = &case["scenario"];
        let scene: SceneKind = s["scene"].as_str().unwrap().parse().unwrap();
        let stream: Stream = s["stream"].as_str().unwrap().parse().unwrap();
        let seed = s["seed"].as_u64().unwrap();
        let got = digest_after(explicit_defaults(scene), stream, seed, steps);
        assert_eq!(got, case["after"]["digest"].as_str().unwrap(), "{}", case["name"]);
        checked += 1;
    }
    assert_eq!(checked, 9 * SceneKind::ALL.len()); // 3 streams x 3 seeds per scene
}

#[test]
fn a_standing_share_that_rounds_to_nobody_draws_nothing() {
    let mut c = SceneConfig::new("circle").unwrap();
    c.standing_share = 0.09; // 0.45 of 5 humans rounds to 0
    assert_eq!(standing_count(&c), 0);
    let plain = SceneConfig::new("circle").unwrap();
    assert_eq!(digest_after(c, Stream::Test, 3, 40), digest_after(plain, Stream::Test, 3, 40));
}

fn varied(humans: usize) -> SceneConfig {
    let mut c = SceneConfig::new("circle").unwrap();
    c.humans = humans;
    c.human_max_speed = 1.4;
    c.human_v_pref_max = Some(1.4);
    c.human_radius_max = Some(0.5);
    c
}

#[test]
fn drawn_radii_and_speeds_lie_in_their_ranges_and_differ_between_humans() {
    for seed in 0..20 {
        let w = World::new(varied(10), Stream::Train, seed).unwrap();
        let radii: Vec<f64> = w.humans().iter().map(|h| h.params.radius).collect();
        let speeds = w.human_v_prefs();
        assert!(radii.iter().all(|r| (0.3..0.5).contains(r)), "{radii:?}");
        assert!(speeds.iter().all(|v| (1.0..1.4).contains(v)), "{speeds:?}");
        let spread =
            |x: &[f64]| x.iter().cloned().fold(f64::MIN, f64::max) - x.iter().cloned().fold(f64::MAX, f64::min);
        assert!(spread(&radii) > 0.05 && spread(speeds) > 0.1, "seed {seed}: {radii:?} {speeds:?}");
        // Placement keeps each pair apart by their own radii plus the margin.
        let h = w.humans();
        for i in 0..h.len() {
            for j in 0..i {
                let min = radii[i] + radii[j] + 0.2;
                assert!((h[i].position - h[j].position).norm() >= min, "seed {seed}: humans {i}, {j}");
            }
            assert!(h[i].params.max_speed >= speeds[i]);
        }
    }
}

#[test]
fn walkers_take_their_own_speed() {
    // Alone, a human walks straight at its own preferred speed from the first step.
    let mut c = varied(1);
    c.scene = SceneKind::Squeeze;
    for seed in 0..5 {
        let mut w = World::new(c.clone(), Stream::Val, seed).unwrap();
        let _ = w.step(Vec2::zeros()).unwrap();
        let (speed, v_pref) = (w.humans()[0].velocity.norm(), w.human_v_prefs()[0]);
        assert!((speed - v_pref).abs() < 1e-9, "seed {seed}: {speed} vs {v_pref}");
    }
}

#[test]
fn collisions_and_the_laser_see_each_humans_own_radius() {
    // One human of radius in [0.3, 2): the laser's nearest reading and d_min are its
    // centre distance minus its own radius, not minus `human_radius`.
    let mut c = SceneConfig::new("squeeze").unwrap();
    c.human_radius_max = Some(2.0);
    let mut tested = 0;
    for seed in 0..10 {
        let w = World::new(c.clone(), Stream::Test, seed).unwrap();
        let h = w.humans()[0];
        if h.params.radius < 0.5 {
            continue;
        }
        tested += 1;
        let centre = (h.position - w.robot_position()).norm();
        assert_eq!(w.d_min(), centre - 0.3 - h.params.radius);
        let (mut laser, mut vector) = (vec![0.0f32; crowdsim::LASER_LEN], [0.0f32; crowdsim::VECTOR_LEN]);
        w.observe(w.subgoal(), &mut laser, &mut vector).unwrap();
        let now = &laser[5 * BEAMS..6 * BEAMS];
        let nearest = now.iter().cloned().fold(f32::MAX, f32::min) as f64;
        if centre - h.params.radius < 6.0 {
            assert!((nearest - (centre - h.params.radius)).abs() < 0.02, "seed {seed}: {nearest} vs {centre}");
        }
        // And the reading is the per-disc scan's, bit for bit.
        let frame = w.low_level_frame();
        let mut reference = [0.0f32; BEAMS];
        scan_discs([(frame.point_to_local(h.position), h.params.radius)], 6.0, &mut reference);
        assert_eq!(now, &reference[..]);
    }
    assert!(tested >= 3, "only {tested} seeds drew a radius of 0.5 or more");
}

#[test]
fn standing_humans_stay_near_their_start_while_the_others_walk() {
    let mut c = SceneConfig::new("circle").unwrap();
    c.humans = 10;
    c.standing_share = 0.3;
    assert_eq!(standing_count(&c), 3);
    let mut worst_standing: f64 = 0.0;
    let mut least_walking = f64::INFINITY;
    for seed in 0..10 {
        let mut w = World::new(c.clone(), Stream::Train, seed).unwrap();
        let starts: Vec<Vec2> = w.humans().iter().map(|h| h.position).collect();
        let standing = w.human_standing().to_vec();
        assert_eq!(standing.iter().filter(|&&s| s).count(), 3);
        for (i, &s) in standing.iter().enumerate() {
            if s {
                assert_eq!(w.human_goals()[i], starts[i]);
                assert_eq!(w.human_v_prefs()[i], 0.0);
            }
        }
        // The robot waits (its protection still moves it aside); 40 steps are 10 s.
        for _ in 0..40 {
            if w.outcome() != Outcome::Running {
                break;
            }
            let _ = w.step(Vec2::zeros()).unwrap();
        }
        for (i, (h, s)) in w.humans().iter().zip(&standing).enumerate() {
            let moved = (h.position - starts[i]).norm();
            if *s {
                worst_standing = worst_standing.max(moved);
            } else {
                least_walking = least_walking.min(moved);
            }
        }
    }
    // Pushed aside by passers-by at most this far; every walker crossed most of the circle.
    assert!(worst_standing < 1.0, "a standing human drifted {worst_standing} m");
    assert!(least_walking > 3.0, "a walker moved only {least_walking} m");
}

/// The resilience grid's varied crowd (10 humans, 2 standing, radii up to 0.4 m). Before
/// standing humans were placed as such, one stood on or beside the robot's goal often
/// enough that even an oracle found no way to it in 13 of circle's 500 test episodes.
#[test]
fn a_standing_human_stands_clear_of_every_start_and_goal_the_robots_included() {
    let mut near_misses = 0;
    let scenes = [SceneKind::Circle, SceneKind::Square, SceneKind::Doorway, SceneKind::Crossing, SceneKind::Pillars];
    for scene in scenes {
        let mut c = SceneConfig::new(scene.name()).unwrap();
        c.humans = 10;
        c.standing_share = 0.2;
        c.human_radius_max = Some(0.4);
        for seed in 0..500 {
            let w = World::new(c.clone(), Stream::Test, seed).unwrap_or_else(|e| panic!("{scene:?} {seed}: {e}"));
            let radii: Vec<f64> = w.humans().iter().map(|h| h.params.radius).collect();
            // Every agent's start and goal with its radius, the robot first.
            let robot = (w.robot().position, w.robot_goal(), c.robot_radius);
            let mut agents = vec![robot];
            agents.extend(w.humans().iter().zip(w.human_goals()).zip(&radii).map(|((h, &g), &r)| (h.position, g, r)));
            for (i, _) in w.human_standing().iter().enumerate().filter(|(_, &s)| s) {
                let (spot, goal, radius) = agents[i + 1];
                assert_eq!(goal, spot, "{scene:?} seed {seed}: standing human {i} has a goal elsewhere");
                for (j, &(start, goal, r)) in agents.iter().enumerate().filter(|&(j, _)| j != i + 1) {
                    // The layout's own test: squared distances against the squared minimum.
                    let min = radius + r + c.separation_margin;
                    let nearest_sq = (spot - start).norm_squared().min((spot - goal).norm_squared());
                    let nearest = nearest_sq.sqrt();
                    assert!(
                        nearest_sq >= min * min,
                        "{scene:?} seed {seed}: standing human {i} {nearest} m from agent {j}"
                    );
                    near_misses += usize::from(nearest < min + 0.5);
                }
            }
        }
    }
    // The rule is what keeps them apart: many stand within half a metre of the limit.
    assert!(near_misses > 100, "only {near_misses} standing humans came near a start or goal");
}

#[test]
fn everybody_or_nobody_stands_at_the_ends_of_the_share() {
    let mut c = SceneConfig::new("square").unwrap();
    c.standing_share = 1.0;
    let w = World::new(c.clone(), Stream::Test, 1).unwrap();
    assert!(w.human_standing().iter().all(|&s| s));
    c.standing_share = 0.0;
    let w = World::new(c, Stream::Test, 1).unwrap();
    assert!(w.human_standing().iter().all(|&s| !s));
}

/// Mean human speed over the last 10 s of 60 s of circle (5 humans), the robot waiting.
fn late_mean_speed(regoal: bool, seed: u64) -> f64 {
    let mut c = SceneConfig::new("circle").unwrap();
    c.human_regoal = regoal;
    c.time_limit = Some(70.0);
    // Humans that see the robot walk around it, so its waiting never ends the episode.
    c.robot_visible = true;
    let mut w = World::new(c, Stream::Test, seed).unwrap();
    let (mut sum, mut count) = (0.0, 0);
    for step in 0..240 {
        let _ = w.step(Vec2::zeros()).unwrap();
        assert_eq!(w.outcome(), Outcome::Running, "seed {seed} step {step}");
        if step >= 200 {
            sum += w.humans().iter().map(|h| h.velocity.norm()).sum::<f64>();
            count += w.humans().len();
        }
    }
    sum / count as f64
}

#[test]
fn with_human_regoal_the_crowd_never_clears() {
    for seed in 0..5 {
        let (on, off) = (late_mean_speed(true, seed), late_mean_speed(false, seed));
        // v_pref is 1 m/s: re-goaling walkers keep most of it, arrived ones stand.
        assert!(on > 0.5, "seed {seed}: regoal mean speed {on}");
        assert!(off < 0.05, "seed {seed}: mean speed without regoal {off}");
    }
}

#[test]
fn new_goals_follow_the_scenes_rule() {
    let mut c = SceneConfig::new("square").unwrap();
    c.human_regoal = true;
    c.time_limit = Some(100.0);
    c.robot_visible = true;
    let mut w = World::new(c, Stream::Val, 2).unwrap();
    let first: Vec<Vec2> = w.human_goals().to_vec();
    for _ in 0..200 {
        let _ = w.step(Vec2::zeros()).unwrap();
        assert!(w.human_goals().iter().all(|g| g.x.abs() <= 4.0 && g.y.abs() <= 4.0));
    }
    assert!(w.human_goals().iter().zip(&first).filter(|(a, b)| a != b).count() >= 3);

    let mut c = SceneConfig::new("concentric").unwrap();
    c.human_regoal = true;
    c.time_limit = Some(100.0);
    c.robot_visible = true;
    let mut w = World::new(c, Stream::Val, 2).unwrap();
    for _ in 0..300 {
        let _ = w.step(Vec2::zeros()).unwrap();
    }
    // Inner humans' new goals lie on the inner circle (radius 4), outer on the outer (8);
    // layout goals carry the start noise, so allow it.
    for (i, g) in w.human_goals().iter().enumerate() {
        let rho = if i < 5 { 4.0 } else { 8.0 };
        assert!((g.norm() - rho).abs() <= 0.5 * 2f64.sqrt() + 1e-9, "human {i}: {g:?}");
    }
}

#[test]
fn bad_crowd_values_are_refused_by_name() {
    let cases = [
        ("human_v_pref_max", 0.5),
        ("human_v_pref_max", 1.5), // above human_max_speed
        ("human_v_pref_max", f64::NAN),
        ("human_radius_max", 0.2),
        ("human_radius_max", f64::NAN),
        ("standing_share", 1.5),
        ("standing_share", -0.1),
        ("standing_share", f64::NAN),
    ];
    for (field, value) in cases {
        let mut c = SceneConfig::new("circle").unwrap();
        c.set(field, value).unwrap(); // numbers are range-checked by validate
        let err = c.validate().unwrap_err();
        assert_eq!(err.field(), Some(field), "{err}");
        assert!(err.to_string().contains(field), "{err}");
    }
    let mut c = SceneConfig::new("circle").unwrap();
    let err = c.set("human_regoal", 1.0).unwrap_err();
    assert_eq!(err.field(), Some("human_regoal"));
    // Equal ends are a range of one value, not an error.
    c.human_v_pref_max = Some(1.0);
    c.human_radius_max = Some(0.3);
    c.validate().unwrap();
}

/// `humans` in circle at `size`, the robot's responsibility fixed at 1 so that only who
/// sees it differs between a visible robot and one all humans see while it is invisible.
fn seen(humans: usize, size: f64, visible: bool, share: f64) -> SceneConfig {
    let mut c = SceneConfig::new("circle").unwrap();
    (c.humans, c.size, c.robot_visible, c.robot_seen_share) = (humans, size, visible, share);
    c.orca_responsibility = Some(1.0);
    c
}

#[test]
fn a_robot_every_human_sees_is_a_visible_one_and_nobody_seeing_it_an_invisible_one() {
    // 5 humans search by brute force, 60 through the kd-tree: both rules agree.
    for (humans, size) in [(5, 8.0), (60, 24.0)] {
        for seed in 0..5 {
            let visible = digest_after(seen(humans, size, true, 0.0), Stream::Test, seed, 40);
            assert_eq!(digest_after(seen(humans, size, false, 1.0), Stream::Test, seed, 40), visible);
            let hidden = digest_after(seen(humans, size, false, 0.0), Stream::Test, seed, 40);
            assert_ne!(hidden, visible, "{humans} humans, seed {seed}: seeing must matter");
        }
    }
}

#[test]
fn the_seen_share_picks_its_humans_by_seed_and_differs_from_both_ends() {
    let config = seen(10, 8.0, false, 0.4);
    assert_eq!(seeing_count(&config), 4);
    let (all, none) = (seen(10, 8.0, true, 0.0), seen(10, 8.0, false, 0.0));
    let differs = (0..10).filter(|&seed| {
        let some = digest_after(config.clone(), Stream::Val, seed, 40);
        some != digest_after(all.clone(), Stream::Val, seed, 40)
            && some != digest_after(none.clone(), Stream::Val, seed, 40)
    });
    assert!(differs.count() >= 5, "four humans that see the robot make another crowd");
    let mut both = seen(5, 8.0, true, 0.0);
    both.robot_seen_share = 0.5;
    let err = both.validate().unwrap_err().to_string();
    assert_eq!(err, "robot_seen_share must be 0 with robot_visible (every human sees a visible robot), got 0.5");
}
