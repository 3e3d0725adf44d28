//! Whole-simulation behaviour: agents reach goals without contact, speeds stay bounded.
use orca::{AgentParams, Simulator, Vec2};

fn pref_toward(sim: &Simulator, i: usize, goal: Vec2) -> Vec2 {
    let d = goal - sim.agent(i).position;
    if d.norm() > 1.0 {
        d.normalize()
    } else {
        d
    }
}

fn min_gap(sim: &Simulator) -> f64 {
    let a = sim.agents();
    let mut gap = f64::INFINITY;
    for i in 0..a.len() {
        for j in i + 1..a.len() {
            gap = gap.min((a[i].position - a[j].position).norm() - a[i].params.radius - a[j].params.radius);
        }
    }
    gap
}

#[test]
fn two_agents_head_on_swap_without_contact() {
    // Perfectly mirrored agents deadlock in RVO2 too (it has no symmetry breaking);
    // a 5 cm lateral offset is enough for them to pass.
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let goals = [Vec2::new(4.0, 0.05), Vec2::new(-4.0, 0.0)];
    let _ = sim.add_agent(Vec2::new(-4.0, 0.05), Vec2::zeros()).unwrap();
    let _ = sim.add_agent(Vec2::new(4.0, 0.0), Vec2::zeros()).unwrap();
    for _ in 0..80 {
        for (i, g) in goals.iter().enumerate() {
            let v = pref_toward(&sim, i, *g);
            sim.set_pref_velocity(i, v).unwrap();
        }
        sim.step();
        assert!(min_gap(&sim) > -1e-9, "contact at t={}", sim.global_time());
    }
    for (i, g) in goals.iter().enumerate() {
        assert!((sim.agent(i).position - g).norm() < 0.05, "agent {i} at {:?}", sim.agent(i).position);
    }
}

#[test]
fn twenty_agents_on_a_circle_reach_their_antipodes_without_overlap() {
    // Mirror-symmetric crowds deadlock or crush at the centre in RVO2 as well; a small
    // keep-right bias of the preferred velocity (0.3 rad while far from the goal) lets
    // them flow round each other, and at dt = 0.1 s ORCA's guarantee then holds.
    let mut sim = Simulator::new(0.1, AgentParams::default()).unwrap();
    let n = 20;
    let mut goals = Vec::new();
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64 + 0.02 * (7.0 * i as f64).sin();
        let p = 8.0 * Vec2::new(a.cos(), a.sin());
        let _ = sim.add_agent(p, Vec2::zeros()).unwrap();
        goals.push(-p);
    }
    let keep_right = nalgebra::Rotation2::new(0.3);
    for _ in 0..1200 {
        for (i, g) in goals.iter().enumerate() {
            let v = pref_toward(&sim, i, *g);
            let v = if (g - sim.agent(i).position).norm() > 1.0 { keep_right * v } else { v };
            sim.set_pref_velocity(i, v).unwrap();
        }
        sim.step();
        assert!(min_gap(&sim) > -1e-6, "overlap {} at t={}", min_gap(&sim), sim.global_time());
        for a in sim.agents() {
            assert!(a.velocity.norm() <= a.params.max_speed + 1e-9, "speed {}", a.velocity.norm());
        }
    }
    for (i, g) in goals.iter().enumerate() {
        assert!((sim.agent(i).position - g).norm() < 0.05, "agent {i} did not arrive: {:?}", sim.agent(i).position);
    }
}

#[test]
fn an_agent_walking_into_a_wall_stops_at_it() {
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    // A counter-clockwise square from x = 1 to 3.
    let _ = sim
        .add_obstacle(&[Vec2::new(1.0, -1.0), Vec2::new(3.0, -1.0), Vec2::new(3.0, 1.0), Vec2::new(1.0, 1.0)])
        .unwrap();
    sim.process_obstacles();
    let a = sim.add_agent(Vec2::new(-2.0, 0.0), Vec2::zeros()).unwrap();
    for _ in 0..60 {
        sim.set_pref_velocity(a, Vec2::new(1.0, 0.0)).unwrap();
        sim.step();
        assert!(sim.agent(a).position.x < 1.0 - 0.3 + 1e-6, "entered the wall: {:?}", sim.agent(a).position);
    }
    assert!(sim.agent(a).position.x > 0.0, "it did walk up to the wall");
}
