//! Optimisers.

pub mod sobol;
