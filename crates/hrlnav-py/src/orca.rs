//! Backs `hrlnav.sim.orca`: the ORCA simulator and a stateless one-step function.

use crate::convert::{boolean, point, points, real, scalars, to_array, whole};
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
#[pyclass(name = "Simulator", module = "hrlnav.sim.orca")]
pub struct PySimulator {
    sim: Simulator,
}

#[pymethods]
impl PySimulator {
    #[new]
    #[pyo3(signature = (time_step, *, neighbor_dist=None, max_neighbors=None, time_horizon=None,
        time_horizon_obst=None, radius=None, max_speed=None, responsibility=None, safety_margin=None,
        margin_scales_with_speed=None, imminent_horizon=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        time_step: &Bound<'_, PyAny>,
        neighbor_dist: Option<&Bound<'_, PyAny>>,
        max_neighbors: Option<&Bound<'_, PyAny>>,
        time_horizon: Option<&Bound<'_, PyAny>>,
        time_horizon_obst: Option<&Bound<'_, PyAny>>,
        radius: Option<&Bound<'_, PyAny>>,
        max_speed: Option<&Bound<'_, PyAny>>,
        responsibility: Option<&Bound<'_, PyAny>>,
        safety_margin: Option<&Bound<'_, PyAny>>,
        margin_scales_with_speed: Option<&Bound<'_, PyAny>>,
        imminent_horizon: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let keywords = ParamKeywords {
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
        let defaults = keywords.over(AgentParams::default())?;
        let time_step = real(time_step, "time_step")?;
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
        neighbor_dist: Option<&Bound<'_, PyAny>>,
        max_neighbors: Option<&Bound<'_, PyAny>>,
        time_horizon: Option<&Bound<'_, PyAny>>,
        time_horizon_obst: Option<&Bound<'_, PyAny>>,
        radius: Option<&Bound<'_, PyAny>>,
        max_speed: Option<&Bound<'_, PyAny>>,
        responsibility: Option<&Bound<'_, PyAny>>,
        safety_margin: Option<&Bound<'_, PyAny>>,
        margin_scales_with_speed: Option<&Bound<'_, PyAny>>,
        imminent_horizon: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<usize> {
        let position = point(position, "position")?;
        let velocity = velocity.map(|v| point(v, "velocity")).transpose()?.unwrap_or_else(Vec2::zeros);
        let keywords = ParamKeywords {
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
        let params = keywords.over(self.sim.defaults())?;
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
        self.set_all(&p, |agent, p| agent.position = p)
    }

    /// Sets every agent's velocity from an (N, 2) array.
    fn set_velocities(&mut self, velocities: &Bound<'_, PyAny>) -> PyResult<()> {
        let v = points(velocities, "velocities", Some(self.sim.agents().len()))?;
        self.set_all(&v, |agent, v| agent.velocity = v)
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
    /// Writes `values[i]` into agent i with `write`, after checking every changed agent
    /// against the orca crate's ranges: a bad row changes no agent.
    fn set_all(&mut self, values: &[Vec2], write: impl Fn(&mut Agent, Vec2)) -> PyResult<()> {
        let mut changed = self.sim.agents().to_vec();
        for (i, (agent, &v)) in changed.iter_mut().zip(values).enumerate() {
            write(agent, v);
            agent.validate(i).map_err(value_error)?;
        }
        for (i, agent) in changed.into_iter().enumerate() {
            *self.sim.agent_mut(i).map_err(value_error)? = agent;
        }
        Ok(())
    }
}

/// The agent-parameter keywords of `Simulator` and `add_agent`, as given (None: keep).
struct ParamKeywords<'a, 'py> {
    neighbor_dist: Option<&'a Bound<'py, PyAny>>,
    max_neighbors: Option<&'a Bound<'py, PyAny>>,
    time_horizon: Option<&'a Bound<'py, PyAny>>,
    time_horizon_obst: Option<&'a Bound<'py, PyAny>>,
    radius: Option<&'a Bound<'py, PyAny>>,
    max_speed: Option<&'a Bound<'py, PyAny>>,
    responsibility: Option<&'a Bound<'py, PyAny>>,
    safety_margin: Option<&'a Bound<'py, PyAny>>,
    margin_scales_with_speed: Option<&'a Bound<'py, PyAny>>,
    imminent_horizon: Option<&'a Bound<'py, PyAny>>,
}

impl ParamKeywords<'_, '_> {
    /// `base` with every given keyword converted (errors name the keyword); the ranges
    /// are the orca crate's, checked when the agent or simulator is made.
    fn over(&self, base: AgentParams) -> PyResult<AgentParams> {
        let number = |v: Option<&Bound<'_, PyAny>>, name: &str, old: f64| v.map_or(Ok(old), |v| real(v, name));
        Ok(AgentParams {
            neighbor_dist: number(self.neighbor_dist, "neighbor_dist", base.neighbor_dist)?,
            max_neighbors: match self.max_neighbors {
                Some(v) => whole(v, "max_neighbors", MAX_NEIGHBORS)? as usize,
                None => base.max_neighbors,
            },
            time_horizon: number(self.time_horizon, "time_horizon", base.time_horizon)?,
            time_horizon_obst: number(self.time_horizon_obst, "time_horizon_obst", base.time_horizon_obst)?,
            radius: number(self.radius, "radius", base.radius)?,
            max_speed: number(self.max_speed, "max_speed", base.max_speed)?,
            responsibility: number(self.responsibility, "responsibility", base.responsibility)?,
            safety_margin: number(self.safety_margin, "safety_margin", base.safety_margin)?,
            margin_scales_with_speed: match self.margin_scales_with_speed {
                Some(v) => boolean(v, "margin_scales_with_speed")?,
                None => base.margin_scales_with_speed,
            },
            imminent_horizon: number(self.imminent_horizon, "imminent_horizon", base.imminent_horizon)?,
        })
    }
}

/// The largest `max_neighbors` the binding converts; the orca crate checks its own range.
const MAX_NEIGHBORS: u64 = u32::MAX as u64;

/// One ORCA step's new velocities for N agents without obstacles; nothing moves.
///
/// Arrays: `positions`, `velocities`, `pref_velocities` of shape (N, 2), `radii` and
/// `max_speeds` of shape (N,). Returns a new (N, 2) float64 array.
#[pyfunction]
#[pyo3(signature = (positions, velocities, pref_velocities, radii, max_speeds, *, time_step,
    neighbor_dist=None, max_neighbors=None, time_horizon=None, responsibility=None))]
#[allow(clippy::too_many_arguments)]
fn compute_velocities<'py>(
    py: Python<'py>,
    positions: &Bound<'py, PyAny>,
    velocities: &Bound<'py, PyAny>,
    pref_velocities: &Bound<'py, PyAny>,
    radii: &Bound<'py, PyAny>,
    max_speeds: &Bound<'py, PyAny>,
    time_step: &Bound<'py, PyAny>,
    neighbor_dist: Option<&Bound<'py, PyAny>>,
    max_neighbors: Option<&Bound<'py, PyAny>>,
    time_horizon: Option<&Bound<'py, PyAny>>,
    responsibility: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let positions = points(positions, "positions", None)?;
    let n = positions.len();
    let velocities = points(velocities, "velocities", Some(n))?;
    let prefs = points(pref_velocities, "pref_velocities", Some(n))?;
    let radii = scalars(radii, "radii", n)?;
    let max_speeds = scalars(max_speeds, "max_speeds", n)?;
    let time_step = real(time_step, "time_step")?;
    if !(time_step > 0.0 && time_step.is_finite()) {
        return Err(PyValueError::new_err(format!("time_step must be finite and > 0, got {time_step}")));
    }
    let keywords = ParamKeywords {
        neighbor_dist,
        max_neighbors,
        time_horizon,
        time_horizon_obst: None,
        radius: None,
        max_speed: None,
        responsibility,
        safety_margin: None,
        margin_scales_with_speed: None,
        imminent_horizon: None,
    };
    let shared = keywords.over(AgentParams::default())?;
    let mut agents = Vec::with_capacity(n);
    for i in 0..n {
        let params = AgentParams { radius: radii[i], max_speed: max_speeds[i], ..shared };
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
