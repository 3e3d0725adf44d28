//! Coincident agents used to make the kd-tree split off one agent per level, a
//! quadratic build; now a split that separates nothing divides by count. The neighbours
//! stay those of brute force.
use orca::{
    brute_force_neighbors, compute_new_velocities, Agent, AgentNeighbors, AgentParams, KdTree, ObstacleSet, Vec2,
    Workspace,
};

fn same_as_brute_force(agents: &[Agent], tree: &KdTree, sample: impl Iterator<Item = usize>) {
    let (mut a, mut b) = (AgentNeighbors::default(), AgentNeighbors::default());
    for me in sample {
        tree.neighbors(agents, me, &mut a);
        brute_force_neighbors(agents, me, &mut b);
        assert_eq!(a.as_slice(), b.as_slice(), "agent {me}");
    }
}

#[test]
fn two_hundred_thousand_coincident_agents_build_and_query() {
    // Quadratic, this took minutes; balanced, it is a fraction of a second.
    let agents = vec![Agent::new(Vec2::new(1.5, -2.0), AgentParams::default()); 200_000];
    let mut tree = KdTree::new();
    tree.build(&agents);
    same_as_brute_force(&agents, &tree, (0..200_000).step_by(20_011));
}

#[test]
fn coincident_clusters_with_hidden_agents_match_brute_force() {
    let mut agents = Vec::new();
    for k in 0..3_000usize {
        let centre = match k % 3 {
            0 => Vec2::new(0.0, 0.0),
            1 => Vec2::new(0.0, 1e-300),
            _ => Vec2::new(4.0, 4.0),
        };
        let params = AgentParams { max_neighbors: k % 13, ..AgentParams::default() };
        agents.push(Agent { visible: k % 7 != 0, ..Agent::new(centre, params) });
    }
    let mut tree = KdTree::new();
    tree.build(&agents);
    same_as_brute_force(&agents, &tree, 0..agents.len());
}

#[test]
fn a_step_of_many_coincident_agents_is_finite() {
    let agents = vec![Agent::new(Vec2::new(0.0, 0.0), AgentParams::default()); 20_000];
    let mut out = Vec::new();
    compute_new_velocities(&agents, &ObstacleSet::new(), 0.25, &mut Workspace::new(), &mut out);
    assert!(out.iter().all(|v| v.x.is_finite() && v.y.is_finite()));
}

#[test]
fn coordinates_near_f64_max_do_not_recurse_for_ever() {
    let agents: Vec<Agent> = (0..100)
        .map(|k| Agent::new(Vec2::new(if k % 2 == 0 { f64::MAX } else { f64::MAX * 0.5 }, 0.0), AgentParams::default()))
        .collect();
    let mut tree = KdTree::new();
    tree.build(&agents);
    same_as_brute_force(&agents, &tree, 0..agents.len());
}
