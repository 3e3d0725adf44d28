//! The PyO3 binding of hrlnav, built by maturin into `hrlnav._sim`.
//!
//! This layer only converts: numpy arrays to Rust slices and back, Rust errors to
//! `ValueError`. Every rule lives in the `orca` and `crowdsim` crates. Each file mirrors
//! one Python module (`orca.rs` backs `hrlnav.sim.orca`, `batch.rs` backs
//! `hrlnav.sim.batch`), and `python/hrlnav/_sim.pyi` states the same interface for type
//! checkers.
#![warn(missing_docs)]
#![deny(unused_results)]

use pyo3::prelude::*;

mod batch;
mod bench;
mod convert;
mod orca;

/// The native module.
#[pymodule]
fn _sim(m: &Bound<'_, PyModule>) -> PyResult<()> {
    orca::register(m)?;
    batch::register(m)?;
    bench::register(m)?;
    Ok(())
}
