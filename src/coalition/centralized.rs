//! The centralized optimum: the best mapping of all followers onto all C x S
//! places, as if the leaders could pool what they know.
//!
//! Objective (lexicographic, the gamma penalty with `L -> infinity`): most
//! places filled, then the best resource value, then least total distance.
//! Without extra resources the problem is a rectangular linear assignment
//! (places x followers, an infeasible pair priced as "left empty") solved
//! exactly by the project's dense shortest-augmenting-path solver
//! ([`super::solver`]). With extra resources the value
//! is not separable per place and an exact MILP (good_lp + microlp) is solved
//! in lexicographic stages. Neither enumerates.

use good_lp::{
    constraint, microlp, variable, Expression, ProblemVariables, Solution, SolverModel, Variable,
};

use super::assignment::{Assigned, Assignment};
use super::instance::Instance;

/// Why the optimum could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum CentralizedError {
    /// The assignment solver rejected the matrix (non-finite distances).
    #[error("assignment solver failed on a {rows}x{cols} matrix: {reason}")]
    Assignment {
        /// Rows (places).
        rows: usize,
        /// Columns (followers, padded to the places).
        cols: usize,
        /// Solver message.
        reason: String,
    },
    /// The MILP solver failed.
    #[error("MILP solver failed at stage `{stage}`: {reason}")]
    Milp {
        /// Which lexicographic stage.
        stage: &'static str,
        /// Solver message.
        reason: String,
    },
}

/// The optimum of `inst`, by the cheapest exact solver for its objective.
pub fn solve(inst: &Instance) -> Result<Assignment, CentralizedError> {
    if inst.has_resources() {
        solve_milp(inst)
    } else {
        solve_lsap(inst)
    }
}

/// The matrix the assignment solver gets: one row per place, one column per
/// follower, plus `places - followers` padding columns when followers are
/// fewer. A feasible pair costs its distance; an infeasible one (or a padding
/// column) costs `empty`, more than any total distance can be, and stands for
/// "place left empty". Minimising the sum therefore fills the most places
/// first, then minimises distance. Returns (rows, columns, row-major costs,
/// empty).
pub fn lsap_matrix(inst: &Instance) -> (usize, usize, Vec<f64>, f64) {
    let places = inst.places();
    let n = inst.followers().len();
    let m = places.len();
    let cols = n.max(m);
    let mut cost = vec![f64::NAN; m * cols];
    let mut worst_total = 0.0;
    for (p, place) in places.iter().enumerate() {
        let mut worst: f64 = 0.0;
        for j in 0..n {
            if inst.eligible(j, place.coalition) {
                let d = inst.distance(j, place);
                cost[p * cols + j] = d;
                worst = worst.max(d);
            }
        }
        worst_total += worst;
    }
    let empty = 2.0 * worst_total + 1.0;
    for c in &mut cost {
        if c.is_nan() {
            *c = empty;
        }
    }
    (m, cols, cost, empty)
}

/// Exact optimum of the separable objective by linear assignment.
pub fn solve_lsap(inst: &Instance) -> Result<Assignment, CentralizedError> {
    let places = inst.places();
    let n = inst.followers().len();
    let (m, cols, cost, empty) = lsap_matrix(inst);
    let pairs = super::solver::solve(m, cols, &cost).map_err(|e| CentralizedError::Assignment {
        rows: m,
        cols,
        reason: e.to_string(),
    })?;
    let mut out = Vec::new();
    for (p, j) in pairs {
        if j < n && cost[p * cols + j] < empty {
            out.push(Assigned {
                coalition: places[p].coalition,
                sector: places[p].sector,
                drone: j,
            });
        }
    }
    Ok(Assignment::new(out))
}

/// Exact optimum of the full lexicographic objective by MILP stages:
/// (1) most places filled, (2) most resource requirements met, (3) least
/// over-provisioning of the met ones, (4) least distance.
pub fn solve_milp(inst: &Instance) -> Result<Assignment, CentralizedError> {
    let model = Model::new(inst);
    let filled = model.optimise(inst, Stage::Filled, &[])?;
    let met = model.optimise(inst, Stage::Met, &[(Stage::Filled, filled)])?;
    let surplus = model.optimise(
        inst,
        Stage::Surplus,
        &[(Stage::Filled, filled), (Stage::Met, met)],
    )?;
    model.assignment(
        inst,
        &[
            (Stage::Filled, filled),
            (Stage::Met, met),
            (Stage::Surplus, surplus),
        ],
    )
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum Stage {
    Filled,
    Met,
    Surplus,
    Distance,
}

impl Stage {
    fn name(self) -> &'static str {
        match self {
            Stage::Filled => "filled",
            Stage::Met => "requirements met",
            Stage::Surplus => "over-provisioning",
            Stage::Distance => "distance",
        }
    }
}

/// The variables of the MILP, rebuilt for each stage (good_lp consumes them).
struct Model {
    /// (place, follower, distance) of every feasible pair.
    pairs: Vec<(usize, usize, f64)>,
    /// (coalition, resource, need) of every requirement.
    needs: Vec<(usize, usize, f64)>,
}

struct Built {
    vars: ProblemVariables,
    x: Vec<Variable>,
    y: Vec<Variable>,
    z: Vec<Variable>,
}

impl Model {
    fn new(inst: &Instance) -> Model {
        let places = inst.places();
        let mut pairs = Vec::new();
        for (p, place) in places.iter().enumerate() {
            for j in 0..inst.followers().len() {
                if inst.eligible(j, place.coalition) {
                    pairs.push((p, j, inst.distance(j, place)));
                }
            }
        }
        let mut needs = Vec::new();
        for c in &inst.coalitions {
            for (l, need) in c.requirement.resources.iter().enumerate() {
                if *need > 0.0 {
                    needs.push((c.id, l, *need));
                }
            }
        }
        Model { pairs, needs }
    }

    fn build(&self) -> Built {
        let mut vars = ProblemVariables::new();
        let x = self
            .pairs
            .iter()
            .map(|_| vars.add(variable().binary()))
            .collect();
        let y = self
            .needs
            .iter()
            .map(|_| vars.add(variable().binary()))
            .collect();
        let z = self
            .needs
            .iter()
            .map(|_| vars.add(variable().min(0.0)))
            .collect();
        Built { vars, x, y, z }
    }

    fn objective(&self, b: &Built, stage: Stage) -> Expression {
        match stage {
            Stage::Filled => b.x.iter().copied().map(Expression::from).sum(),
            Stage::Met => b.y.iter().copied().map(Expression::from).sum(),
            Stage::Surplus => b.z.iter().map(|z| -Expression::from(*z)).sum(),
            Stage::Distance => self
                .pairs
                .iter()
                .zip(&b.x)
                .map(|((_, _, d), x)| -(*d / 1000.0) * *x)
                .sum(),
        }
    }

    fn solve_stage(
        &self,
        inst: &Instance,
        stage: Stage,
        fixed: &[(Stage, f64)],
    ) -> Result<(f64, Vec<bool>), CentralizedError> {
        let b = self.build();
        let places = inst.places();
        let objective = self.objective(&b, stage);
        let fixed: Vec<(Expression, f64)> = fixed
            .iter()
            .map(|(s, v)| (self.objective(&b, *s), *v))
            .collect();
        let err = |e: good_lp::ResolutionError| CentralizedError::Milp {
            stage: stage.name(),
            reason: e.to_string(),
        };
        let mut problem = b.vars.maximise(objective.clone()).using(microlp);
        for p in 0..places.len() {
            let e: Expression = self
                .pairs
                .iter()
                .zip(&b.x)
                .filter(|((q, _, _), _)| *q == p)
                .map(|(_, x)| *x)
                .sum();
            problem = problem.with(constraint!(e <= 1));
        }
        for j in 0..inst.followers().len() {
            let e: Expression = self
                .pairs
                .iter()
                .zip(&b.x)
                .filter(|((_, k, _), _)| *k == j)
                .map(|(_, x)| *x)
                .sum();
            problem = problem.with(constraint!(e <= 1));
        }
        for (i, (k, l, need)) in self.needs.iter().enumerate() {
            let have: Expression = self
                .pairs
                .iter()
                .zip(&b.x)
                .filter(|((p, _, _), _)| places[*p].coalition == *k)
                .map(|((_, j, _), x)| inst.followers()[*j].identity.resources[*l] / need * *x)
                .sum();
            let most: f64 = inst
                .followers()
                .iter()
                .map(|f| f.identity.resources[*l] / need)
                .sum::<f64>()
                + 1.0;
            problem = problem.with(constraint!(have.clone() >= b.y[i]));
            // z >= have / need when the requirement is met (big-M otherwise).
            problem = problem.with(constraint!(b.z[i] >= have - most * (1 - b.y[i])));
        }
        for (e, value) in fixed {
            problem = problem.with(constraint!(e >= value - 1e-6));
        }
        let sol = problem.solve().map_err(err)?;
        let chosen = b.x.iter().map(|x| sol.value(*x) > 0.5).collect();
        Ok((sol.eval(&objective), chosen))
    }

    fn optimise(
        &self,
        inst: &Instance,
        stage: Stage,
        fixed: &[(Stage, f64)],
    ) -> Result<f64, CentralizedError> {
        self.solve_stage(inst, stage, fixed).map(|(v, _)| v)
    }

    fn assignment(
        &self,
        inst: &Instance,
        fixed: &[(Stage, f64)],
    ) -> Result<Assignment, CentralizedError> {
        let (_, chosen) = self.solve_stage(inst, Stage::Distance, fixed)?;
        let places = inst.places();
        let out = self
            .pairs
            .iter()
            .zip(chosen)
            .filter(|(_, c)| *c)
            .map(|((p, j, _), _)| Assigned {
                coalition: places[*p].coalition,
                sector: places[*p].sector,
                drone: *j,
            })
            .collect();
        Ok(Assignment::new(out))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Mission;
    use std::path::Path;

    fn fig4() -> Mission {
        Mission::load(Path::new(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/mission_configs/paper_fig4.toml"
        )))
        .unwrap()
    }

    #[test]
    fn lsap_and_milp_agree_on_the_separable_objective() {
        let m = fig4();
        for seed in 0..5 {
            let inst = Instance::generate(&m, seed);
            let a = solve_lsap(&inst).unwrap();
            let b = solve_milp(&inst).unwrap();
            a.validate(&inst).unwrap();
            b.validate(&inst).unwrap();
            let (sa, sb) = (a.score(&inst), b.score(&inst));
            assert_eq!(sa.filled, sb.filled, "seed {seed}");
            assert!(
                (sa.distance_m - sb.distance_m).abs() < 1e-3,
                "seed {seed}: {sa:?} vs {sb:?}"
            );
        }
    }
}
