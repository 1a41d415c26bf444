//! Worst value per constraint family, and the normalised measure of
//! infeasibility that the `graded` constraint handling scores (SPEC §6).

use crate::model::{Control, Family, Lanes, Mask, Real, Sink, State, FAMILY_COUNT, LANES};

/// Worst (largest) signed violation of every family over a trajectory;
/// `-∞` for a family that never applied.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Violations {
    worst: [f64; FAMILY_COUNT],
}

impl Default for Violations {
    fn default() -> Self {
        Violations {
            worst: [f64::NEG_INFINITY; FAMILY_COUNT],
        }
    }
}

/// Unit in which each family's violation counts in the graded measure:
/// 1 (ratio) for controls, 10 m/s for speeds, 10 m for distances, 0.5 rad
/// for angles. (choice) Any fixed positive scales keep "every feasible
/// particle beats every infeasible one"; these make one unit of each
/// family matter about equally.
fn graded_scale(family: Family) -> f64 {
    match family.unit() {
        "ratio" => 1.0,
        "m/s" => 10.0,
        "rad" => 0.5,
        _ => 10.0,
    }
}

impl Violations {
    /// Worst value of `family` (`-∞` when it never applied).
    pub fn worst(&self, family: Family) -> f64 {
        self.worst[family.index()]
    }

    /// Whether `family` applied at least once.
    pub fn applied(&self, family: Family) -> bool {
        self.worst[family.index()] > f64::NEG_INFINITY
    }

    /// Folds one value into its family.
    #[inline]
    pub fn record(&mut self, family: Family, value: f64) {
        let w = &mut self.worst[family.index()];
        if value > *w || value.is_nan() {
            *w = value;
        }
    }

    /// Every family satisfied (a NaN counts as violated).
    pub fn feasible(&self) -> bool {
        Family::ALL.iter().all(|&f| !self.is_violated(f))
    }

    /// The largest violation over all families, in their own units (0 when feasible).
    pub fn max_violation(&self) -> f64 {
        self.worst.iter().fold(0.0, |acc: f64, &w| {
            if w.is_nan() {
                f64::INFINITY
            } else {
                acc.max(w)
            }
        })
    }

    /// Sum over families of each family's worst violation in its graded
    /// unit: a measure that does not reward short missions (SPEC §6).
    pub fn graded_measure(&self) -> f64 {
        Family::ALL
            .iter()
            .map(|&f| {
                let w = self.worst(f);
                if w.is_nan() {
                    1e6
                } else {
                    w.max(0.0) / graded_scale(f)
                }
            })
            .sum()
    }

    /// Whether `family` is violated (a NaN counts as violated).
    pub fn is_violated(&self, family: Family) -> bool {
        let w = self.worst(family);
        w > 0.0 || w.is_nan()
    }

    /// Families that are violated.
    pub fn violated(&self) -> Vec<Family> {
        Family::ALL
            .iter()
            .copied()
            .filter(|&f| self.is_violated(f))
            .collect()
    }
}

impl<T: Real> Sink<T> for Violations {
    #[inline]
    fn constraint(&mut self, family: Family, value: T) {
        self.record(family, value.re());
    }
}

/// [`Violations`] that says it is [`Sink::exhausted`] once the graded
/// measure exceeds a budget: the swarm's early exit
/// ([`nlp::Problem::evaluate_within`]). The measure is recomputed only
/// when a family's worst value rises above zero, and never under an
/// infinite budget.
#[derive(Clone, Copy, Debug)]
pub struct Budgeted {
    /// Worst value per family of the rows seen so far.
    pub violations: Violations,
    budget: f64,
    exhausted: bool,
}

impl Budgeted {
    /// Nothing seen yet; exhausted once the graded measure exceeds `budget`.
    pub fn new(budget: f64) -> Self {
        Budgeted {
            violations: Violations::default(),
            budget,
            exhausted: false,
        }
    }
}

impl<T: Real> Sink<T> for Budgeted {
    #[inline]
    fn constraint(&mut self, family: Family, value: T) {
        let (v, old) = (value.re(), self.violations.worst(family));
        self.violations.record(family, v);
        if self.budget < f64::INFINITY && !self.exhausted && ((v > 0.0 && v > old) || v.is_nan()) {
            self.exhausted = self.violations.graded_measure() > self.budget;
        }
    }
    fn exhausted(&self) -> bool {
        self.exhausted
    }
}

/// [`Budgeted`] of [`LANES`] particles simulated at once: each lane folds
/// the rows of its own particle while it is active, and is exhausted at
/// the same sampling moment as that particle's [`Budgeted`] would be.
#[derive(Clone, Copy, Debug)]
pub(crate) struct BudgetedLanes {
    worst: [[f64; LANES]; FAMILY_COUNT],
    /// `worst` when [`BudgetedLanes::exhausted`] last judged the lane (NaN
    /// before that): where nothing differs, the graded measure and so the
    /// verdict are those of that time.
    judged: [[f64; LANES]; FAMILY_COUNT],
    budget: [f64; LANES],
    exhausted: Mask,
}

impl BudgetedLanes {
    /// Nothing seen yet; lane `i` exhausted once its graded measure
    /// exceeds `budget[i]`.
    pub(crate) fn new(budget: [f64; LANES]) -> Self {
        BudgetedLanes {
            worst: [[f64::NEG_INFINITY; LANES]; FAMILY_COUNT],
            judged: [[f64::NAN; LANES]; FAMILY_COUNT],
            budget,
            exhausted: [false; LANES],
        }
    }

    /// Lane `i` starts afresh, exhausted once past `budget`.
    pub(crate) fn reset(&mut self, i: usize, budget: f64) {
        self.reset_to(i, budget, &Violations::default());
    }

    /// Lane `i` starts from the rows already folded into `seen`, as a
    /// [`Budgeted`] that has seen them (judged at the next
    /// [`BudgetedLanes::exhausted`]).
    pub(crate) fn reset_to(&mut self, i: usize, budget: f64, seen: &Violations) {
        for ((family, judged), &w) in self.worst.iter_mut().zip(&mut self.judged).zip(&seen.worst) {
            (family[i], judged[i]) = (w, f64::NAN);
        }
        (self.budget[i], self.exhausted[i]) = (budget, false);
    }

    /// Folds one row of every lane marked in `active` into its family
    /// ([`Violations::record`] lane by lane).
    #[inline(always)]
    pub(crate) fn record(&mut self, family: Family, value: Lanes, active: Mask) {
        let worst = &mut self.worst[family.index()];
        for i in 0..LANES {
            let (v, w) = (value.0[i], worst[i]);
            let take = active[i] & ((v > w) | v.is_nan());
            worst[i] = if take { v } else { w };
        }
    }

    /// Which lanes are exhausted. [`Budgeted`] decides at each row that
    /// raises a family above zero; its graded measure changes only at
    /// those rows and never falls, so deciding here, for the lanes with a
    /// family above zero (or NaN) that differs from when the lane was last
    /// judged, gives the same verdict at every sampling moment.
    #[inline(always)]
    pub(crate) fn exhausted(&mut self) -> Mask {
        let mut changed = [false; LANES];
        for (worst, judged) in self.worst.iter().zip(&self.judged) {
            for i in 0..LANES {
                let w = worst[i];
                changed[i] |= (w != judged[i]) & ((w > 0.0) | w.is_nan());
            }
        }
        for i in 0..LANES {
            if changed[i] && !self.exhausted[i] && self.budget[i] < f64::INFINITY {
                self.exhausted[i] = self.lane(i).graded_measure() > self.budget[i];
                for (worst, judged) in self.worst.iter().zip(&mut self.judged) {
                    judged[i] = worst[i];
                }
            }
        }
        self.exhausted
    }

    /// The worst values of lane `i`.
    pub(crate) fn lane(&self, i: usize) -> Violations {
        Violations {
            worst: std::array::from_fn(|f| self.worst[f][i]),
        }
    }
}

/// One sampling moment of a recorded trajectory, plain values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Mission time (s) from t0 = 0.
    pub t: f64,
    pub uaav: State<f64>,
    pub uaav_control: Control<f64>,
    pub auv: State<f64>,
    pub auv_control: Control<f64>,
}

/// A sink that keeps every sampling moment as well as the violations.
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    pub violations: Violations,
    pub samples: Vec<Sample>,
}

impl<T: Real> Sink<T> for Recorder {
    fn constraint(&mut self, family: Family, value: T) {
        self.violations.record(family, value.re());
    }
    fn sample(&mut self, t: T, uaav: (&State<T>, &Control<T>), auv: (&State<T>, &Control<T>)) {
        self.samples.push(Sample {
            t: t.re(),
            uaav: uaav.0.re(),
            uaav_control: uaav.1.re(),
            auv: auv.0.re(),
            auv_control: auv.1.re(),
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A random row: mostly ordinary values, sometimes a NaN, a zero or a
    /// large violation.
    fn row(rng: &mut impl Rng) -> f64 {
        match rng.random_range(0..20) {
            0 => f64::NAN,
            1 => 0.0,
            2 => rng.random_range(0.0..50.0),
            _ => rng.random_range(-3.0..0.5),
        }
    }

    /// Every lane of a [`BudgetedLanes`] is exhausted at each sampling
    /// moment exactly when a [`Budgeted`] fed the same rows is, whatever
    /// the budget (∞, 0, negative, small) and however lanes are reset,
    /// idle or restarted from rows already seen.
    #[test]
    fn the_lanes_judge_each_lane_as_its_own_budgeted_sink() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let budget = |rng: &mut rand_chacha::ChaCha8Rng| match rng.random_range(0..4) {
            0 => f64::INFINITY,
            1 => 0.0,
            2 => -0.5,
            _ => rng.random_range(0.0..3.0),
        };
        let budgets: [f64; LANES] = std::array::from_fn(|_| budget(&mut rng));
        let mut lanes = BudgetedLanes::new(budgets);
        let mut alone = budgets.map(Budgeted::new);
        let mut seen = Violations::default();
        let (mut judged, mut exhausted) = (0, 0);
        for moment in 0..3000 {
            for _ in 0..rng.random_range(0..6) {
                let family = Family::ALL[rng.random_range(0..FAMILY_COUNT)];
                let value = Lanes::from_fn(|_| row(&mut rng));
                let active: Mask = std::array::from_fn(|_| rng.random_bool(0.8));
                lanes.record(family, value, active);
                for i in (0..LANES).filter(|&i| active[i]) {
                    alone[i].constraint(family, value.0[i]);
                }
                seen.record(family, value.0[0]);
            }
            let verdict = lanes.exhausted();
            for i in 0..LANES {
                assert_eq!(verdict[i], alone[i].exhausted, "lane {i}, moment {moment}");
                judged += 1;
                exhausted += usize::from(verdict[i]);
            }
            if rng.random_bool(0.05) {
                let i = rng.random_range(0..LANES);
                let b = budget(&mut rng);
                if rng.random_bool(0.5) {
                    lanes.reset(i, b);
                    alone[i] = Budgeted::new(b);
                } else {
                    lanes.reset_to(i, b, &seen);
                    alone[i] = Budgeted::new(b);
                    for f in Family::ALL {
                        alone[i].constraint(f, seen.worst(f));
                    }
                }
            }
        }
        assert!(
            exhausted > judged / 10 && exhausted < judged * 9 / 10,
            "{exhausted} of {judged}"
        );
    }
}
