//! Deterministic crowd simulation for robot navigation (work in progress).
#![warn(missing_docs)]
#![deny(unused_results)]
