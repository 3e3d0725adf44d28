//! Circle crossing: N agents on a circle walk to their antipodes.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion, Throughput};
use orca::{AgentParams, Simulator, Vec2};
use std::hint::black_box;

fn circle(n: usize) -> (Simulator, Vec<Vec2>) {
    // Circumference leaves 1 m per agent, so the start is never crowded.
    let radius = (n as f64 / std::f64::consts::TAU).max(4.0);
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let mut goals = Vec::with_capacity(n);
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        let p = radius * Vec2::new(a.cos(), a.sin());
        let _ = sim.add_agent(p, Vec2::zeros()).unwrap();
        goals.push(-p);
    }
    (sim, goals)
}

fn set_prefs(sim: &mut Simulator, goals: &[Vec2]) {
    for (i, g) in goals.iter().enumerate() {
        let d = g - sim.agent(i).position;
        let v = if d.norm() > 1.0 { d.normalize() } else { d };
        sim.set_pref_velocity(i, v).unwrap();
    }
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("orca_circle_step");
    for &n in &[5usize, 50, 500, 2000] {
        let _ = group.throughput(Throughput::Elements(n as u64));
        let _ = group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, &n| {
            let (mut sim, goals) = circle(n);
            // Walk part-way in so the crowd is interacting, not just starting.
            for _ in 0..20 {
                set_prefs(&mut sim, &goals);
                sim.step();
            }
            b.iter(|| {
                set_prefs(&mut sim, &goals);
                sim.step();
                black_box(sim.agent(0).position)
            });
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
