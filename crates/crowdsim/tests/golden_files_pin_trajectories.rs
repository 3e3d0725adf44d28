//! The golden files in `tests/golden/` pin scenario layouts and trajectories bit for bit.
//! `cargo test` checks them; `HRLNAV_BLESS=1 cargo test -p crowdsim --test
//! golden_files_pin_trajectories` rewrites them (a deliberate, visible change).

use std::path::PathBuf;

use crowdsim::{Fnv1a64, Outcome, SceneConfig, SceneKind, Stream, Vec2, World, LASER_LEN, VECTOR_LEN};
use serde_json::{json, Value};

/// Steps taken after the initial state (fewer if the episode ends first).
const STEPS: u32 = 40;
const FORMAT: &str = "hrlnav-crowdsim-golden-v1";
const FILE: &str = "crowdsim_scenarios.json";

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden").join(FILE)
}

/// The fixed action rule: the vector from the robot to its final goal, rounded to
/// `f32` as every batch action is (so Python reproduces it through `BatchSim`); the
/// world clips it to `robot_v_pref`.
fn action(world: &World) -> Vec2 {
    let d = world.robot_goal() - world.robot_position();
    Vec2::new(f64::from(d.x as f32), f64::from(d.y as f32))
}

fn hex(x: u64) -> String {
    format!("{x:016x}")
}

/// FNV-1a 64 over the little-endian `f32` bit patterns of the low-level observation:
/// the 9 x 360 laser (channel-major), then the 5-number vector.
fn observation_digest(world: &World) -> String {
    let (mut laser, mut vector) = (vec![0.0f32; LASER_LEN], [0.0f32; VECTOR_LEN]);
    world.observe(world.subgoal(), &mut laser, &mut vector).unwrap();
    let mut h = Fnv1a64::new();
    for x in laser.iter().chain(&vector) {
        h.write(&x.to_bits().to_le_bytes());
    }
    hex(h.finish())
}

fn xy(v: Vec2) -> Value {
    json!([v.x, v.y])
}

/// One golden case: scene, config overrides, stream, seed.
type Case = (SceneKind, Vec<(&'static str, Value)>, Stream, u64);

/// Every case: each scene in each stream at seeds 0, 1, 499, plus three variants.
fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for scene in SceneKind::ALL {
        for stream in Stream::ALL {
            for seed in [0u64, 1, 499] {
                out.push((scene, vec![], stream, seed));
            }
        }
    }
    out.push((SceneKind::Circle, vec![("robot_visible", json!(true))], Stream::Test, 3));
    out.push((SceneKind::Squeeze, vec![("orca_protection", json!(false))], Stream::Test, 5));
    out.push((SceneKind::Circle, vec![("size", json!(16.0)), ("humans", json!(8))], Stream::Val, 2));
    // The crowd fields (docs/worlds.md), each on its own, then all together.
    let faster = vec![("human_max_speed", json!(1.5)), ("human_v_pref_max", json!(1.5))];
    out.push((SceneKind::Circle, faster, Stream::Test, 4));
    out.push((SceneKind::Circle, vec![("human_radius_max", json!(0.5))], Stream::Test, 6));
    out.push((SceneKind::Square, vec![("standing_share", json!(0.4))], Stream::Val, 7));
    // A slow robot, so that the humans arrive and take new goals within the 40 steps.
    let regoal = vec![("human_regoal", json!(true)), ("robot_v_pref", json!(0.5))];
    out.push((SceneKind::Square, regoal.clone(), Stream::Train, 8));
    let seen = [("size", json!(6.0)), ("robot_visible", json!(true))];
    out.push((SceneKind::Circle, [&regoal[..], &seen[..]].concat(), Stream::Test, 9));
    let all = vec![
        ("human_max_speed", json!(1.3)),
        ("human_v_pref_max", json!(1.3)),
        ("human_radius_max", json!(0.45)),
        ("standing_share", json!(0.3)),
        ("human_regoal", json!(true)),
    ];
    out.push((SceneKind::Concentric, all, Stream::Train, 10));
    // Two of five humans see the invisible robot.
    out.push((SceneKind::Circle, vec![("robot_seen_share", json!(0.4))], Stream::Test, 13));
    // Obstacles given in the config: a pillar on the robot's straight line, which the
    // guard steers around and, unguarded, the robot walks into.
    let pillar = ("obstacles", json!([[[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5], [-0.5, -0.5]]]));
    out.push((SceneKind::Circle, vec![pillar.clone()], Stream::Test, 11));
    out.push((SceneKind::Circle, vec![pillar, ("orca_protection", json!(false))], Stream::Test, 11));
    // The benchmark's world: 20 humans among 20 pillar edges, never clearing.
    let dense = vec![("humans", json!(20)), ("human_regoal", json!(true))];
    out.push((SceneKind::Pillars, dense, Stream::Train, 12));
    // Humans who are not always there: a count drawn from 3..=10; half the crowd
    // entering from the edge (a slow robot, so that some enter and leave within the 40
    // steps); both among the crossing's blocks.
    out.push((SceneKind::Circle, vec![("humans", json!(10)), ("humans_min", json!(3))], Stream::Test, 14));
    let entering = vec![
        ("humans", json!(8)),
        ("human_entry_share", json!(0.5)),
        ("human_entry_window", json!(2.0)),
        ("robot_v_pref", json!(0.5)),
    ];
    out.push((SceneKind::Square, entering, Stream::Train, 15));
    let both = vec![
        ("humans", json!(10)),
        ("humans_min", json!(4)),
        ("human_entry_share", json!(0.5)),
        ("human_entry_window", json!(3.0)),
    ];
    out.push((SceneKind::Crossing, both, Stream::Val, 16));
    out
}

/// A JSON ring list as the config's obstacles.
fn rings(value: &Value) -> Vec<crowdsim::Ring> {
    serde_json::from_value(value.clone()).expect("obstacles are [[[x, y], ...], ...]")
}

fn apply(config: &mut SceneConfig, overrides: &[(&str, Value)]) {
    for (field, value) in overrides {
        match value {
            Value::Bool(b) => config.set(field, *b).unwrap(),
            Value::Number(n) => config.set(field, n.as_f64().unwrap()).unwrap(),
            Value::Array(_) if *field == "obstacles" => config.obstacles = Some(rings(value)),
            other => panic!("unsupported override {other}"),
        }
    }
}

fn case_value(scene: SceneKind, overrides: &[(&str, Value)], stream: Stream, seed: u64) -> Value {
    let mut config = SceneConfig::for_scene(scene);
    apply(&mut config, overrides);
    let mut world = World::new(config, stream, seed).unwrap();
    let initial = json!({
        "robot": { "position": xy(world.robot_position()), "goal": xy(world.robot_goal()) },
        "humans": world
            .humans()
            .iter()
            .zip(world.human_goals())
            .map(|(h, g)| json!({ "position": xy(h.position), "goal": xy(*g) }))
            .collect::<Vec<_>>(),
        "digest": hex(world.state_digest()),
        "observation_digest": observation_digest(&world),
    });
    while world.steps() < STEPS && world.outcome() == Outcome::Running {
        let _ = world.step(action(&world)).unwrap();
    }
    let m = world.metrics();
    json!({
        "name": world.scenario().to_string(),
        "scenario": {
            "scene": scene.name(),
            "size": world.config().size,
            "humans": world.config().humans,
            "stream": stream.name(),
            "seed": seed,
        },
        "overrides": overrides.iter().map(|(k, v)| (k.to_string(), v.clone())).collect::<serde_json::Map<_, _>>(),
        "scenario_key": hex(world.scenario().key()),
        "initial": initial,
        "after": {
            "steps": world.steps(),
            "outcome": world.outcome().name(),
            "digest": hex(world.state_digest()),
            "observation_digest": observation_digest(&world),
            "robot_position": xy(world.robot_position()),
            "energy": m.energy,
            "path_length": m.path_length,
        },
    })
}

fn expected() -> Value {
    json!({
        "format": FORMAT,
        "steps": STEPS,
        "action_rule": "robot preferred velocity = float32(robot_goal - robot_position), clipped to robot_v_pref",
        "cases": cases().iter().map(|(s, o, st, seed)| case_value(*s, o, *st, *seed)).collect::<Vec<_>>(),
    })
}

#[test]
fn golden_scenarios_match_bit_for_bit() {
    let expected = expected();
    let path = golden_path();
    if std::env::var("HRLNAV_BLESS").is_ok_and(|v| v == "1") {
        let text = serde_json::to_string_pretty(&expected).unwrap() + "\n";
        std::fs::write(&path, text).unwrap();
        eprintln!("blessed {}", path.display());
        return;
    }
    let text = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e}; run with HRLNAV_BLESS=1 to create it", path.display()));
    let stored: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(stored["format"], expected["format"]);
    assert_eq!(stored["steps"], expected["steps"]);
    let (stored_cases, expected_cases) = (stored["cases"].as_array().unwrap(), expected["cases"].as_array().unwrap());
    assert_eq!(stored_cases.len(), expected_cases.len(), "number of cases");
    for (s, e) in stored_cases.iter().zip(expected_cases) {
        let name = &e["name"];
        for key in ["scenario", "overrides", "scenario_key", "initial", "after"] {
            assert_eq!(s[key], e[key], "case {name}: {key} differs from the golden file");
        }
    }
}

#[test]
fn golden_file_covers_every_scene_and_stream() {
    let text = std::fs::read_to_string(golden_path()).unwrap();
    let stored: Value = serde_json::from_str(&text).unwrap();
    let cases = stored["cases"].as_array().unwrap();
    for scene in SceneKind::ALL {
        for stream in Stream::ALL {
            assert!(
                cases
                    .iter()
                    .any(|c| c["scenario"]["scene"] == scene.name() && c["scenario"]["stream"] == stream.name()),
                "{scene}/{stream} missing"
            );
        }
    }
    // Trajectories must actually move: a digest that never changes pins nothing.
    assert!(cases.iter().all(|c| c["initial"]["digest"] != c["after"]["digest"]));
}
