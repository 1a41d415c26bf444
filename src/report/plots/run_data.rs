//! What the figures read from a run record: vehicles, samples, phase boundaries and the plotted state quantities.

use super::*;

#[derive(Clone, Copy)]
pub(super) enum Vehicle {
    Uaav,
    Auv,
}

impl Vehicle {
    pub(super) const BOTH: [Vehicle; 2] = [Vehicle::Uaav, Vehicle::Auv];
    pub(super) fn name(self) -> &'static str {
        match self {
            Vehicle::Uaav => "UAAV",
            Vehicle::Auv => "AUV",
        }
    }
    pub(super) fn color(self) -> RGBColor {
        match self {
            Vehicle::Uaav => UAAV_COLOR,
            Vehicle::Auv => AUV_COLOR,
        }
    }
    pub(super) fn style(self) -> ShapeStyle {
        self.color().stroke_width(2)
    }
    pub(super) fn state(self, s: &Sample) -> &State<f64> {
        match self {
            Vehicle::Uaav => &s.uaav,
            Vehicle::Auv => &s.auv,
        }
    }
    pub(super) fn value(self, s: &Sample, f: fn(&State<f64>, &Control<f64>) -> f64) -> f64 {
        match self {
            Vehicle::Uaav => f(&s.uaav, &s.uaav_control),
            Vehicle::Auv => f(&s.auv, &s.auv_control),
        }
    }
}

/// Every sampling moment of the mission, phase after phase.
pub(super) fn samples(record: &RunRecord) -> impl Iterator<Item = &Sample> + '_ {
    record.phases.iter().flat_map(|p| p.samples.iter())
}

/// The first moment of every phase after the first.
pub(super) fn boundaries(record: &RunRecord) -> Vec<&Sample> {
    record
        .phases
        .iter()
        .skip(1)
        .filter_map(|p| p.samples.first())
        .collect()
}

/// Vertical dashed lines at the phase boundaries over `y`.
pub(super) fn boundary_lines<Y: Ranged<ValueType = f64>>(
    chart: &mut Chart<'_, '_, Y>,
    record: &RunRecord,
    y: &Range<f64>,
) -> Res {
    for s in boundaries(record) {
        let line = vec![(s.t, y.start), (s.t, y.end)];
        dashed(chart, line, boundary_style(), "phase boundary")?;
    }
    Ok(())
}

pub(super) fn distance(a: &State<f64>, b: &State<f64>) -> f64 {
    (0..3)
        .map(|i| (a.position[i] - b.position[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

pub(super) struct Quantity {
    pub(super) title: &'static str,
    pub(super) unit: &'static str,
    pub(super) value: fn(&State<f64>, &Control<f64>) -> f64,
    pub(super) inverted: bool,
}

pub(super) const QUANTITIES: [Quantity; 7] = [
    Quantity {
        title: "depth z (down is down)",
        unit: "z (m, positive down)",
        value: |s, _| s.position[2],
        inverted: true,
    },
    Quantity {
        title: "speed V",
        unit: "V (m/s)",
        value: |s, _| s.speed,
        inverted: false,
    },
    Quantity {
        title: "pitch θ",
        unit: "θ (deg)",
        value: |s, _| s.theta.to_degrees(),
        inverted: false,
    },
    Quantity {
        title: "yaw φ",
        unit: "φ (deg)",
        value: |s, _| s.phi.to_degrees(),
        inverted: false,
    },
    Quantity {
        title: "pitch rate q",
        unit: "q (rad/s)",
        value: |_, u| u.q,
        inverted: false,
    },
    Quantity {
        title: "yaw rate r",
        unit: "r (rad/s)",
        value: |_, u| u.r,
        inverted: false,
    },
    Quantity {
        title: "acceleration a",
        unit: "a (m/s²)",
        value: |_, u| u.a,
        inverted: false,
    },
];

pub(super) const STATES_NOTE: [&str; 4] = [
    "",
    "Mission time from t0 = 0 (s); boundaries dashed.",
    "z axis inverted: z is positive downward (air z < 0).",
    "Angles in degrees, rates in rad/s.",
];
