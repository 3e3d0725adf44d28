//! Steps one of the bench's worlds a fixed number of times and prints a digest of every
//! observation and state it produced: a deterministic workload for instruction counts
//! (`valgrind --tool=callgrind`, immune to the machine's load) and a check that two
//! builds give the same bits.
//!
//! Run: `cargo run --release -p crowdsim --example step_count -- pillars20 64 100`
//! (world `circle20` or `pillars20`, batch size, steps). The digest covers the last
//! step's observations and every world's state; a fourth argument `every` makes it
//! cover every step's observations too (slower: it hashes each byte).
use crowdsim::{Batch, Fnv1a64, SceneConfig, Stream};

/// The bench's worlds (benches/step.rs): circle with 20 humans, or the pillars scene's
/// 20 edges with 20 never-clearing walkers.
fn config(name: &str) -> SceneConfig {
    let (scene, regoal) = match name {
        "circle20" => ("circle", false),
        "pillars20" => ("pillars", true),
        _ => panic!("world must be circle20 or pillars20, got {name}"),
    };
    let mut config = SceneConfig::new(scene).unwrap();
    config.humans = 20;
    config.human_regoal = regoal;
    config
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let name = args.first().map_or("circle20", String::as_str);
    let envs: usize = args.get(1).map_or(1, |a| a.parse().expect("batch size"));
    let steps: usize = args.get(2).map_or(100, |a| a.parse().expect("steps"));
    let every = match args.get(3).map(String::as_str) {
        None => false,
        Some("every") => true,
        Some(other) => panic!("the fourth argument may only be `every`, got {other}"),
    };
    let mut batch = Batch::new(config(name), Stream::Train, 0, envs).unwrap();
    let mut actions = vec![0.0f32; 2 * envs];
    let mut digest = Fnv1a64::new();
    for step in 0..steps {
        // The golden files' action rule: full speed straight at the final goal.
        for (w, a) in batch.worlds().iter().zip(actions.chunks_exact_mut(2)) {
            let d = w.robot_goal() - w.robot_position();
            a[0] = d.x as f32;
            a[1] = d.y as f32;
        }
        batch.step(&actions).unwrap();
        if !every && step + 1 < steps {
            continue;
        }
        for r in batch.laser().iter().chain(batch.vector()) {
            digest.write(&r.to_bits().to_le_bytes());
        }
        for w in batch.worlds() {
            digest.write_u64(w.state_digest());
        }
    }
    println!("{name} batch {envs}: {} env-steps, digest {:016x}", envs * steps, digest.finish());
}
