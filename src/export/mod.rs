//! Downloadable representations of API answers. Pure like the analysis
//! modules: values go in, text comes out; no I/O, no HTTP.

pub mod csv;
