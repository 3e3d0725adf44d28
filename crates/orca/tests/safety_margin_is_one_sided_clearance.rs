//! `safety_margin`: the agent that has it keeps that much more clearance; the agents
//! around it neither see it nor change.
use orca::{AgentParams, Simulator, Vec2};

/// A mover passes a standing agent that is 0.1 m off its line; returns the smallest
/// centre distance and the standing agent's velocities, step by step.
fn pass_by(margin: f64) -> (f64, Vec<Vec2>) {
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let mover_params = AgentParams { responsibility: 1.0, safety_margin: margin, ..AgentParams::default() };
    let mover = sim.add_agent_with(Vec2::new(-3.0, 0.0), Vec2::zeros(), mover_params).unwrap();
    let stander = sim.add_agent(Vec2::new(0.0, 0.1), Vec2::zeros()).unwrap();
    sim.agent_mut(mover).unwrap().visible = false;
    let (mut closest, mut stander_velocities) = (f64::INFINITY, Vec::new());
    for _ in 0..40 {
        sim.set_pref_velocity(mover, Vec2::new(1.0, 0.0)).unwrap();
        sim.step();
        closest = closest.min((sim.agent(mover).position - sim.agent(stander).position).norm());
        stander_velocities.push(sim.agent(stander).velocity);
    }
    assert!(sim.agent(mover).position.x > 2.0, "the mover got past: {:?}", sim.agent(mover).position);
    (closest, stander_velocities)
}

#[test]
fn the_margin_widens_the_gap_by_about_itself() {
    let (bare, _) = pass_by(0.0);
    let (padded, _) = pass_by(0.25);
    assert!((0.6 - 1e-9..0.7).contains(&bare), "without a margin ORCA passes close: {bare}");
    assert!(padded >= 0.85 - 1e-9, "with 0.25 m it keeps 0.6 + 0.25: {padded}");
}

#[test]
fn others_do_not_see_the_margin() {
    // The same two agents, the first with and without a margin: the second's answer
    // is bit for bit the same, the first's is not.
    let answers = |margin: f64| {
        let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
        let padded = AgentParams { safety_margin: margin, ..AgentParams::default() };
        let mover = sim.add_agent_with(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), padded).unwrap();
        sim.set_pref_velocity(mover, Vec2::new(1.0, 0.0)).unwrap();
        let _ = sim.add_agent(Vec2::new(1.5, 0.1), Vec2::zeros()).unwrap();
        sim.compute_new_velocities().to_vec()
    };
    let (bare, padded) = (answers(0.0), answers(0.3));
    assert_eq!(bare[1], padded[1], "the other agent's answer ignores the margin");
    assert_ne!(bare[0], padded[0], "the agent with the margin answers differently");
}

#[test]
fn a_negative_margin_is_rejected_by_name() {
    let err = Simulator::new(0.25, AgentParams { safety_margin: -0.1, ..AgentParams::default() }).unwrap_err();
    assert!(err.to_string().contains("safety_margin"), "{err}");
}
