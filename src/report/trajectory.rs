//! The trajectory CSV: one row per sampling moment per vehicle, columns
//! exactly `phase,vehicle,t,x,y,z,V,theta,phi,q,r,a` (SI units, radians,
//! mission time from t0 = 0, the final fractional moment included).

use crate::harness::RunRecord;
use crate::model::{Control, State};

/// The CSV's header, in order.
pub const COLUMNS: [&str; 12] = [
    "phase", "vehicle", "t", "x", "y", "z", "V", "theta", "phi", "q", "r", "a",
];

/// The trajectory of every phase of `record` as CSV text.
pub fn trajectory_csv(record: &RunRecord) -> Result<Vec<u8>, csv::Error> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(COLUMNS)?;
    for phase in &record.phases {
        for s in &phase.samples {
            row(&mut w, phase.label, "UAAV", s.t, &s.uaav, &s.uaav_control)?;
            row(&mut w, phase.label, "AUV", s.t, &s.auv, &s.auv_control)?;
        }
    }
    w.into_inner().map_err(|e| e.into_error().into())
}

fn row(
    w: &mut csv::Writer<Vec<u8>>,
    phase: &str,
    vehicle: &str,
    t: f64,
    s: &State<f64>,
    u: &Control<f64>,
) -> Result<(), csv::Error> {
    let [x, y, z, speed, theta, phi] = s.components();
    let values = [t, x, y, z, speed, theta, phi, u.q, u.r, u.a];
    let mut fields = vec![phase.to_string(), vehicle.to_string()];
    // `{:?}` prints the shortest text that reads back to the same f64.
    fields.extend(values.iter().map(|v| format!("{v:?}")));
    w.write_record(&fields)
}
