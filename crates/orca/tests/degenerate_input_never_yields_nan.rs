//! Inputs that break naive ORCA: every output must stay finite and deterministic.
use orca::{AgentParams, Simulator, Vec2};
use proptest::prelude::*;

fn finite(v: Vec2) -> bool {
    v.x.is_finite() && v.y.is_finite()
}

#[test]
fn coincident_agents_separate_along_opposite_directions() {
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let a = sim.add_agent(Vec2::new(1.0, 1.0), Vec2::zeros()).unwrap();
    let b = sim.add_agent(Vec2::new(1.0, 1.0), Vec2::zeros()).unwrap();
    sim.step();
    let (va, vb) = (sim.agent(a).velocity, sim.agent(b).velocity);
    assert!(finite(va) && finite(vb));
    assert!(va.x < 0.0 && vb.x > 0.0, "{va:?} {vb:?}");
    let mut again = Simulator::new(0.25, AgentParams::default()).unwrap();
    let _ = again.add_agent(Vec2::new(1.0, 1.0), Vec2::zeros()).unwrap();
    let _ = again.add_agent(Vec2::new(1.0, 1.0), Vec2::zeros()).unwrap();
    again.step();
    assert_eq!(again.agent(a).velocity.x.to_bits(), va.x.to_bits(), "no randomness");
}

#[test]
fn zero_max_speed_stays_put() {
    let params = AgentParams { max_speed: 0.0, ..AgentParams::default() };
    let mut sim = Simulator::new(0.25, params).unwrap();
    let a = sim.add_agent(Vec2::new(0.0, 0.0), Vec2::zeros()).unwrap();
    let _ = sim.add_agent(Vec2::new(0.3, 0.0), Vec2::zeros()).unwrap();
    sim.set_pref_velocity(a, Vec2::new(1.0, 0.0)).unwrap();
    sim.step();
    assert_eq!(sim.agent(a).velocity, Vec2::zeros());
}

#[test]
fn an_agent_inside_an_obstacle_gets_a_finite_velocity() {
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let _ = sim
        .add_obstacle(&[Vec2::new(-1.0, -1.0), Vec2::new(1.0, -1.0), Vec2::new(1.0, 1.0), Vec2::new(-1.0, 1.0)])
        .unwrap();
    sim.process_obstacles();
    for p in [Vec2::zeros(), Vec2::new(0.9, 0.0), Vec2::new(1.0, 1.0), Vec2::new(1.1, 0.0)] {
        let a = sim.add_agent(p, Vec2::new(0.3, 0.2)).unwrap();
        sim.set_pref_velocity(a, Vec2::new(-1.0, 0.5)).unwrap();
    }
    for _ in 0..10 {
        sim.step();
        assert!(sim.agents().iter().all(|a| finite(a.velocity) && finite(a.position)));
    }
}

#[test]
fn bad_parameters_are_rejected_with_their_name() {
    let err = Simulator::new(0.0, AgentParams::default()).unwrap_err();
    assert!(err.to_string().contains("time_step"), "{err}");
    let err = Simulator::new(0.25, AgentParams { radius: -1.0, ..AgentParams::default() }).unwrap_err();
    assert!(err.to_string().contains("radius"), "{err}");
    let err = Simulator::new(0.25, AgentParams { time_horizon: f64::NAN, ..AgentParams::default() }).unwrap_err();
    assert!(err.to_string().contains("time_horizon"), "{err}");
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let err = sim.add_agent(Vec2::new(f64::NAN, 0.0), Vec2::zeros()).unwrap_err();
    assert!(err.to_string().contains("position"), "{err}");
    let err = sim.add_obstacle(&[Vec2::zeros()]).unwrap_err();
    assert!(err.to_string().contains("2 vertices"), "{err}");
    let err = sim.set_pref_velocity(7, Vec2::zeros()).unwrap_err();
    assert!(err.to_string().contains("7"), "{err}");
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 200, ..ProptestConfig::default() })]

    #[test]
    fn random_crowds_stay_finite_and_within_max_speed(
        agents in prop::collection::vec(
            ((-5.0f64..5.0, -5.0f64..5.0), (-1.5f64..1.5, -1.5f64..1.5), (-2.0f64..2.0, -2.0f64..2.0), 0.0f64..2.0),
            1..30,
        ),
        steps in 1usize..8,
    ) {
        let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
        for ((px, py), (vx, vy), _, max_speed) in &agents {
            let params = AgentParams { max_speed: *max_speed, ..AgentParams::default() };
            let _ = sim.add_agent_with(Vec2::new(*px, *py), Vec2::new(*vx, *vy), params).unwrap();
        }
        for _ in 0..steps {
            for (i, (_, _, (gx, gy), _)) in agents.iter().enumerate() {
                sim.set_pref_velocity(i, Vec2::new(*gx, *gy)).unwrap();
            }
            sim.step();
            for a in sim.agents() {
                prop_assert!(finite(a.velocity) && finite(a.position));
                prop_assert!(a.velocity.norm() <= a.params.max_speed * (1.0 + 1e-9) + 1e-12,
                    "speed {} > {}", a.velocity.norm(), a.params.max_speed);
            }
        }
    }
}
