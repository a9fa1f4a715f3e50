//! Downloadable representations of API answers and analyses: CSV tables
//! and Kalibr's imu.yaml. Pure like the analysis modules: values go in,
//! text comes out; no I/O, no HTTP.

pub mod csv;
pub mod kalibr;
