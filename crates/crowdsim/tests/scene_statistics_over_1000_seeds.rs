//! Over 1000 seeds, every scene lays out starts and goals as SPEC section 2 says.

use crowdsim::{generate, Layout, Obstacles, Scenario, SceneConfig, Stream};

const SEEDS: u64 = 1000;
const NOISE_REACH: f64 = 0.5 * std::f64::consts::SQRT_2;

fn layouts(scene: &str) -> (SceneConfig, Vec<Layout>) {
    let config = SceneConfig::new(scene).unwrap();
    let layouts = (0..SEEDS)
        .map(|seed| {
            generate(&config, &Obstacles::default(), &mut Scenario::new(&config, Stream::Train, seed).rng()).unwrap()
        })
        .collect();
    (config, layouts)
}

/// Every pair of starts and every pair of goals at least 2R + 0.2 apart.
fn assert_separated(l: &Layout) {
    let starts: Vec<_> = std::iter::once(l.robot_start).chain(l.human_starts.iter().copied()).collect();
    let goals: Vec<_> = std::iter::once(l.robot_goal).chain(l.human_goals.iter().copied()).collect();
    for set in [&starts, &goals] {
        for i in 0..set.len() {
            for j in 0..i {
                assert!((set[i] - set[j]).norm() >= 0.8 - 1e-12, "{i}-{j}: {}", (set[i] - set[j]).norm());
            }
        }
    }
}

fn check_circle_rule(l: &Layout, robot_rho: f64, human_rho: &[f64]) {
    assert!((l.robot_start.norm() - robot_rho).abs() < 1e-12, "robot exactly on its circle");
    assert_eq!(l.robot_goal, -l.robot_start, "robot goal antipodal");
    for (i, (s, g)) in l.human_starts.iter().zip(&l.human_goals).enumerate() {
        assert_eq!(*g, -*s, "human goal is the reflection of the perturbed start");
        let r = s.norm();
        assert!((r - human_rho[i]).abs() <= NOISE_REACH + 1e-12, "human {i} at {r}");
    }
    assert_separated(l);
}

#[test]
fn squeeze_and_circle_follow_the_circle_rule() {
    for (scene, humans) in [("squeeze", 1usize), ("circle", 5)] {
        let (config, layouts) = layouts(scene);
        let mut noise_seen = [false; 2];
        let mut mean_angle = [0.0f64; 2];
        for l in &layouts {
            assert_eq!(l.human_starts.len(), humans);
            check_circle_rule(l, 4.0, &vec![4.0; humans]);
            // The noise reaches both signs, up to 0.5 per axis.
            for s in &l.human_starts {
                let dev = s.norm() - 4.0;
                noise_seen[usize::from(dev > 0.0)] = true;
            }
            mean_angle[0] += l.robot_start.x;
            mean_angle[1] += l.robot_start.y;
        }
        assert!(noise_seen[0] && noise_seen[1]);
        // Uniform angles: the mean start is near the centre (4 / sqrt(1000) ~ 0.13 per axis sd).
        let n = layouts.len() as f64;
        assert!(mean_angle[0].abs() / n < 0.5 && mean_angle[1].abs() / n < 0.5, "{scene}: {mean_angle:?}");
        assert_eq!(config.humans, humans);
    }
}

#[test]
fn square_starts_and_goals_stay_in_bounds_and_the_robot_travels_a_quarter() {
    let (config, layouts) = layouts("square");
    let half = config.size / 2.0;
    let mut shortest = f64::INFINITY;
    for l in &layouts {
        let all = [l.robot_start, l.robot_goal]
            .into_iter()
            .chain(l.human_starts.iter().copied())
            .chain(l.human_goals.iter().copied());
        for p in all {
            assert!(p.x.abs() <= half && p.y.abs() <= half, "{p:?}");
        }
        let travel = (l.robot_goal - l.robot_start).norm();
        assert!(travel >= config.size / 4.0);
        shortest = shortest.min(travel);
        assert_separated(l);
    }
    // The bound is active: some seeds come close to it.
    assert!(shortest < config.size / 4.0 + 0.2, "{shortest}");
}

#[test]
fn concentric_puts_the_robot_on_the_outer_circle_and_humans_on_both() {
    let (config, layouts) = layouts("concentric");
    assert_eq!(config.humans, 10);
    let rho: Vec<f64> = (0..10).map(|i| if i < 5 { 4.0 } else { 8.0 }).collect();
    for l in &layouts {
        check_circle_rule(l, 8.0, &rho);
    }
}

#[test]
fn streams_and_seeds_give_different_layouts_and_names_give_the_same() {
    let config = SceneConfig::new("circle").unwrap();
    let draw = |stream, seed| {
        generate(&config, &Obstacles::default(), &mut Scenario::new(&config, stream, seed).rng()).unwrap()
    };
    assert_eq!(draw(Stream::Test, 7), draw(Stream::Test, 7));
    assert_ne!(draw(Stream::Test, 7), draw(Stream::Train, 7));
    assert_ne!(draw(Stream::Test, 7), draw(Stream::Val, 7));
    assert_ne!(draw(Stream::Test, 7), draw(Stream::Test, 8));
    let mut keys: Vec<u64> = (0..SEEDS).map(|s| Scenario::new(&config, Stream::Test, s).key()).collect();
    keys.sort_unstable();
    keys.dedup();
    assert_eq!(keys.len(), SEEDS as usize);
}
