//! Env-steps per second of a batch with the full 9 x 360 observation in the low-level
//! frame (SPEC's circle; with 20 humans the crowd fields on: `crowd20`; 20 humans among
//! the pillars scene's 20 obstacle edges: `pillars20`), and the laser alone. Run: `cargo bench -p crowdsim`.
use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use crowdsim::{scan, Batch, SceneConfig, Stream, Vec2, World, BEAMS};

fn circle(humans: usize) -> SceneConfig {
    let mut config = SceneConfig::new("circle").unwrap();
    config.humans = humans;
    config
}

/// `circle(humans)` with every crowd field on (docs/worlds.md): speeds in [1, 1.5),
/// radii in [0.3, 0.35), a fifth of the humans standing, walkers re-goaling.
fn crowd(humans: usize) -> SceneConfig {
    let mut config = circle(humans);
    config.human_max_speed = 1.5;
    config.human_v_pref_max = Some(1.5);
    config.human_radius_max = Some(0.35);
    config.standing_share = 0.2;
    config.human_regoal = true;
    config
}

/// The pillars scene (5 square pillars, 20 edges) with `humans` never-clearing walkers.
fn pillars(humans: usize) -> SceneConfig {
    let mut config = SceneConfig::new("pillars").unwrap();
    config.humans = humans;
    config.human_regoal = true;
    config
}

/// The golden files' action rule: full speed straight at the final goal.
fn toward_goals(batch: &Batch, actions: &mut [f32]) {
    for (w, a) in batch.worlds().iter().zip(actions.chunks_exact_mut(2)) {
        let d = w.robot_goal() - w.robot_position();
        a[0] = d.x as f32;
        a[1] = d.y as f32;
    }
}

fn env_steps(c: &mut Criterion) {
    let mut group = c.benchmark_group("env_step_full_obs");
    let _ = group.measurement_time(Duration::from_secs(4)).warm_up_time(Duration::from_secs(1));
    let worlds = [
        ("circle", 5usize, circle(5)),
        ("circle", 20, circle(20)),
        ("crowd", 20, crowd(20)),
        ("pillars", 20, pillars(20)),
    ];
    for (name, humans, config) in worlds {
        for &b in &[1usize, 64] {
            let _ = group.throughput(Throughput::Elements(b as u64));
            let id = BenchmarkId::new(format!("{name}{humans}"), format!("batch{b}"));
            let _ = group.bench_function(id, |bench| {
                let mut batch = Batch::new(config.clone(), Stream::Train, 0, b).unwrap();
                let mut actions = vec![0.0f32; 2 * b];
                bench.iter(|| {
                    toward_goals(&batch, &mut actions);
                    batch.step(&actions).unwrap();
                    black_box(batch.laser()[0])
                });
            });
        }
    }
    group.finish();
}

fn laser(c: &mut Criterion) {
    let mut group = c.benchmark_group("laser_frame");
    for &humans in &[5usize, 20] {
        // Discs from a mid-episode circle crossing, seen from the robot.
        let mut world = World::new(circle(humans), Stream::Train, 3).unwrap();
        for _ in 0..12 {
            let d = world.robot_goal() - world.robot_position();
            let _ = world.step(d).unwrap();
        }
        let frame = world.low_level_frame();
        let centres: Vec<Vec2> = world.humans().iter().map(|h| frame.point_to_local(h.position)).collect();
        let _ = group.throughput(Throughput::Elements(1));
        let _ = group.bench_with_input(BenchmarkId::new("discs", humans), &centres, |bench, centres| {
            let mut out = [0.0f32; BEAMS];
            bench.iter(|| {
                scan(black_box(centres).iter().copied(), 0.3, 6.0, &mut out);
                black_box(out[0])
            });
        });
    }
    group.finish();
}

criterion_group!(benches, env_steps, laser);
criterion_main!(benches);
