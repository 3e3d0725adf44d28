//! Backs `hrlnav.orca`: the ORCA simulator and a stateless one-step function.

use crate::convert::{point, points, scalars, to_array};
use ::orca::{compute_new_velocities, Agent, AgentParams, ObstacleSet, OrcaError, Simulator, Vec2, Workspace};
use numpy::PyArray2;
use pyo3::exceptions::{PyIndexError, PyValueError};
use pyo3::prelude::*;

fn value_error(e: OrcaError) -> PyErr {
    match e {
        OrcaError::UnknownAgent { .. } => PyIndexError::new_err(e.to_string()),
        _ => PyValueError::new_err(e.to_string()),
    }
}

/// Agents and static obstacles stepped with ORCA (RVO2 semantics, float64).
///
/// Every agent gets the constructor's parameters unless `add_agent` overrides them.
/// A step computes every new velocity from one snapshot, then moves every agent.
#[pyclass(name = "Simulator", module = "hrlnav.orca")]
pub struct PySimulator {
    sim: Simulator,
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (time_step, *, neighbor_dist=10.0, max_neighbors=10, time_horizon=5.0,
        time_horizon_obst=5.0, radius=0.3, max_speed=1.0, responsibility=0.5, safety_margin=0.0,
        margin_scales_with_speed=false, imminent_horizon=0.0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        time_step: f64,
        neighbor_dist: f64,
        max_neighbors: usize,
        time_horizon: f64,
        time_horizon_obst: f64,
        radius: f64,
        max_speed: f64,
        responsibility: f64,
        safety_margin: f64,
        margin_scales_with_speed: bool,
        imminent_horizon: f64,
    ) -> PyResult<Self> {
        let defaults = AgentParams {
            neighbor_dist,
            max_neighbors,
            time_horizon,
            time_horizon_obst,
            radius,
            max_speed,
            responsibility,
            safety_margin,
            margin_scales_with_speed,
            imminent_horizon,
        };
        Ok(PySimulator { sim: Simulator::new(time_step, defaults).map_err(value_error)? })
    }

    /// Adds an agent at `position` (shape (2,)) with `velocity`; keyword arguments
    /// override the constructor's parameters for this agent. Returns its index.
    #[pyo3(signature = (position, velocity=None, *, neighbor_dist=None, max_neighbors=None,
        time_horizon=None, time_horizon_obst=None, radius=None, max_speed=None, responsibility=None,
        safety_margin=None, margin_scales_with_speed=None, imminent_horizon=None))]
    #[allow(clippy::too_many_arguments)]
    fn add_agent(
        &mut self,
        position: &Bound<'_, PyAny>,
        velocity: Option<&Bound<'_, PyAny>>,
        neighbor_dist: Option<f64>,
        max_neighbors: Option<usize>,
        time_horizon: Option<f64>,
        time_horizon_obst: Option<f64>,
        radius: Option<f64>,
        max_speed: Option<f64>,
        responsibility: Option<f64>,
        safety_margin: Option<f64>,
        margin_scales_with_speed: Option<bool>,
        imminent_horizon: Option<f64>,
    ) -> PyResult<usize> {
        let position = point(position, "position")?;
        let velocity = velocity.map(|v| point(v, "velocity")).transpose()?.unwrap_or_else(Vec2::zeros);
        let d = self.sim_defaults();
        let params = AgentParams {
            neighbor_dist: neighbor_dist.unwrap_or(d.neighbor_dist),
            max_neighbors: max_neighbors.unwrap_or(d.max_neighbors),
            time_horizon: time_horizon.unwrap_or(d.time_horizon),
            time_horizon_obst: time_horizon_obst.unwrap_or(d.time_horizon_obst),
            radius: radius.unwrap_or(d.radius),
            max_speed: max_speed.unwrap_or(d.max_speed),
            responsibility: responsibility.unwrap_or(d.responsibility),
            safety_margin: safety_margin.unwrap_or(d.safety_margin),
            margin_scales_with_speed: margin_scales_with_speed.unwrap_or(d.margin_scales_with_speed),
            imminent_horizon: imminent_horizon.unwrap_or(d.imminent_horizon),
        };
        self.sim.add_agent_with(position, velocity, params).map_err(value_error)
    }

    /// Adds a polygon obstacle from its vertices (shape (M, 2), counter-clockwise; M = 2
    /// gives a segment). It takes effect at `process_obstacles()`. Returns the index of
    /// its first vertex.
    fn add_obstacle(&mut self, vertices: &Bound<'_, PyAny>) -> PyResult<usize> {
        let vertices = points(vertices, "vertices", None)?;
        self.sim.add_obstacle(&vertices).map_err(value_error)
    }

    /// Builds the obstacle partition (RVO2's `processObstacles`).
    fn process_obstacles(&mut self) {
        self.sim.process_obstacles();
    }

    /// Sets every agent's preferred velocity from an (N, 2) array.
    fn set_pref_velocities(&mut self, pref_velocities: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = points(pref_velocities, "pref_velocities", Some(self.sim.agents().len()))?;
        for (i, v) in v.into_iter().enumerate() {
            self.sim.set_pref_velocity(i, v).map_err(value_error)?;
        }
        Ok(())
    }

    /// Sets every agent's position from an (N, 2) array.
    fn set_positions(&mut self, positions: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = points(positions, "positions", Some(self.sim.agents().len()))?;
        for (i, p) in p.into_iter().enumerate() {
            self.sim.agent_mut(i).map_err(value_error)?.position = p;
        }
        Ok(())
    }

    /// Sets every agent's velocity from an (N, 2) array.
    fn set_velocities(&mut self, velocities: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = points(velocities, "velocities", Some(self.sim.agents().len()))?;
        for (i, v) in v.into_iter().enumerate() {
            self.sim.agent_mut(i).map_err(value_error)?.velocity = v;
        }
        Ok(())
    }

    /// Advances one time step (the GIL is released meanwhile).
    fn step(&mut self, py: Python<'_>) {
        let sim = &mut self.sim;
        py.detach(|| sim.step());
    }

    /// Every agent's position, a new (N, 2) float64 array.
    fn positions<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_array(py, self.sim.agents().iter().map(|a| a.position))
    }

    /// Every agent's velocity, a new (N, 2) float64 array.
    fn velocities<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f64>> {
        to_array(py, self.sim.agents().iter().map(|a| a.velocity))
    }

    /// Number of agents.
    #[getter]
    fn num_agents(&self) -> usize {
        self.sim.agents().len()
    }

    /// Simulated seconds so far.
    #[getter]
    fn global_time(&self) -> f64 {
        self.sim.global_time()
    }

    /// Seconds per step.
    #[getter]
    fn time_step(&self) -> f64 {
        self.sim.time_step()
    }

    fn __len__(&self) -> usize {
        self.sim.agents().len()
    }

    fn __repr__(&self) -> String {
        format!("Simulator(time_step={}, agents={})", self.sim.time_step(), self.sim.agents().len())
    }
}

impl PySimulator {
    fn sim_defaults(&self) -> AgentParams {
        self.sim.defaults()
    }
}

/// One ORCA step's new velocities for N agents without obstacles; nothing moves.
///
/// Arrays: `positions`, `velocities`, `pref_velocities` of shape (N, 2), `radii` and
/// `max_speeds` of shape (N,). Returns a new (N, 2) float64 array.
#[pyfunction]
#[pyo3(signature = (positions, velocities, pref_velocities, radii, max_speeds, *, time_step,
    neighbor_dist=10.0, max_neighbors=10, time_horizon=5.0, responsibility=0.5))]
#[allow(clippy::too_many_arguments)]
fn compute_velocities<'py>(
    py: Python<'py>,
    positions: &Bound<'py, PyAny>,
    velocities: &Bound<'py, PyAny>,
    pref_velocities: &Bound<'py, PyAny>,
    radii: &Bound<'py, PyAny>,
    max_speeds: &Bound<'py, PyAny>,
    time_step: f64,
    neighbor_dist: f64,
    max_neighbors: usize,
    time_horizon: f64,
    responsibility: f64,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let positions = points(positions, "positions", None)?;
    let n = positions.len();
    let velocities = points(velocities, "velocities", Some(n))?;
    let prefs = points(pref_velocities, "pref_velocities", Some(n))?;
    let radii = scalars(radii, "radii", n)?;
    let max_speeds = scalars(max_speeds, "max_speeds", n)?;
    if !(time_step > 0.0 && time_step.is_finite()) {
        return Err(PyValueError::new_err(format!("time_step must be finite and > 0, got {time_step}")));
    }
    let mut agents = Vec::with_capacity(n);
    for i in 0..n {
        let params = AgentParams {
            neighbor_dist,
            max_neighbors,
            time_horizon,
            radius: radii[i],
            max_speed: max_speeds[i],
            responsibility,
            ..AgentParams::default()
        };
        let agent = Agent { velocity: velocities[i], pref_velocity: prefs[i], ..Agent::new(positions[i], params) };
        agent.validate(i).map_err(value_error)?;
        agents.push(agent);
    }
    let out = py.detach(|| {
        let mut out = Vec::with_capacity(n);
        compute_new_velocities(&agents, &ObstacleSet::new(), time_step, &mut Workspace::new(), &mut out);
        out
    });
    Ok(to_array(py, out.into_iter()))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySimulator>()?;
    m.add_function(wrap_pyfunction!(compute_velocities, m)?)?;
    Ok(())
}
