//! The study above one run: the benchmark matrix (scenarios × methods ×
//! solvers × seeds) and the CI gate on its rows. It sits above both
//! `harness` (which solves one run) and `report` (which writes rows), so
//! neither of those depends on the other's callers.

pub mod gate;
pub mod matrix;
