//! The kd-tree must choose exactly the neighbours that checking every agent chooses.
use orca::{brute_force_neighbors, Agent, AgentNeighbors, AgentParams, KdTree, Vec2};
use proptest::prelude::*;

fn check(agents: &[Agent]) -> Result<(), TestCaseError> {
    let mut tree = KdTree::new();
    tree.build(agents);
    let (mut a, mut b) = (AgentNeighbors::default(), AgentNeighbors::default());
    for me in 0..agents.len() {
        tree.neighbors(agents, me, &mut a);
        brute_force_neighbors(agents, me, &mut b);
        prop_assert_eq!(a.as_slice(), b.as_slice(), "agent {}", me);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn on_random_crowds(
        points in prop::collection::vec((-30.0f64..30.0, -30.0f64..30.0, any::<bool>(), any::<bool>()), 1..400),
        max_neighbors in 0usize..15,
        neighbor_dist in 0.0f64..15.0,
    ) {
        let params = AgentParams { max_neighbors, neighbor_dist, ..AgentParams::default() };
        let agents: Vec<Agent> = points
            .iter()
            .map(|&(x, y, hidden, sees)| Agent {
                visible: !hidden,
                sees_invisible: sees, // some observers see the hidden agents too
                ..Agent::new(Vec2::new(x, y), params)
            })
            .collect();
        check(&agents)?;
    }

    #[test]
    fn on_grids_full_of_ties(side in 1usize..25, spacing in prop::sample::select(vec![0.0, 0.5, 1.0])) {
        // Lattice points have many equal distances: the index must break them.
        let agents: Vec<Agent> = (0..side * side)
            .map(|k| Agent::new(Vec2::new((k % side) as f64 * spacing, (k / side) as f64 * spacing), AgentParams::default()))
            .collect();
        check(&agents)?;
    }
}
