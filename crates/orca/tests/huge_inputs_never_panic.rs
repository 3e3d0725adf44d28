//! Finite input never panics: values past the documented bounds are rejected by name,
//! values written around the checks still give finite velocities, and inputs at the
//! bounds themselves stay finite.
use orca::{
    compute_new_velocities, linear_program1, linear_program2, Agent, AgentParams, Line, ObstacleSet, OrcaError,
    Simulator, Vec2, Workspace, MAX_COORDINATE, MAX_DISTANCE, MAX_SPEED, MAX_TIME, MIN_TIME,
};
use proptest::prelude::*;

fn finite(v: Vec2) -> bool {
    v.x.is_finite() && v.y.is_finite()
}

fn named(e: &OrcaError) -> &str {
    match e {
        OrcaError::InvalidParameter { name, .. }
        | OrcaError::NonFiniteVector { name, .. }
        | OrcaError::VectorOutOfRange { name, .. } => name,
        _ => "",
    }
}

#[test]
fn a_huge_safety_margin_is_rejected_by_name() {
    let params = AgentParams { safety_margin: 1e200, ..AgentParams::default() };
    let e = Simulator::new(0.25, params).unwrap_err();
    assert_eq!(named(&e), "safety_margin");
    assert!(e.to_string().contains("1e6"), "{e}");
}

#[test]
fn out_of_range_parameters_are_named() {
    let d = AgentParams::default();
    for (name, params) in [
        ("neighbor_dist", AgentParams { neighbor_dist: 1e7, ..d }),
        ("radius", AgentParams { radius: f64::MAX, ..d }),
        ("max_speed", AgentParams { max_speed: 1e300, ..d }),
        ("time_horizon", AgentParams { time_horizon: 1e-300, ..d }),
        ("time_horizon_obst", AgentParams { time_horizon_obst: 1e5, ..d }),
        ("imminent_horizon", AgentParams { imminent_horizon: 5e-324, ..d }),
        ("responsibility", AgentParams { responsibility: -0.0, ..d }),
    ] {
        let e = params.validate().unwrap_err();
        assert_eq!(named(&e), name, "{e}");
    }
    for dt in [0.0, 1e-300, 1e300, f64::MAX] {
        let e = Simulator::new(dt, d).unwrap_err();
        assert_eq!(named(&e), "time_step", "{e}");
    }
}

#[test]
fn huge_vectors_are_rejected_by_name() {
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let e = sim.add_agent(Vec2::zeros(), Vec2::new(1e160, 0.0)).unwrap_err();
    assert_eq!(named(&e), "velocity", "{e}");
    let e = sim.add_agent(Vec2::new(0.0, -1e7), Vec2::zeros()).unwrap_err();
    assert_eq!(named(&e), "position", "{e}");
    let a = sim.add_agent(Vec2::zeros(), Vec2::zeros()).unwrap();
    let e = sim.set_pref_velocity(a, Vec2::new(f64::MAX, 0.0)).unwrap_err();
    assert_eq!(named(&e), "pref_velocity", "{e}");
    let e = sim.add_obstacle(&[Vec2::new(0.0, 0.0), Vec2::new(1e300, 0.0)]).unwrap_err();
    assert_eq!(named(&e), "obstacle vertex", "{e}");
    let e = sim.add_obstacle(&[Vec2::new(0.0, 0.0), Vec2::new(5e-324, 0.0)]).unwrap_err();
    assert!(matches!(e, OrcaError::DegenerateEdge { index: 0 }), "{e}");
}

#[test]
fn huge_velocities_written_unchecked_still_step_finitely() {
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    for k in 0..60 {
        let _ = sim.add_agent(Vec2::new(k as f64 * 0.1, 0.0), Vec2::zeros()).unwrap();
    }
    sim.agent_mut(3).unwrap().velocity = Vec2::new(1e160, -1e160);
    sim.agent_mut(4).unwrap().params.safety_margin = 1e200;
    sim.agent_mut(5).unwrap().position = Vec2::new(f64::MAX, f64::MAX);
    let velocities = sim.compute_new_velocities();
    assert!(velocities.iter().all(|&v| finite(v)), "{velocities:?}");
    sim.step();
}

#[test]
fn everything_at_its_bound_stays_finite() {
    let params = AgentParams {
        neighbor_dist: MAX_DISTANCE,
        max_neighbors: 100,
        time_horizon: MIN_TIME,
        time_horizon_obst: MAX_TIME,
        radius: MAX_DISTANCE,
        max_speed: MAX_SPEED,
        responsibility: 1.0,
        safety_margin: MAX_DISTANCE,
        margin_scales_with_speed: true,
        imminent_horizon: MIN_TIME,
    };
    let mut sim = Simulator::new(MIN_TIME, params).unwrap();
    let _ = sim.add_obstacle(&[Vec2::new(-MAX_COORDINATE, 0.0), Vec2::new(MAX_COORDINATE, 1.0)]).unwrap();
    sim.process_obstacles();
    let corners = [(-1.0, -1.0), (1.0, 1.0), (1.0, -1.0), (0.0, 0.0), (-1.0, 1.0)];
    for (i, &(x, y)) in corners.iter().enumerate() {
        let p = Vec2::new(x * MAX_COORDINATE, y * MAX_COORDINATE);
        let v = Vec2::new(-y * MAX_SPEED, x * MAX_SPEED);
        let a = sim.add_agent(p, v).unwrap();
        assert_eq!(a, i);
        sim.set_pref_velocity(a, Vec2::new(MAX_SPEED, -MAX_SPEED)).unwrap();
    }
    for _ in 0..5 {
        sim.step();
        assert!(sim.agents().iter().all(|a| finite(a.velocity) && finite(a.position)));
    }
}

#[test]
fn linear_programs_survive_overflowing_lines() {
    let lines = [
        Line { point: Vec2::new(1e300, 1e300), direction: Vec2::new(1.0, 0.0) },
        Line { point: Vec2::new(0.0, 0.0), direction: Vec2::new(0.0, 1.0) },
        Line { point: Vec2::new(-1e200, 3.0), direction: Vec2::new(0.6, 0.8) },
    ];
    for i in 0..lines.len() {
        let _ = linear_program1(&lines, i, 1.0, Vec2::new(f64::MAX, 0.0), false);
        let _ = linear_program1(&lines, i, f64::MAX, Vec2::new(1.0, 0.0), true);
    }
    let _ = linear_program2(&lines, 1e300, Vec2::new(-f64::MAX, f64::MAX), false);
}

fn any_finite() -> impl Strategy<Value = f64> {
    prop_oneof![
        any::<f64>().prop_filter("finite", |x| x.is_finite()),
        prop::sample::select(vec![0.0, -0.0, 5e-324, 1e-300, 1e160, -1e160, 1e300, f64::MAX, -f64::MAX]),
        -10.0f64..10.0,
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    /// `compute_new_velocities` takes agents as they are: whatever finite numbers they
    /// hold, it neither panics nor answers NaN.
    #[test]
    fn unchecked_finite_agents_never_panic(
        agents in prop::collection::vec(
            (any_finite(), any_finite(), any_finite(), any_finite(), any_finite(), any_finite(),
             any_finite(), any_finite(), any_finite(), 0usize..12),
            1..60,
        ),
        dt in any_finite(),
    ) {
        let agents: Vec<Agent> = agents
            .iter()
            .map(|&(px, py, vx, vy, gx, radius, margin, horizon, speed, k)| Agent {
                position: Vec2::new(px, py),
                velocity: Vec2::new(vx, vy),
                pref_velocity: Vec2::new(gx, -gx),
                visible: k % 3 != 0,
                sees_invisible: k % 5 == 0,
                params: AgentParams {
                    neighbor_dist: radius.abs() * 10.0,
                    max_neighbors: k,
                    time_horizon: horizon,
                    time_horizon_obst: horizon,
                    radius,
                    max_speed: speed,
                    responsibility: 0.5,
                    safety_margin: margin,
                    margin_scales_with_speed: k % 2 == 0,
                    imminent_horizon: if k % 4 == 0 { horizon } else { 0.0 },
                },
            })
            .collect();
        let mut out = Vec::new();
        compute_new_velocities(&agents, &ObstacleSet::new(), dt, &mut Workspace::new(), &mut out);
        prop_assert!(out.iter().all(|&v| finite(v)), "{:?}", out);
    }
}
