//! Backs `benchmarks/bench.py`: the pure-Rust stepping loop, timed inside Rust, so the Python
//! benchmark can report the Python API's overhead as a ratio measured in the same run
//! on the same machine, rather than against a number from another session.

use crate::batch::config_from;
use crate::convert::sim_error;
use crowdsim::{Batch, Stream};
use numpy::{PyReadonlyArray3, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Instant;

/// Seconds that `steps` calls of `Batch::step` take in Rust alone, cycling through
/// `actions` (float32, shape (K, B, 2)), on a batch built as `hrlnav.BatchSim` builds it.
#[pyfunction]
#[pyo3(signature = (scene, actions, steps, *, seed=0, overrides=None))]
fn time_rust_steps(
    py: Python<'_>,
    scene: &str,
    actions: PyReadonlyArray3<'_, f32>,
    steps: usize,
    seed: u64,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<f64> {
    let shape = actions.shape().to_vec();
    if shape.len() != 3 || shape[0] == 0 || shape[2] != 2 {
        return Err(PyValueError::new_err(format!("actions must have shape (K, B, 2), got {shape:?}")));
    }
    let config = config_from(scene, overrides)?;
    let flat = actions.as_slice()?.to_vec();
    let (k, per_step) = (shape[0], shape[1] * 2);
    py.detach(|| {
        let mut batch = Batch::new(config, Stream::Train, seed, shape[1])?;
        let start = Instant::now();
        for i in 0..steps {
            let j = (i % k) * per_step;
            batch.step(&flat[j..j + per_step])?;
        }
        Ok(start.elapsed().as_secs_f64())
    })
    .map_err(sim_error)
}

pub(crate) fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(time_rust_steps, m)?)?;
    Ok(())
}
