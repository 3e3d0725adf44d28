//! Backs `hrlnav.sim`: B crowdsim worlds behind numpy buffers that are rendered into in
//! place, so a step crosses the boundary once, copies no observation and calls no
//! Python per env.

use crate::convert::{bool_mask, f32_pairs, f64_pairs, rings, sim_error, text, to_array, whole};
use crowdsim::{
    Batch, ConfigValue, EpisodeMetrics, SceneConfig, SceneKind, Stream, Target, BEAMS, CHANNELS, EVENT_NAMES,
    HISTORY_FRAMES, HUMAN_STATE_LEN, LASER_LEN, MAX_ENVS, MAX_HUMANS, MAX_INPUT_COORDINATE, OPTION_VALUES,
    OPTION_VALUE_NAMES, PREDICTED_FRAMES, ROBOT_STATE_LEN, VECTOR_LEN,
};
use numpy::{PyArray1, PyArray2, PyArray3, PyArray4, PyArrayMethods};
use pyo3::exceptions::{PyTypeError, PyValueError};

use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyTuple};

/// A laser `(B, 9, 360)` and vector part `(B, 5)`, fresh arrays.
type Observation<'py> = (Bound<'py, PyArray3<f32>>, Bound<'py, PyArray2<f32>>);

/// B worlds of one scene config, stepped together. Construct through
/// `hrlnav.BatchSim`, which documents the Python-facing contract.
///
/// The arrays returned by the buffer getters (`laser`, `vector`, `reward`, ...) are
/// owned by this object and overwritten in place by every `step`, `reset` and
/// `set_subgoals`: copy what must outlive the next call.
#[pyclass(name = "Batch", module = "hrlnav._sim")]
pub struct PyBatch {
    batch: Batch,
    actions: Vec<f32>,
    laser: Py<PyArray3<f32>>,
    vector: Py<PyArray2<f32>>,
    reward: Py<PyArray1<f32>>,
    terminated: Py<PyArray1<bool>>,
    truncated: Py<PyArray1<bool>>,
    event: Py<PyArray1<u8>>,
    option_done: Py<PyArray1<bool>>,
    option_values: Py<PyArray2<f32>>,
    option_length: Py<PyArray1<u32>>,
}

/// A Python keyword value as a crowdsim config value (`None` selects the field's rule).
fn config_value(field: &str, value: &Bound<'_, PyAny>) -> PyResult<ConfigValue> {
    if value.is_none() {
        Ok(ConfigValue::Auto)
    } else if value.is_instance_of::<PyBool>() {
        Ok(ConfigValue::Bool(value.extract()?))
    } else if value.is_instance_of::<PyInt>() || value.is_instance_of::<PyFloat>() {
        Ok(ConfigValue::Number(value.extract()?))
    } else if let Ok(x) = value.extract::<f64>() {
        Ok(ConfigValue::Number(x)) // numpy scalars
    } else {
        Err(PyTypeError::new_err(format!("{field} must be a number, a bool or None, got {}", value.get_type().name()?)))
    }
}

/// The scene's defaults with Python keyword overrides applied, by field name
/// (`obstacles`: a list of closed rings, or None for the scene's own).
pub(crate) fn config_from(scene: &str, overrides: Option<&Bound<'_, PyDict>>) -> PyResult<SceneConfig> {
    let mut config = SceneConfig::new(scene).map_err(sim_error)?;
    if let Some(overrides) = overrides {
        for (key, value) in overrides.iter() {
            let field: String = key.extract()?;
            if field == "obstacles" {
                config.obstacles = if value.is_none() { None } else { Some(rings(&value, "obstacles")?) };
                continue;
            }
            config.set(&field, config_value(&field, &value)?).map_err(sim_error)?;
        }
    }
    Ok(config)
}

impl PyBatch {
    /// Copies the batch's small per-env outputs into the numpy buffers.
    fn publish_scalars(&self, py: Python<'_>) -> PyResult<()> {
        let b = &self.batch;
        self.reward.bind(py).readwrite().as_slice_mut()?.copy_from_slice(b.rewards());
        self.terminated.bind(py).readwrite().as_slice_mut()?.copy_from_slice(b.terminated());
        self.truncated.bind(py).readwrite().as_slice_mut()?.copy_from_slice(b.truncated());
        self.event.bind(py).readwrite().as_slice_mut()?.copy_from_slice(b.events());
        self.option_done.bind(py).readwrite().as_slice_mut()?.copy_from_slice(b.option_done());
        self.option_values.bind(py).readwrite().as_slice_mut()?.copy_from_slice(b.option_values());
        self.option_length.bind(py).readwrite().as_slice_mut()?.copy_from_slice(b.option_lengths());
        Ok(())
    }

    /// Renders the envs flagged in `mask` (all if None) in the low-level frame into the
    /// numpy observation buffers.
    fn render_subgoal_frame(&self, py: Python<'_>, mask: Option<&[bool]>) -> PyResult<()> {
        let mut laser = self.laser.bind(py).readwrite();
        let mut vector = self.vector.bind(py).readwrite();
        let (l, v) = (laser.as_slice_mut()?, vector.as_slice_mut()?);
        let batch = &self.batch;
        py.detach(|| batch.observe(Target::Subgoal, l, v, mask)).map_err(sim_error)
    }
}

#[pymethods]
impl PyBatch {
    #[new]
    #[pyo3(signature = (scene, num_envs, *, stream=None, seed=None, overrides=None))]
    fn new(
        py: Python<'_>,
        scene: &Bound<'_, PyAny>,
        num_envs: &Bound<'_, PyAny>,
        stream: Option<&Bound<'_, PyAny>>,
        seed: Option<&Bound<'_, PyAny>>,
        overrides: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let config = config_from(&text(scene, "scene")?, overrides)?;
        let num_envs = whole(num_envs, "num_envs", MAX_ENVS as u64)? as usize;
        let stream: Stream = match stream {
            Some(s) => text(s, "stream")?.parse().map_err(sim_error)?,
            None => Stream::Train,
        };
        let seed = seed.map_or(Ok(0), |s| whole(s, "seed", u64::MAX))?;
        let batch = py.detach(|| Batch::new(config, stream, seed, num_envs)).map_err(sim_error)?;
        let b = num_envs;
        let this = PyBatch {
            actions: vec![0.0; 2 * b],
            laser: PyArray3::zeros(py, [b, CHANNELS, BEAMS], false).unbind(),
            vector: PyArray2::zeros(py, [b, VECTOR_LEN], false).unbind(),
            reward: PyArray1::zeros(py, b, false).unbind(),
            terminated: PyArray1::from_vec(py, vec![false; b]).unbind(),
            truncated: PyArray1::from_vec(py, vec![false; b]).unbind(),
            event: PyArray1::zeros(py, b, false).unbind(),
            option_done: PyArray1::from_vec(py, vec![false; b]).unbind(),
            option_values: PyArray2::zeros(py, [b, OPTION_VALUES], false).unbind(),
            option_length: PyArray1::zeros(py, b, false).unbind(),
            batch,
        };
        this.render_subgoal_frame(py, None)?;
        this.publish_scalars(py)?;
        Ok(this)
    }

    /// Restarts env i at `seeds[i]` (uint64, shape (B,)); autoresets continue after the
    /// largest seed.
    fn reset(&mut self, py: Python<'_>, seeds: Vec<u64>) -> PyResult<()> {
        let batch = &mut self.batch;
        py.detach(|| batch.reset(&seeds)).map_err(sim_error)?;
        self.render_subgoal_frame(py, None)?;
        self.publish_scalars(py)
    }

    /// Steps every env with float32 actions of shape (B, 2): world-frame preferred
    /// velocities, or with `local=True` velocities in each env's observation frame.
    #[pyo3(signature = (actions, *, local=false))]
    fn step(&mut self, py: Python<'_>, actions: &Bound<'_, PyAny>, local: bool) -> PyResult<()> {
        f32_pairs(actions, "actions", self.batch.len(), &mut self.actions)?;
        if local {
            self.batch.local_to_world(&mut self.actions).map_err(sim_error)?;
        }
        {
            let mut laser = self.laser.bind(py).readwrite();
            let mut vector = self.vector.bind(py).readwrite();
            let (l, v) = (laser.as_slice_mut()?, vector.as_slice_mut()?);
            let (batch, actions) = (&mut self.batch, &self.actions);
            py.detach(|| batch.step_into(actions, l, v)).map_err(sim_error)?;
        }
        self.publish_scalars(py)
    }

    /// Sets sub-goals (world points, float64 (B, 2)) for the envs in `mask` (bool (B,),
    /// all if None) and re-renders their observations in the new frame.
    #[pyo3(signature = (points, mask=None))]
    fn set_subgoals(
        &mut self,
        py: Python<'_>,
        points: &Bound<'_, PyAny>,
        mask: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let points = f64_pairs(points, "points", self.batch.len())?;
        let mask = mask.map(|m| bool_mask(m, "mask", self.batch.len())).transpose()?;
        self.batch.set_subgoals(&points, mask.as_deref()).map_err(sim_error)?;
        self.render_subgoal_frame(py, mask.as_deref())
    }

    /// Sets sub-goals from high-level offsets (float32 (B, 2), in each env's goal frame,
    /// clamped to the option disc) for the envs in `mask`, and re-renders them.
    #[pyo3(signature = (offsets, mask=None))]
    fn set_subgoal_offsets(
        &mut self,
        py: Python<'_>,
        offsets: &Bound<'_, PyAny>,
        mask: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<()> {
        let mut flat = vec![0.0f32; 2 * self.batch.len()];
        f32_pairs(offsets, "offsets", self.batch.len(), &mut flat)?;
        let mask = mask.map(|m| bool_mask(m, "mask", self.batch.len())).transpose()?;
        self.batch.set_subgoal_offsets(&flat, mask.as_deref()).map_err(sim_error)?;
        self.render_subgoal_frame(py, mask.as_deref())
    }

    /// Fresh observations with +y toward world points `targets` (float64 (B, 2)), or
    /// toward each env's final goal when `targets` is None. Returns (laser, vector).
    #[pyo3(signature = (targets=None))]
    fn observe<'py>(&self, py: Python<'py>, targets: Option<&Bound<'py, PyAny>>) -> PyResult<Observation<'py>> {
        let b = self.batch.len();
        let targets = targets.map(|t| f64_pairs(t, "targets", b)).transpose()?;
        let mut laser = vec![0.0f32; b * LASER_LEN];
        let mut vector = vec![0.0f32; b * VECTOR_LEN];
        let batch = &self.batch;
        py.detach(|| match &targets {
            Some(t) => batch.observe_toward(t, &mut laser, &mut vector, None),
            None => batch.observe(Target::Goal, &mut laser, &mut vector, None),
        })
        .map_err(sim_error)?;
        let laser = PyArray1::from_vec(py, laser).reshape([b, CHANNELS, BEAMS])?;
        let vector = PyArray1::from_vec(py, vector).reshape([b, VECTOR_LEN])?;
        Ok((laser, vector))
    }

    /// Robot state, float64 (B, 9): position, velocity, goal, sub-goal (x, y each), theta.
    fn robot_states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let b = self.batch.len();
        let mut out = vec![0.0; b * ROBOT_STATE_LEN];
        self.batch.write_robot_states(&mut out).map_err(sim_error)?;
        PyArray1::from_vec(py, out).reshape([b, ROBOT_STATE_LEN])
    }

    /// Human state, float64 (B, N, 6): position, velocity, goal (x, y each).
    fn human_states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let (b, n) = (self.batch.len(), self.batch.humans());
        let mut out = vec![0.0; b * n * HUMAN_STATE_LEN];
        self.batch.write_human_states(&mut out).map_err(sim_error)?;
        PyArray1::from_vec(py, out).reshape([b, n, HUMAN_STATE_LEN])
    }

    /// The humans' positions after each of the next `steps` steps, float64
    /// (B, steps, N, 2), read without stepping: `World::write_human_futures`.
    fn human_futures<'py>(&self, py: Python<'py>, steps: i64) -> PyResult<Bound<'py, PyArray4<f64>>> {
        let steps =
            usize::try_from(steps).map_err(|_| PyValueError::new_err(format!("steps must be >= 0, got {steps}")))?;
        let len = self.batch.human_futures_len(steps).map_err(sim_error)?;
        let mut out = vec![0.0; len];
        self.batch.write_human_futures(steps, &mut out).map_err(sim_error)?;
        PyArray1::from_vec(py, out).reshape([self.batch.len(), steps, self.batch.humans(), 2])
    }

    /// Each human's radius, float64 (B, N).
    fn human_radii<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let (b, n) = (self.batch.len(), self.batch.humans());
        let mut out = vec![0.0; b * n];
        self.batch.write_human_radii(&mut out).map_err(sim_error)?;
        PyArray1::from_vec(py, out).reshape([b, n])
    }

    /// The worlds' obstacles (the config's, or the scene's own), each polygon float64
    /// (K, 2), counter-clockwise, without the closing vertex.
    fn obstacles<'py>(&self, py: Python<'py>) -> Vec<Bound<'py, PyArray2<f64>>> {
        let walls = self.batch.worlds()[0].obstacles();
        walls.polygons().iter().map(|p| to_array(py, p.iter().copied())).collect()
    }

    /// Per-env [time (s), steps], float64 (B, 2).
    fn times<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let b = self.batch.len();
        let mut out = vec![0.0; b * 2];
        self.batch.write_times(&mut out).map_err(sim_error)?;
        PyArray1::from_vec(py, out).reshape([b, 2])
    }

    /// Per-env episode metrics, float64 (B, 7): outcome code, steps, time, energy,
    /// path length, minimum surface distance, steps with d_min < discomfort distance.
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let b = self.batch.len();
        let mut out = vec![0.0; b * EpisodeMetrics::LEN];
        self.batch.write_metrics(&mut out).map_err(sim_error)?;
        PyArray1::from_vec(py, out).reshape([b, EpisodeMetrics::LEN])
    }

    /// Each env's current episode seed, uint64 (B,).
    fn seeds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u64>> {
        PyArray1::from_slice(py, self.batch.seeds())
    }

    /// The seed the next autoreset takes.
    #[getter]
    fn next_seed(&self) -> u64 {
        self.batch.next_seed()
    }

    /// Number of envs, B.
    #[getter]
    fn num_envs(&self) -> usize {
        self.batch.len()
    }

    /// Steps after which an episode times out (`time_limit / dt`, settled as the world does).
    #[getter]
    fn max_steps(&self) -> u32 {
        self.batch.worlds()[0].max_steps()
    }

    /// Humans per env, N.
    #[getter]
    fn num_humans(&self) -> usize {
        self.batch.humans()
    }

    /// Radius of the disc that sub-goal offsets are clamped to (m).
    #[getter]
    fn subgoal_radius(&self) -> f64 {
        self.batch.worlds()[0].subgoal_radius()
    }

    /// The resolved scene config: every field and its value (None: the field's rule).
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let json = serde_json::to_string(self.batch.worlds()[0].config())
            .map_err(|e| PyValueError::new_err(format!("config does not serialise: {e}")))?;
        let loads = py.import("json")?.getattr("loads")?;
        Ok(loads.call1((json,))?.cast_into::<PyDict>()?)
    }

    /// Observation laser, float32 (B, 9, 360), low-level frame; overwritten in place.
    #[getter]
    fn laser<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray3<f32>> {
        self.laser.bind(py).clone()
    }
    /// Observation vector part, float32 (B, 5): target x, y and robot velocity x, y in
    /// the local frame, distance to the final goal; overwritten in place.
    #[getter]
    fn vector<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.vector.bind(py).clone()
    }
    /// Low-level rewards of the last step, float32 (B,).
    #[getter]
    fn reward<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f32>> {
        self.reward.bind(py).clone()
    }
    /// Success or collision in the last step, bool (B,).
    #[getter]
    fn terminated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.terminated.bind(py).clone()
    }
    /// Timeout in the last step, bool (B,).
    #[getter]
    fn truncated<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.truncated.bind(py).clone()
    }
    /// Event codes of the last step, uint8 (B,): 0 none, 1 success, 2 collision,
    /// 3 timeout, 4 reset.
    #[getter]
    fn event<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u8>> {
        self.event.bind(py).clone()
    }
    /// Whether an option ended with the last step, bool (B,).
    #[getter]
    fn option_done<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        self.option_done.bind(py).clone()
    }
    /// Finished options' [UnitGoal, ExtraPath, CloseDist, R], float32 (B, 4).
    #[getter]
    fn option_values<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray2<f32>> {
        self.option_values.bind(py).clone()
    }
    /// Finished options' lengths in steps, uint32 (B,).
    #[getter]
    fn option_length<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        self.option_length.bind(py).clone()
    }
}

/// Every field name a scene config accepts as an override (`obstacles` among them).
#[pyfunction]
fn config_fields<'py>(py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
    PyList::new(py, SceneConfig::FIELDS.iter().filter(|f| **f != "scene").chain(&["obstacles"]))
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyBatch>()?;
    m.add_function(wrap_pyfunction!(config_fields, m)?)?;
    // The observation layout and the names of codes and columns, from crowdsim's own
    // definitions, so that Python need not retype them.
    m.add("LASER_CHANNELS", CHANNELS)?;
    m.add("BEAMS", BEAMS)?;
    m.add("HISTORY_FRAMES", HISTORY_FRAMES)?;
    m.add("PREDICTED_FRAMES", PREDICTED_FRAMES)?;
    m.add("VECTOR_LEN", VECTOR_LEN)?;
    m.add("ROBOT_STATE_LEN", ROBOT_STATE_LEN)?;
    m.add("HUMAN_STATE_LEN", HUMAN_STATE_LEN)?;
    m.add("OPTION_VALUES", OPTION_VALUES)?;
    m.add("EVENT_NAMES", PyTuple::new(m.py(), EVENT_NAMES)?)?;
    m.add("METRIC_NAMES", PyTuple::new(m.py(), EpisodeMetrics::NAMES)?)?;
    m.add("OPTION_VALUE_NAMES", PyTuple::new(m.py(), OPTION_VALUE_NAMES)?)?;
    m.add("MAX_ENVS", MAX_ENVS)?;
    m.add("SCENES", PyTuple::new(m.py(), SceneKind::ALL.iter().map(|k| k.name()))?)?;
    m.add("MAX_HUMANS", MAX_HUMANS)?;
    m.add("MAX_INPUT_COORDINATE", MAX_INPUT_COORDINATE)?;
    Ok(())
}
