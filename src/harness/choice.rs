//! The typed choices of a run: the method (SPEC §1) and the solver. They
//! are parsed from the command line (clap) and read from and written to
//! runs CSVs (serde) under one spelling each, `name()`.

use serde::{Deserialize, Serialize};
use std::fmt;

/// How the mission is decomposed (SPEC §1).
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
#[serde(rename_all = "kebab-case")]
pub enum Method {
    /// Phase 1, then phase 2 from phase 1's end.
    TwoPhase,
    /// The mission as one process.
    Whole,
}

impl Method {
    /// Both methods, in report order.
    pub const ALL: [Method; 2] = [Method::TwoPhase, Method::Whole];

    /// Name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Method::TwoPhase => "two-phase",
            Method::Whole => "whole",
        }
    }
}

/// Who produced a run's result. The variants are declared in the byte
/// order of their names, so rows sort as they did when solvers were
/// strings.
#[derive(
    Clone,
    Copy,
    Debug,
    PartialEq,
    Eq,
    PartialOrd,
    Ord,
    Hash,
    Serialize,
    Deserialize,
    clap::ValueEnum,
)]
pub enum Solver {
    /// The PSO with the scenario's swarm settings.
    #[serde(rename = "pso")]
    #[value(name = "pso")]
    Pso,
    /// The PSO's result refined by the SQP on Clarabel.
    #[serde(rename = "pso+sqp")]
    #[value(name = "pso+sqp")]
    PsoSqp,
    /// `pso+sqp`'s run flown in the closed loop (issue 13), replanned by
    /// the warm-started SQP.
    #[serde(rename = "pso+sqp-closed-loop")]
    #[value(name = "pso+sqp-closed-loop")]
    PsoSqpClosedLoop,
    /// `pso+sqp` with `sqp.subgrid_safety` on (issue 11): the refined plan
    /// also keeps Eqs. 9, 11–13 between samples. Two-phase only.
    #[serde(rename = "pso+sqp-subgrid")]
    #[value(name = "pso+sqp-subgrid")]
    PsoSqpSubgrid,
    /// `pso`'s run flown in the closed loop, replanned by the PSO.
    #[serde(rename = "pso-closed-loop")]
    #[value(name = "pso-closed-loop")]
    PsoClosedLoop,
    /// The PSO with the paper's swarm in every stage (`RunSettings::paper`).
    #[serde(rename = "pso-paper")]
    #[value(name = "pso-paper")]
    PsoPaper,
}

impl Solver {
    /// Every solver of the run matrix by default.
    pub const ALL: [Solver; 3] = [Solver::Pso, Solver::PsoSqp, Solver::PsoPaper];

    /// The closed-loop solvers (issue 13), two-phase only.
    pub const CLOSED_LOOP: [Solver; 2] = [Solver::PsoClosedLoop, Solver::PsoSqpClosedLoop];

    /// The solver that flies `self`'s runs in the closed loop, if any.
    pub fn closed_loop(self) -> Option<Solver> {
        match self {
            Solver::Pso => Some(Solver::PsoClosedLoop),
            Solver::PsoSqp => Some(Solver::PsoSqpClosedLoop),
            _ => None,
        }
    }

    /// The open-loop solver a closed-loop solver starts from.
    pub fn open_loop(self) -> Solver {
        match self {
            Solver::PsoClosedLoop => Solver::Pso,
            Solver::PsoSqpClosedLoop => Solver::PsoSqp,
            other => other,
        }
    }

    /// Whether `self` makes rows for `method` (the closed loop and the
    /// sub-grid refinement have no whole method).
    pub fn runs_for(self, method: Method) -> bool {
        method == Method::TwoPhase
            || !(Solver::CLOSED_LOOP.contains(&self) || self == Solver::PsoSqpSubgrid)
    }

    /// Name used in files and tables.
    pub fn name(self) -> &'static str {
        match self {
            Solver::Pso => "pso",
            Solver::PsoPaper => "pso-paper",
            Solver::PsoSqp => "pso+sqp",
            Solver::PsoSqpClosedLoop => "pso+sqp-closed-loop",
            Solver::PsoSqpSubgrid => "pso+sqp-subgrid",
            Solver::PsoClosedLoop => "pso-closed-loop",
        }
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

impl fmt::Display for Solver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.pad(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::ValueEnum;

    #[test]
    fn one_spelling_for_the_command_line_the_csv_and_the_tables() {
        let more = [Solver::PsoSqpSubgrid];
        for solver in Solver::ALL
            .into_iter()
            .chain(Solver::CLOSED_LOOP)
            .chain(more)
        {
            let value = solver.to_possible_value().expect("not skipped");
            assert_eq!(value.get_name(), solver.name());
            let json = serde_spelling(&solver);
            assert_eq!(json, solver.name());
        }
        for method in Method::ALL {
            let value = method.to_possible_value().expect("not skipped");
            assert_eq!(value.get_name(), method.name());
            assert_eq!(serde_spelling(&method), method.name());
        }
    }

    /// The serde spelling of a unit variant, through toml's string value.
    fn serde_spelling<T: Serialize>(value: &T) -> String {
        toml::Value::try_from(value)
            .expect("a unit variant serialises")
            .as_str()
            .expect("as a string")
            .to_string()
    }
}
