//! uaav-auv-bench: one collocated transcription of the coordinated
//! UAAV–AUV strike mission of Wu (Ocean Engineering 2019), solved by the
//! paper's particle swarm and refined by sequential convex programming,
//! for the two-phase and the whole method, scored against the triangle
//! bound. See `SPEC.md` for the model and README.md for the layout.

pub mod bench;
pub mod harness;
pub mod limits;
pub mod model;
pub mod report;
pub mod scenario;
pub mod target;
pub mod transcription;
