//! The linear programs on constraints small enough to solve by hand.
use orca::{linear_program1, linear_program2, linear_program3, Line, Vec2};

fn line(px: f64, py: f64, dx: f64, dy: f64) -> Line {
    Line { point: Vec2::new(px, py), direction: Vec2::new(dx, dy).normalize() }
}

fn close(a: Vec2, b: Vec2) -> bool {
    (a - b).norm() < 1e-12
}

#[test]
fn no_constraints_keep_the_preferred_velocity_inside_the_disc() {
    let (fail, v) = linear_program2(&[], 1.0, Vec2::new(0.3, -0.4), false);
    assert_eq!(fail, 0);
    assert!(close(v, Vec2::new(0.3, -0.4)));
}

#[test]
fn no_constraints_clip_a_fast_preferred_velocity_to_the_disc() {
    let (_, v) = linear_program2(&[], 1.0, Vec2::new(3.0, 4.0), false);
    assert!(close(v, Vec2::new(0.6, 0.8)));
}

#[test]
fn one_violated_line_projects_the_preferred_velocity_onto_it() {
    // Permitted: left of the upward line x = 0.2, i.e. x <= 0.2.
    let lines = [line(0.2, 0.0, 0.0, 1.0)];
    let (fail, v) = linear_program2(&lines, 1.0, Vec2::new(0.8, 0.1), false);
    assert_eq!(fail, 1);
    assert!(close(v, Vec2::new(0.2, 0.1)), "{v:?}");
}

#[test]
fn two_lines_meet_at_their_corner() {
    // x <= 0.2 and y <= 0.1 (left of the leftward line y = 0.1).
    let lines = [line(0.2, 0.0, 0.0, 1.0), line(0.0, 0.1, -1.0, 0.0)];
    let (fail, v) = linear_program2(&lines, 1.0, Vec2::new(0.8, 0.8), false);
    assert_eq!(fail, 2);
    assert!(close(v, Vec2::new(0.2, 0.1)), "{v:?}");
}

#[test]
fn a_line_outside_the_disc_makes_program1_fail() {
    // x <= -2 cannot be met with speed 1.
    let lines = [line(-2.0, 0.0, 0.0, 1.0)];
    assert_eq!(linear_program1(&lines, 0, 1.0, Vec2::zeros(), false), None);
    let (fail, v) = linear_program2(&lines, 1.0, Vec2::new(0.5, 0.0), false);
    assert_eq!(fail, 0);
    assert!(close(v, Vec2::new(0.5, 0.0)), "the partial result stays the optimum so far");
}

#[test]
fn direction_optimisation_goes_to_the_end_of_the_feasible_segment() {
    let lines = [line(0.0, 0.0, 0.0, 1.0)];
    let v = linear_program1(&lines, 0, 1.0, Vec2::new(0.0, 1.0), true).unwrap();
    assert!(close(v, Vec2::new(0.0, 1.0)));
    let v = linear_program1(&lines, 0, 1.0, Vec2::new(0.0, -1.0), true).unwrap();
    assert!(close(v, Vec2::new(0.0, -1.0)));
}

#[test]
fn contradictory_lines_are_resolved_by_program3_with_the_least_violation() {
    // x <= -0.5 and x >= 0.5 cannot both hold: the least-worst answer is x = 0.
    let lines = [line(-0.5, 0.0, 0.0, 1.0), line(0.5, 0.0, 0.0, -1.0)];
    let (fail, mut v) = linear_program2(&lines, 1.0, Vec2::new(0.9, 0.0), false);
    assert_eq!(fail, 1);
    let mut scratch = Vec::new();
    linear_program3(&lines, 0, fail, 1.0, &mut v, &mut scratch);
    assert!(v.x.abs() < 1e-12, "{v:?}");
    assert!(v.norm() <= 1.0 + 1e-12);
}

#[test]
fn program3_keeps_obstacle_lines_hard() {
    // The obstacle line x <= -0.5 must hold exactly; the agent line x >= 0.5 gives way.
    let lines = [line(-0.5, 0.0, 0.0, 1.0), line(0.5, 0.0, 0.0, -1.0)];
    let (fail, mut v) = linear_program2(&lines, 1.0, Vec2::new(0.9, 0.0), false);
    let mut scratch = Vec::new();
    linear_program3(&lines, 1, fail, 1.0, &mut v, &mut scratch);
    assert!(v.x <= -0.5 + 1e-9, "{v:?}");
}

#[test]
fn program3_copes_with_a_failure_among_the_obstacle_lines() {
    // Two contradictory obstacle lines and one agent line: program 2 fails at line 1,
    // inside the obstacle block. Program 3 must not panic and must stay in the disc.
    let lines = [line(-0.5, 0.0, 0.0, 1.0), line(0.5, 0.0, 0.0, -1.0), line(0.0, 0.2, -1.0, 0.0)];
    let (fail, mut v) = linear_program2(&lines, 1.0, Vec2::new(0.9, 0.9), false);
    assert_eq!(fail, 1);
    let mut scratch = Vec::new();
    linear_program3(&lines, 2, fail, 1.0, &mut v, &mut scratch);
    assert!(v.x.is_finite() && v.y.is_finite() && v.norm() <= 1.0 + 1e-12, "{v:?}");
}
