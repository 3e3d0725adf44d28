//! `imminent_horizon`: contact with a neighbour's bare disc within that many seconds is
//! a hard constraint, like an obstacle edge; only the other half-planes are traded off
//! when they cannot all be met. 0 is RVO2's behaviour, every neighbour alike.
use orca::{AgentParams, Simulator, Vec2};

/// The robot's guard as the hrlnav world builds it: it alone avoids, keeps a 0.4 m
/// margin scaled by each neighbour's speed, and looks `imminent_horizon` ahead.
fn guard(imminent_horizon: f64) -> AgentParams {
    AgentParams {
        responsibility: 1.0,
        safety_margin: 0.4,
        margin_scales_with_speed: true,
        imminent_horizon,
        ..AgentParams::default()
    }
}

/// Square, val stream, seed 852, 2.75 s in, under ORCA straight at the goal: a human at
/// full speed 3.4 m behind the robot and one beside it going its way push it on, toward
/// human 3, standing 0.11 m (surface to surface) ahead.
fn square_val_852(imminent_horizon: f64) -> Simulator {
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let robot = sim
        .add_agent_with(
            Vec2::new(2.866707988158313, 1.3405418990861575),
            Vec2::new(0.9845464380004003, 0.17512370319497905),
            guard(imminent_horizon),
        )
        .unwrap();
    let goal = Vec2::new(0.17996400926595335, 3.032695884851611);
    let to_goal = goal - sim.agent(robot).position;
    sim.set_pref_velocity(robot, to_goal / to_goal.norm()).unwrap();
    let humans = [
        ([-0.4732617809851296, 1.9094107071671287], [0.985300288517542, 0.17083132454924183]),
        ([2.592919785579946, 2.4421224643895965], [0.995301584728981, -0.09682332072377453]),
        ([-1.515306583038888, 0.2144024171604692], [-0.916633866985576, 0.39972784978666326]),
        ([3.492903837522776, 0.99675388771681], [0.0, 0.0]),
        ([-0.5408960719260567, -0.6680991973118786], [0.9238729715466412, 0.09697199534902115]),
    ];
    for (p, v) in humans {
        let _ = sim.add_agent(Vec2::new(p[0], p[1]), Vec2::new(v[0], v[1])).unwrap();
    }
    sim
}

/// Surface distance between the robot and the standing human after one step of the
/// robot's new velocity.
fn clearance_after_one_step(imminent_horizon: f64) -> f64 {
    let mut sim = square_val_852(imminent_horizon);
    let v = sim.compute_new_velocities()[0];
    let robot = sim.agent(0).position + v * sim.time_step();
    (sim.agent(4).position - robot).norm() - 0.6
}

#[test]
fn without_a_horizon_the_robot_steps_into_the_standing_human() {
    assert!(clearance_after_one_step(0.0) < 0.0, "{}", clearance_after_one_step(0.0));
}

#[test]
fn with_a_horizon_it_keeps_clear_of_the_standing_human() {
    for horizon in [0.5, 1.0] {
        assert!(clearance_after_one_step(horizon) > 0.0, "{horizon} s: {}", clearance_after_one_step(horizon));
    }
}

#[test]
fn when_even_the_imminent_contacts_cannot_all_be_avoided_the_answer_is_rvo2s() {
    // Three neighbours closing in at full speed from the left, the right and ahead,
    // each a few centimetres off contact: no velocity clears all three within 0.5 s.
    let answer = |horizon: f64| {
        let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
        let me = sim.add_agent_with(Vec2::zeros(), Vec2::zeros(), guard(horizon)).unwrap();
        sim.set_pref_velocity(me, Vec2::new(0.6, 0.8)).unwrap();
        let _ = sim.add_agent(Vec2::new(-0.62, 0.05), Vec2::new(1.0, 0.0)).unwrap();
        let _ = sim.add_agent(Vec2::new(0.64, -0.03), Vec2::new(-1.0, 0.1)).unwrap();
        let _ = sim.add_agent(Vec2::new(0.1, 0.66), Vec2::new(0.0, -1.0)).unwrap();
        sim.compute_new_velocities()[me]
    };
    assert_eq!(answer(0.5), answer(0.0));
    assert_eq!(answer(1.0), answer(0.0));
}

#[test]
fn a_negative_horizon_is_refused_by_name() {
    let err = Simulator::new(0.25, guard(-1.0)).unwrap_err();
    assert!(err.to_string().contains("imminent_horizon"), "{err}");
}
