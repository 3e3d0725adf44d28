//! `margin_scales_with_speed`: the margin against a neighbour is `safety_margin` times
//! the neighbour's speed over this agent's `max_speed` (at most 1). A standing
//! neighbour gets none, so a gap the disc fits through stays open; a neighbour at full
//! speed gets the whole margin, exactly as without scaling.
use orca::{AgentParams, Simulator, Vec2};

/// A mover heads for the 0.8 m gap (surface to surface) between two standing agents;
/// returns how far along x it gets in 15 s.
fn through_the_gap(margin: f64, scaled: bool) -> f64 {
    let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
    let mover_params = AgentParams {
        responsibility: 1.0,
        safety_margin: margin,
        margin_scales_with_speed: scaled,
        ..AgentParams::default()
    };
    let mover = sim.add_agent_with(Vec2::new(-3.0, 0.0), Vec2::zeros(), mover_params).unwrap();
    for y in [-0.7, 0.7] {
        let _ = sim.add_agent(Vec2::new(0.0, y), Vec2::zeros()).unwrap();
    }
    sim.agent_mut(mover).unwrap().visible = false;
    for _ in 0..60 {
        sim.set_pref_velocity(mover, Vec2::new(1.0, 0.0)).unwrap();
        sim.step();
    }
    sim.agent(mover).position.x
}

#[test]
fn a_fixed_margin_walls_off_a_gap_the_disc_fits_through() {
    assert!(through_the_gap(0.0, false) > 2.0, "without a margin the mover passes");
    assert!(through_the_gap(0.4, false) < 0.0, "a fixed 0.4 m margin stops it short of the gap");
}

#[test]
fn a_scaled_margin_leaves_the_gap_between_standing_agents_open() {
    assert!(through_the_gap(0.4, true) > 2.0, "standing neighbours get no margin");
}

#[test]
fn a_neighbour_at_full_speed_gets_the_whole_margin() {
    let answer = |scaled: bool, neighbour_speed: f64| {
        let mut sim = Simulator::new(0.25, AgentParams::default()).unwrap();
        let params = AgentParams { safety_margin: 0.3, margin_scales_with_speed: scaled, ..AgentParams::default() };
        let me = sim.add_agent_with(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), params).unwrap();
        sim.set_pref_velocity(me, Vec2::new(1.0, 0.0)).unwrap();
        let _ = sim.add_agent(Vec2::new(2.0, 0.2), Vec2::new(-neighbour_speed, 0.0)).unwrap();
        sim.compute_new_velocities()[me]
    };
    assert_eq!(answer(true, 1.0), answer(false, 1.0), "full speed: bit for bit the fixed margin");
    assert_ne!(answer(true, 0.5), answer(false, 0.5), "half speed: a smaller margin, another answer");
}

#[test]
fn planning_radius_against_grows_with_speed_up_to_the_full_margin() {
    let params = AgentParams { safety_margin: 0.4, margin_scales_with_speed: true, ..AgentParams::default() };
    assert_eq!(params.planning_radius_against(Vec2::new(0.0, 0.0)), params.radius);
    assert!((params.planning_radius_against(Vec2::new(0.5, 0.0)) - (params.radius + 0.2)).abs() < 1e-12);
    assert_eq!(params.planning_radius_against(Vec2::new(3.0, 0.0)), params.planning_radius());
    let fixed = AgentParams { margin_scales_with_speed: false, ..params };
    assert_eq!(fixed.planning_radius_against(Vec2::new(0.0, 0.0)), fixed.planning_radius());
}
