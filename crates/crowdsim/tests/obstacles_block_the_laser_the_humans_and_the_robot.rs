//! Static obstacles: the laser reads exact segment hits, humans never cross walls, no
//! start or goal lies in one, touching one ends the episode, bad polygons are named.

use crowdsim::{
    LocalFrame, Obstacles, Outcome, Ring, SceneConfig, SimRng, Stream, Vec2, World, BEAMS, BEAM_DIRECTIONS,
};

fn rectangle(x0: f64, y0: f64, x1: f64, y1: f64) -> Ring {
    vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]]
}

fn cross(a: Vec2, b: Vec2) -> f64 {
    a.x * b.y - a.y * b.x
}

/// The first hit of the ray from the origin along unit `d` on segment `a..b`, solved
/// by hand (both endpoints included; a ray along the segment meets its nearer end).
fn analytic_hit(a: Vec2, b: Vec2, d: Vec2) -> Option<f64> {
    let e = b - a;
    let den = cross(d, e);
    if den == 0.0 {
        if cross(a, d) != 0.0 {
            return None;
        }
        let (ta, tb) = (a.dot(&d), b.dot(&d));
        return match (ta >= 0.0, tb >= 0.0) {
            (true, true) => Some(ta.min(tb)),
            (false, false) => None,
            _ => Some(0.0),
        };
    }
    let (t, s) = (cross(a, e) / den, cross(a, d) / den);
    (t >= 0.0 && (0.0..=1.0).contains(&s)).then_some(t)
}

/// Every beam of `obstacles.scan` from `origin` (frame toward `target`) against every
/// edge's analytic hit: within one `f32` rounding of the exact distance.
fn check_scan(obstacles: &Obstacles, origin: Vec2, target: Vec2, range: f64) -> usize {
    let frame = LocalFrame::toward(origin, target, Vec2::new(0.0, 1.0));
    let mut out = [range as f32; BEAMS];
    obstacles.scan(&frame, range, &mut out);
    let mut hits = 0;
    for (k, [dx, dy]) in BEAM_DIRECTIONS.iter().enumerate() {
        let d = Vec2::new(*dx, *dy);
        let mut best = f64::INFINITY;
        for polygon in obstacles.polygons() {
            for i in 0..polygon.len() {
                let (a, b) = (frame.point_to_local(polygon[i]), frame.point_to_local(polygon[(i + 1) % polygon.len()]));
                if let Some(t) = analytic_hit(a, b, d) {
                    best = best.min(t);
                }
            }
        }
        let reading = f64::from(out[k]);
        if best < range {
            hits += 1;
            let ulp = f64::from((best as f32).abs()) * f64::from(f32::EPSILON);
            assert!((reading - best).abs() <= ulp + 1e-12, "beam {k} from {origin:?}: read {reading}, exact {best}");
        } else {
            // Beyond the range (or no hit at all): the range, up to a hit at the bound.
            assert!(reading >= f64::from(range as f32) - 1e-6, "beam {k} from {origin:?}: read {reading}, no hit");
        }
    }
    hits
}

#[test]
fn laser_matches_analytic_segment_hits_at_random_poses() {
    let mut rng = SimRng::new(7, 0);
    let mut hits = 0;
    for _ in 0..300 {
        // A few random rectangles and a triangle, and a pose outside all of them.
        let mut rings = Vec::new();
        for _ in 0..3 {
            let (x, y) = (rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
            rings.push(rectangle(x, y, x + rng.uniform(0.1, 3.0), y + rng.uniform(0.1, 3.0)));
        }
        let (x, y) = (rng.uniform(-5.0, 5.0), rng.uniform(-5.0, 5.0));
        rings.push(vec![[x, y], [x + 2.0, y + 0.3], [x + 0.7, y + 1.9], [x, y]]);
        let obstacles = Obstacles::new(&rings).unwrap();
        let origin = Vec2::new(rng.uniform(-6.0, 6.0), rng.uniform(-6.0, 6.0));
        if obstacles.contains(origin) {
            continue;
        }
        let target = origin + rng.unit_vector();
        hits += check_scan(&obstacles, origin, target, 6.0);
    }
    assert!(hits > 10_000, "the poses must see the obstacles ({hits} beam hits)");
}

#[test]
fn grazing_and_corner_hits_are_exact() {
    // Beam 0 runs along local +y, beam 90 along -x, beam 45 along (-1, 1)/sqrt 2. With
    // the frame at the origin toward +y, local and world coincide.
    let (origin, up) = (Vec2::zeros(), Vec2::new(0.0, 1.0));
    let frame = LocalFrame::toward(origin, up, up);
    let scan = |rings: &[Ring]| {
        let mut out = [6.0f32; BEAMS];
        Obstacles::new(rings).unwrap().scan(&frame, 6.0, &mut out);
        out
    };
    // A corner on beam 0: the beam touches the diamond's lowest vertex and no more.
    let diamond = vec![[0.0, 2.0], [1.0, 3.0], [0.0, 4.0], [-1.0, 3.0], [0.0, 2.0]];
    assert_eq!(scan(std::slice::from_ref(&diamond))[0], 2.0);
    // An edge along beam 0: the beam grazes the square's left side from its corner.
    assert_eq!(scan(&[rectangle(0.0, 1.5, 1.0, 2.5)])[0], 1.5);
    // The far corner of a square on beam 45, through its near corner's diagonal.
    assert_eq!(scan(&[rectangle(-3.0, 3.0, -2.0, 4.0)])[45], 3.0 * std::f64::consts::SQRT_2 as f32);
    // A face hit straight on, and an edge seen end-on along beam 90.
    assert_eq!(scan(&[rectangle(-1.0, 5.0, 1.0, 5.5)])[0], 5.0);
    assert_eq!(scan(&[rectangle(-4.0, 0.0, -3.0, 1.0)])[90], 3.0);
    // Beyond the range a hit reads the range; from inside every beam reads 0.
    assert_eq!(scan(&[rectangle(-1.0, 7.0, 1.0, 8.0)])[0], 6.0);
    assert!(scan(&[rectangle(-1.0, -1.0, 1.0, 1.0)]).iter().all(|&r| r == 0.0));
    // The grazed cases also agree with the analytic reference on every beam.
    let corner_cases = [diamond, rectangle(0.0, 1.5, 1.0, 2.5), rectangle(-3.0, 3.0, -2.0, 4.0)];
    let _ = check_scan(&Obstacles::new(&corner_cases).unwrap(), origin, up, 6.0);
}

#[test]
fn humans_never_cross_walls_over_1000_seeds() {
    let mut steps_checked = 0u64;
    for (scene, seeds) in [("doorway", 400u64), ("crossing", 300), ("pillars", 300)] {
        let mut config = SceneConfig::new(scene).unwrap();
        config.humans = 10;
        config.human_regoal = true;
        config.robot_v_pref = 0.0; // the robot waits where the humans see it
        config.robot_visible = true;
        for seed in 0..seeds {
            let mut world = World::new(config.clone(), Stream::Train, seed).unwrap();
            let polygons = world.obstacles().polygons().to_vec();
            for _ in 0..60 {
                let before: Vec<Vec2> = world.humans().iter().map(|h| h.position).collect();
                if world.outcome() != Outcome::Running {
                    break;
                }
                let _ = world.step(Vec2::zeros()).unwrap();
                for (h, &from) in world.humans().iter().zip(&before) {
                    assert!(world.obstacles().clearance(h.position) > 0.0, "{scene}/{seed}: a human inside a wall");
                    for p in &polygons {
                        for i in 0..p.len() {
                            assert!(
                                !segments_cross(from, h.position, p[i], p[(i + 1) % p.len()]),
                                "{scene}/{seed}: a human stepped through a wall"
                            );
                        }
                    }
                }
                steps_checked += 1;
            }
        }
    }
    assert!(steps_checked > 40_000, "{steps_checked} steps");
}

/// Whether the open segments `p..q` and `a..b` properly cross.
fn segments_cross(p: Vec2, q: Vec2, a: Vec2, b: Vec2) -> bool {
    let side = |u: Vec2, v: Vec2, w: Vec2| cross(v - u, w - u);
    let (d1, d2) = (side(a, b, p), side(a, b, q));
    let (d3, d4) = (side(p, q, a), side(p, q, b));
    d1 * d2 < 0.0 && d3 * d4 < 0.0
}

#[test]
fn starts_and_goals_keep_clear_of_obstacles() {
    for scene in ["crossing", "doorway", "pillars"] {
        let mut config = SceneConfig::new(scene).unwrap();
        config.humans = 12;
        for seed in 0..1000 {
            let world = World::new(config.clone(), Stream::Test, seed).unwrap();
            let o = world.obstacles();
            let reach = config.robot_radius + config.separation_margin;
            assert!(o.clearance(world.robot_position()) >= reach, "{scene}/{seed}: robot start");
            assert!(o.clearance(world.robot_goal()) >= reach, "{scene}/{seed}: robot goal");
            for (h, g) in world.humans().iter().zip(world.human_goals()) {
                let reach = h.params.radius + config.separation_margin;
                assert!(o.clearance(h.position) >= reach && o.clearance(*g) >= reach, "{scene}/{seed}: a human");
            }
        }
    }
}

/// A circle world with one square pillar on every robot's straight line, no humans.
fn pillar_world(protect: bool, seed: u64) -> World {
    let mut config = SceneConfig::new("circle").unwrap();
    config.humans = 0;
    config.orca_protection = protect;
    config.obstacles = Some(vec![rectangle(-0.5, -0.5, 0.5, 0.5)]);
    World::new(config, Stream::Test, seed).unwrap()
}

#[test]
fn touching_an_obstacle_ends_the_episode_and_the_guard_keeps_clear() {
    for seed in 0..50 {
        // Unguarded, straight at the goal: a collision as the robot's disc reaches the pillar.
        let mut world = pillar_world(false, seed);
        let radius = world.config().robot_radius;
        while world.outcome() == Outcome::Running {
            let clear_before = world.obstacles().clearance(world.robot_position());
            assert!(clear_before >= radius);
            let _ = world.step(world.robot_goal() - world.robot_position()).unwrap();
        }
        assert_eq!(world.outcome(), Outcome::Collision, "seed {seed}");
        assert!(world.obstacles().clearance(world.robot_position()) < radius);

        // Guarded: ORCA's obstacle lines keep the disc off the pillar all episode.
        let mut world = pillar_world(true, seed);
        while world.outcome() == Outcome::Running {
            let _ = world.step(world.robot_goal() - world.robot_position()).unwrap();
            assert!(world.obstacles().clearance(world.robot_position()) >= radius - 1e-9, "seed {seed}");
        }
        assert_ne!(world.outcome(), Outcome::Collision, "seed {seed}");
    }
}

#[test]
fn bad_polygons_get_errors_naming_polygon_and_vertex() {
    let error = |ring: Ring| {
        let mut config = SceneConfig::new("circle").unwrap();
        config.obstacles = Some(vec![rectangle(3.0, 3.0, 3.5, 3.5), ring]);
        World::new(config, Stream::Test, 0).unwrap_err().to_string()
    };
    let open = error(vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0]]);
    assert!(
        open.starts_with("obstacles[1]: is open: its last vertex [1.0, 1.0] is not its first [0.0, 0.0]"),
        "{open}"
    );
    let bowtie = error(vec![[0.0, 0.0], [1.0, 1.0], [1.0, 0.0], [0.0, 1.0], [0.0, 0.0]]);
    assert_eq!(bowtie, "obstacles[1]: is self-intersecting: edges 0 and 2 cross or touch");
    let nan = error(vec![[0.0, 0.0], [1.0, f64::NAN], [1.0, 1.0], [0.0, 0.0]]);
    assert_eq!(nan, "obstacles[1]: vertex 1 must be finite, got [1, NaN]");
    // A start the robot cannot have: a wall around the whole circle.
    let mut config = SceneConfig::new("circle").unwrap();
    config.obstacles = Some(vec![rectangle(-10.0, -10.0, 10.0, 10.0)]);
    let walled = World::new(config, Stream::Test, 0).unwrap_err().to_string();
    assert!(walled.starts_with("obstacles: no robot start and goal clear of the obstacles"), "{walled}");
}
