//! One ORCA step of a circle crossing: N agents on a circle walk to their antipodes.
//!
//! A crowd stepped on and on drifts into a static end state, so each measured step
//! starts from a snapshot taken along one whole crossing (16 phases, from the start
//! through the crush in the middle to arrival); the snapshot copy is not timed.
use criterion::{criterion_group, criterion_main, BatchSize, BenchmarkId, Criterion, Throughput};
use orca::{AgentParams, Simulator, Vec2};
use std::hint::black_box;

const PHASES: usize = 16;

fn set_prefs(sim: &mut Simulator, goals: &[Vec2]) {
    for (i, g) in goals.iter().enumerate() {
        let d = g - sim.agent(i).position;
        let v = if d.norm() > 1.0 { d.normalize() } else { d };
        sim.set_pref_velocity(i, v).unwrap();
    }
}

/// Snapshots along one crossing, preferred velocities set, ready to step.
fn crossing_snapshots(n: usize) -> Vec<Simulator> {
    // 1 m of arc per agent, as the Python benchmark.
    let radius = (n as f64 / std::f64::consts::TAU).max(4.0);
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let mut goals = Vec::with_capacity(n);
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64;
        let p = radius * Vec2::new(a.cos(), a.sin());
        let _ = sim.add_agent(p, Vec2::zeros()).unwrap();
        goals.push(-p);
    }
    let steps = (1.5 * 2.0 * radius / 0.25) as usize;
    let mut snapshots = Vec::with_capacity(PHASES);
    for k in 0..steps {
        set_prefs(&mut sim, &goals);
        if k % (steps / PHASES) == 0 && snapshots.len() < PHASES {
            snapshots.push(sim.clone());
        }
        sim.step();
    }
    snapshots
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("orca_circle_step");
    for &n in &[5usize, 50, 500, 2000] {
        let snapshots = crossing_snapshots(n);
        let _ = group.throughput(Throughput::Elements(n as u64));
        let _ = group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            let mut phase = 0;
            b.iter_batched(
                || {
                    phase = (phase + 1) % snapshots.len();
                    snapshots[phase].clone()
                },
                |mut sim| {
                    sim.step();
                    black_box(sim)
                },
                BatchSize::SmallInput,
            );
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
