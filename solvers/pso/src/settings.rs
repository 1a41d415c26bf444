//! Tuning of the swarm and the fitness that ranks its particles.

use nlp::{Error, Evaluation};
use std::fmt;
use std::str::FromStr;

/// How an infeasible evaluation is scored against feasible ones.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum ConstraintHandling {
    /// Every infeasible point scores `infeasible_score`: the swarm gets no
    /// hint of which infeasible point is closer to feasibility.
    Flat,
    /// An infeasible point scores `infeasible_score + violation`, so the
    /// swarm is drawn towards the feasible region before it has found it.
    #[default]
    Graded,
}

impl ConstraintHandling {
    /// The lower-case name used in configuration files and reports.
    pub fn as_str(&self) -> &'static str {
        match self {
            ConstraintHandling::Flat => "flat",
            ConstraintHandling::Graded => "graded",
        }
    }
}

impl fmt::Display for ConstraintHandling {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for ConstraintHandling {
    type Err = Error;

    /// Parses `"flat"` or `"graded"` (exactly the [`Display`](fmt::Display) names).
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "flat" => Ok(ConstraintHandling::Flat),
            "graded" => Ok(ConstraintHandling::Graded),
            other => Err(Error::InvalidSetting {
                name: "constraint_handling",
                reason: format!("expected `flat` or `graded`, got `{other}`"),
            }),
        }
    }
}

/// What happens to a position component that leaves its box (SPEC §6).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(rename_all = "lowercase"))]
pub enum BoundHandling {
    /// The paper's: put on the nearest bound with its velocity zeroed. The
    /// bound then absorbs: a particle stays there until the pulls move it,
    /// and a swarm whose best sits on a bound collapses onto it.
    #[default]
    Absorb,
    /// Mirrored back into the box by the distance it overshot, its velocity
    /// reversed; a component that overshoots by more than the range ends on
    /// the opposite bound.
    Reflect,
    /// Re-drawn uniformly inside the box, its velocity zeroed. The extra
    /// draw comes from the same stream, at the moment the component leaves,
    /// so the draw order stays fixed by the seed alone.
    Redraw,
}

impl BoundHandling {
    /// The lower-case name used in configuration files and reports.
    pub fn as_str(&self) -> &'static str {
        match self {
            BoundHandling::Absorb => "absorb",
            BoundHandling::Reflect => "reflect",
            BoundHandling::Redraw => "redraw",
        }
    }
}

impl fmt::Display for BoundHandling {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for BoundHandling {
    type Err = Error;

    /// Parses `"absorb"`, `"reflect"` or `"redraw"`.
    fn from_str(s: &str) -> Result<Self, Error> {
        match s {
            "absorb" => Ok(BoundHandling::Absorb),
            "reflect" => Ok(BoundHandling::Reflect),
            "redraw" => Ok(BoundHandling::Redraw),
            other => Err(Error::InvalidSetting {
                name: "bound_handling",
                reason: format!("expected `absorb`, `reflect` or `redraw`, got `{other}`"),
            }),
        }
    }
}

/// Parameters of the swarm. The defaults are those of Wu (2019), whose
/// inertia schedule and acceleration constants follow Shi & Eberhart (1998).
///
/// With the `serde` feature the settings read from any serde format, every
/// field optional (its default) and unknown fields refused; check them
/// with [`Settings::validate`].
#[derive(Clone, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Deserialize, serde::Serialize))]
#[cfg_attr(feature = "serde", serde(default, deny_unknown_fields))]
pub struct Settings {
    /// Number of particles (count, ≥ 1). Default `100`.
    pub swarm_size: usize,
    /// Number of iterations (count, ≥ 1), counting the evaluation of the
    /// initial swarm as iteration 0; the solve performs
    /// `swarm_size * iterations` evaluations. Default `100`.
    pub iterations: usize,
    /// Inertia weight `w` of the first iteration (dimensionless, in
    /// `[0, 1.5]`). Default `0.9`.
    pub inertia_start: f64,
    /// Inertia weight `w` of the last update (dimensionless, in `[0, 1.5]`);
    /// `w` moves linearly from `inertia_start`, see [`Settings::inertia`].
    /// Default `0.4`.
    pub inertia_end: f64,
    /// Cognitive acceleration `c1`, the pull towards the particle's own best
    /// (dimensionless, finite, > 0). Default `2.0`.
    pub c1: f64,
    /// Social acceleration `c2`, the pull towards the swarm's best
    /// (dimensionless, finite, > 0). Default `2.0`.
    pub c2: f64,
    /// Largest velocity component as a fraction of the variable's range
    /// (per iteration, finite, > 0): `|v_j| <= velocity_clamp * (upper_j -
    /// lower_j)`. Default `1.0`.
    pub velocity_clamp: f64,
    /// How infeasible points are scored. Default [`ConstraintHandling::Graded`].
    pub constraint_handling: ConstraintHandling,
    /// What a component leaving its box does. Default
    /// [`BoundHandling::Absorb`], the paper's.
    pub bound_handling: BoundHandling,
    /// Whose best pulls a particle in Eq. 20's social term (count): `0`,
    /// the whole swarm's (gbest, the paper's); `k ≥ 1`, the best personal
    /// best among the particle and its `k` neighbours on each side of a
    /// ring in index order (lbest, Kennedy & Mendes 2002), which spreads
    /// the swarm's information more slowly. Default `0`.
    pub neighbourhood: usize,
    /// Fitness of an infeasible point before any grading (objective units,
    /// finite). It must exceed every feasible objective for feasible points
    /// to rank first. Default `1000.0`.
    pub infeasible_score: f64,
    /// Seed of the ChaCha8 random stream (no unit). Default `0`.
    pub seed: u64,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            swarm_size: 100,
            iterations: 100,
            inertia_start: 0.9,
            inertia_end: 0.4,
            c1: 2.0,
            c2: 2.0,
            velocity_clamp: 1.0,
            constraint_handling: ConstraintHandling::Graded,
            bound_handling: BoundHandling::Absorb,
            neighbourhood: 0,
            infeasible_score: 1000.0,
            seed: 0,
        }
    }
}

impl Settings {
    /// The paper's swarm (Wu 2019 after Shi & Eberhart 1998, SPEC §6):
    /// inertia 0.9 → 0.4, c1 = c2 = 2, a velocity clamp of the full range,
    /// components leaving the box put on the bound
    /// ([`BoundHandling::Absorb`]), the whole swarm's best as the social
    /// attractor. Budget, constraint handling and seed are
    /// left as they are.
    pub fn paper(self) -> Settings {
        Settings {
            inertia_start: 0.9,
            inertia_end: 0.4,
            c1: 2.0,
            c2: 2.0,
            velocity_clamp: 1.0,
            bound_handling: BoundHandling::Absorb,
            neighbourhood: 0,
            ..self
        }
    }
}

fn invalid(name: &'static str, reason: impl Into<String>) -> Error {
    Error::InvalidSetting {
        name,
        reason: reason.into(),
    }
}

fn check_inertia(name: &'static str, w: f64) -> Result<(), Error> {
    if (0.0..=1.5).contains(&w) {
        Ok(())
    } else {
        Err(invalid(name, format!("must lie in [0, 1.5], got {w}")))
    }
}

fn check_positive(name: &'static str, value: f64) -> Result<(), Error> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(
            name,
            format!("must be finite and > 0, got {value}"),
        ))
    }
}

impl Settings {
    /// Checks every field against its documented range.
    pub fn validate(&self) -> Result<(), Error> {
        if self.swarm_size == 0 {
            return Err(invalid("swarm_size", "must be at least 1"));
        }
        if self.iterations == 0 {
            return Err(invalid("iterations", "must be at least 1"));
        }
        if self.swarm_size.checked_mul(self.iterations).is_none() {
            return Err(invalid("iterations", "swarm_size * iterations overflows"));
        }
        check_inertia("inertia_start", self.inertia_start)?;
        check_inertia("inertia_end", self.inertia_end)?;
        check_positive("c1", self.c1)?;
        check_positive("c2", self.c2)?;
        check_positive("velocity_clamp", self.velocity_clamp)?;
        if !self.infeasible_score.is_finite() {
            return Err(invalid(
                "infeasible_score",
                format!("must be finite, got {}", self.infeasible_score),
            ));
        }
        Ok(())
    }

    /// Inertia weight of the update made at `iteration` (`1..iterations`),
    /// after Shi & Eberhart (1998): `w = start + (end - start) * iteration /
    /// (iterations - 1)`, so that the initial swarm (iteration 0) stands at
    /// `inertia_start` and the last update uses exactly `inertia_end`.
    pub fn inertia(&self, iteration: usize) -> f64 {
        if self.iterations <= 1 {
            return self.inertia_start;
        }
        let progress = iteration.min(self.iterations - 1) as f64 / (self.iterations - 1) as f64;
        self.inertia_start + (self.inertia_end - self.inertia_start) * progress
    }
}

/// Fitness of an evaluation, the single number particles are ranked by:
/// a feasible point (violation `<= 0`) scores its objective; an infeasible
/// one scores `infeasible_score` under [`ConstraintHandling::Flat`] and
/// `infeasible_score + violation` under [`ConstraintHandling::Graded`].
pub fn fitness(e: &Evaluation, settings: &Settings) -> f64 {
    if e.is_feasible() {
        return e.objective;
    }
    match settings.constraint_handling {
        ConstraintHandling::Flat => settings.infeasible_score,
        ConstraintHandling::Graded => settings.infeasible_score + e.violation,
    }
}

/// The violation beyond which an infeasible point cannot improve on a
/// personal best of fitness `best` ([`fitness`] strictly lower), padded
/// by a margin that covers the rounding of `infeasible_score + violation`;
/// infinite when any violation might (a first evaluation, or a best above
/// every infeasible score under `flat`).
pub fn violation_budget(best: f64, settings: &Settings) -> f64 {
    if !best.is_finite() {
        return f64::INFINITY;
    }
    let score = settings.infeasible_score;
    match settings.constraint_handling {
        ConstraintHandling::Flat if best <= score => 0.0,
        ConstraintHandling::Flat => f64::INFINITY,
        ConstraintHandling::Graded => {
            (best - score).max(0.0) + 1e-9 * best.abs().max(score.abs()).max(1.0)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn with(handling: ConstraintHandling) -> Settings {
        Settings {
            constraint_handling: handling,
            ..Settings::default()
        }
    }

    fn eval(objective: f64, violation: f64) -> Evaluation {
        Evaluation {
            objective,
            violation,
        }
    }

    #[test]
    fn feasible_points_score_their_objective_under_both_handlings() {
        for h in [ConstraintHandling::Flat, ConstraintHandling::Graded] {
            assert_eq!(fitness(&eval(3.5, 0.0), &with(h)), 3.5);
            assert_eq!(fitness(&eval(-7.0, -1.0), &with(h)), -7.0);
        }
    }

    #[test]
    fn flat_scores_every_infeasible_point_alike() {
        let s = with(ConstraintHandling::Flat);
        assert_eq!(fitness(&eval(3.5, 0.1), &s), 1000.0);
        assert_eq!(fitness(&eval(-1e6, 50.0), &s), 1000.0);
    }

    #[test]
    fn graded_adds_the_violation_to_the_infeasible_score() {
        let s = with(ConstraintHandling::Graded);
        assert_eq!(fitness(&eval(3.5, 0.25), &s), 1000.25);
        assert!(fitness(&eval(0.0, 0.1), &s) < fitness(&eval(0.0, 0.2), &s));
    }

    #[test]
    fn a_feasible_point_below_the_score_beats_any_infeasible_point() {
        for h in [ConstraintHandling::Flat, ConstraintHandling::Graded] {
            let s = with(h);
            assert!(fitness(&eval(999.0, 0.0), &s) < fitness(&eval(-1e9, 1e-12), &s));
        }
    }

    #[test]
    fn default_is_graded_and_matches_the_paper() {
        let s = Settings::default();
        assert_eq!(ConstraintHandling::default(), ConstraintHandling::Graded);
        assert_eq!((s.swarm_size, s.iterations), (100, 100));
        assert_eq!((s.inertia_start, s.inertia_end), (0.9, 0.4));
        assert_eq!((s.c1, s.c2, s.velocity_clamp), (2.0, 2.0, 1.0));
        assert_eq!((s.infeasible_score, s.seed), (1000.0, 0));
        assert_eq!(s.validate(), Ok(()));
    }

    #[test]
    fn handling_round_trips_through_its_name() {
        for h in [ConstraintHandling::Flat, ConstraintHandling::Graded] {
            assert_eq!(h.to_string().parse::<ConstraintHandling>(), Ok(h));
        }
        assert_eq!("flat".parse(), Ok(ConstraintHandling::Flat));
        assert_eq!("graded".parse(), Ok(ConstraintHandling::Graded));
        assert!("Graded ".parse::<ConstraintHandling>().is_err());
        assert!("".parse::<ConstraintHandling>().is_err());
    }

    #[test]
    fn inertia_falls_linearly_to_the_end_value_at_the_last_update() {
        let s = Settings {
            iterations: 5,
            ..Settings::default()
        };
        let w: Vec<f64> = (1..5).map(|t| s.inertia(t)).collect();
        let expected = [0.775, 0.65, 0.525, 0.4];
        for (a, b) in w.iter().zip(expected) {
            assert!((a - b).abs() < 1e-12, "{w:?}");
        }
        assert_eq!(s.inertia(4), 0.4);
        assert_eq!(s.inertia(0), 0.9);
    }

    fn rejected(s: Settings) -> &'static str {
        match s.validate() {
            Err(Error::InvalidSetting { name, .. }) => name,
            other => panic!("expected an invalid setting, got {other:?}"),
        }
    }

    #[test]
    fn validate_names_the_offending_field() {
        let d = Settings::default;
        let cases: Vec<(Settings, &str)> = vec![
            (
                Settings {
                    swarm_size: 0,
                    ..d()
                },
                "swarm_size",
            ),
            (
                Settings {
                    iterations: 0,
                    ..d()
                },
                "iterations",
            ),
            (
                Settings {
                    swarm_size: usize::MAX,
                    iterations: 2,
                    ..d()
                },
                "iterations",
            ),
            (
                Settings {
                    inertia_start: -0.1,
                    ..d()
                },
                "inertia_start",
            ),
            (
                Settings {
                    inertia_start: f64::NAN,
                    ..d()
                },
                "inertia_start",
            ),
            (
                Settings {
                    inertia_end: 1.6,
                    ..d()
                },
                "inertia_end",
            ),
            (Settings { c1: 0.0, ..d() }, "c1"),
            (
                Settings {
                    c1: f64::INFINITY,
                    ..d()
                },
                "c1",
            ),
            (Settings { c2: -2.0, ..d() }, "c2"),
            (
                Settings {
                    c2: f64::NAN,
                    ..d()
                },
                "c2",
            ),
            (
                Settings {
                    velocity_clamp: 0.0,
                    ..d()
                },
                "velocity_clamp",
            ),
            (
                Settings {
                    velocity_clamp: f64::INFINITY,
                    ..d()
                },
                "velocity_clamp",
            ),
            (
                Settings {
                    infeasible_score: f64::INFINITY,
                    ..d()
                },
                "infeasible_score",
            ),
            (
                Settings {
                    infeasible_score: f64::NAN,
                    ..d()
                },
                "infeasible_score",
            ),
        ];
        for (s, name) in cases {
            assert_eq!(rejected(s), name);
        }
    }

    #[test]
    fn validate_accepts_the_edges_of_each_range() {
        let s = Settings {
            swarm_size: 1,
            iterations: 1,
            inertia_start: 1.5,
            inertia_end: 0.0,
            infeasible_score: -5.0,
            ..Settings::default()
        };
        assert_eq!(s.validate(), Ok(()));
    }
}
