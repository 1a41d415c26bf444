//! The vehicles and their world (SPEC §2–3): state, control, Eq. 1 and its
//! RK4 integration, the debris and seabed, and every constraint family.

pub mod constraints;
pub mod dynamics;
pub mod environment;
pub mod lanes;
pub mod real;
pub mod vehicle;

pub use constraints::{ConstraintSet, Family, Sink, FAMILY_COUNT};
pub use dynamics::{rk4_step, rk4_step_from, Attitude, Integrator};
pub use environment::{Seabed, Sphere};
pub use lanes::{Lanes, Mask, LANES};
pub use real::Real;
pub use vehicle::{Control, Limits, State};
