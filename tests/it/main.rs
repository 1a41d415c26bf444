//! The integration tests, one binary (`cargo test --test it`): one module
//! per subject, helpers shared in `support`. Filter by module, e.g.
//! `cargo test --test it cli::` or `cargo test --test it derivatives::`.

mod support;

mod benchmark;
mod cli;
mod closed_loop;
mod derivatives;
mod final_time_box;
mod harness;
mod lifted_derivatives;
mod refinement;
mod resimulation;
mod scenario_errors;
mod scenario_fuzz;
mod transcriptions;
