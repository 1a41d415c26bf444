//! The lifted model's sparse Jacobians and block Hessian against central
//! differences, for phase 2 and phase 1 with a free tf1, at seeded random
//! points and multipliers, by `support::central`'s differences.

use crate::support::central::{self, probe, relative_error, Side};
use nlp::{Multipliers, Problem, SparseModel, Triplets};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use uaav_auv_bench::harness::row_budget;
use uaav_auv_bench::scenario::Scenario;
use uaav_auv_bench::transcription::lifted::{model_at, Blocks};
use uaav_auv_bench::transcription::{Phase1FreeTime, Phase2, WholeFreeContact};

fn scenario() -> Scenario {
    crate::support::bundled("static")
}

/// The static scenario with sub-grid rows on 3 sub-steps (few, to keep
/// the lifted problem small).
fn subgrid_scenario() -> Scenario {
    let mut s = scenario();
    s.sqp.refinement.subgrid_safety = true;
    s.report.subgrid_steps = 3;
    s
}

fn phase2(s: &Scenario) -> Phase2 {
    let mut uaav = s.uaav.start.state();
    uaav.position = [-1000.0, 120.0, 20.0];
    uaav.speed = 30.0;
    Phase2::new(s, 8, (uaav, s.auv.start.state()), 16.0, s.true_track()).with_rows(row_budget(s))
}

fn random_point<P: Problem>(p: &P, rng: &mut ChaCha8Rng) -> Vec<f64> {
    (0..p.dim())
        .map(|j| rng.random_range(p.lower()[j]..p.upper()[j]))
        .collect()
}

/// Every row of a model, stacked: terms, equalities, inequalities.
fn rows(m: &SparseModel) -> Vec<f64> {
    [&m.terms[..], &m.equalities, &m.inequalities].concat()
}

/// The stacked Jacobian as a dense matrix, rows × columns.
fn dense_jacobian(m: &SparseModel, columns: usize) -> Vec<Vec<f64>> {
    let mut out =
        vec![vec![0.0; columns]; m.terms.len() + m.equalities.len() + m.inequalities.len()];
    let mut add = |t: &Triplets, offset: usize| {
        for ((&r, &c), &v) in t.rows.iter().zip(&t.cols).zip(&t.values) {
            out[offset + r][c] += v;
        }
    };
    add(&m.terms_jacobian, 0);
    add(&m.equalities_jacobian, m.terms.len());
    add(&m.inequalities_jacobian, m.terms.len() + m.equalities.len());
    out
}

fn dense_hessian(m: &SparseModel, columns: usize) -> Vec<Vec<f64>> {
    let mut h = vec![vec![0.0; columns]; columns];
    for b in &m.hessian {
        let k = b.variables.len();
        for (a, &va) in b.variables.iter().enumerate() {
            for (c, &vc) in b.variables.iter().enumerate() {
                assert!(
                    (b.values[a * k + c] - b.values[c * k + a]).abs()
                        <= 1e-9 * (1.0 + b.values[a * k + c].abs()),
                    "a Hessian block is not symmetric"
                );
                h[va][vc] += b.values[a * k + c];
            }
        }
    }
    h
}

/// The model at the lifted vector `z` = (x, aux), the first `n` entries x.
fn model_of<P: Blocks>(p: &P, z: &[f64], n: usize, w: Option<&Multipliers>) -> SparseModel {
    let mut m = SparseModel::default();
    model_at(p, &z[..n], Some(&z[n..]), w, &mut m);
    m
}

fn random_multipliers(m: &SparseModel, rng: &mut ChaCha8Rng) -> Multipliers {
    let mut draw = |n: usize| (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
    Multipliers {
        terms: draw(m.terms.len()),
        equalities: draw(m.equalities.len()),
        inequalities: draw(m.inequalities.len()),
    }
}

/// `Jᵀ w`: the Lagrangian's gradient.
fn lagrangian_gradient(m: &SparseModel, w: &Multipliers, columns: usize) -> Vec<f64> {
    let weights = [&w.terms[..], &w.equalities, &w.inequalities].concat();
    let jac = dense_jacobian(m, columns);
    (0..columns)
        .map(|c| jac.iter().zip(&weights).map(|(row, wi)| row[c] * wi).sum())
        .collect()
}

/// Checks a few random columns of the Jacobian and of the Hessian at a few
/// random points; returns the largest relative errors.
fn check<P: Blocks>(p: &P, seed: u64, points: usize) -> (f64, f64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut jac_err, mut hess_err) = (0.0_f64, 0.0_f64);
    for _ in 0..points {
        let x = random_point(p, &mut rng);
        let mut m = SparseModel::default();
        model_at(p, &x, None, None, &mut m);
        let columns = x.len() + m.aux.len();
        let w = random_multipliers(&m, &mut rng);
        let aux = m.aux.clone();
        let mut m = SparseModel::default();
        model_at(p, &x, Some(&aux), Some(&w), &mut m);
        let jac = dense_jacobian(&m, columns);
        let hess = dense_hessian(&m, columns);
        let z = [&x[..], &aux].concat();
        for _ in 0..12 {
            let j = rng.random_range(0..columns);
            let (mut plus, mut minus) = (SparseModel::default(), SparseModel::default());
            let steps = probe(&z, j, central::step(z[j], 1e-6), |side, zs| {
                let m = model_of(p, zs, x.len(), Some(&w));
                match side {
                    Side::Plus => plus = m,
                    Side::Minus => minus = m,
                }
            });
            for (r, (a, b)) in rows(&plus).iter().zip(rows(&minus)).enumerate() {
                let fd = steps.central(b, *a);
                jac_err = jac_err.max(relative_error(jac[r][j], fd));
            }
            let (gp, gm) = (
                lagrangian_gradient(&plus, &w, columns),
                lagrangian_gradient(&minus, &w, columns),
            );
            for c in 0..columns {
                let fd = steps.central(gm[c], gp[c]);
                hess_err = hess_err.max(relative_error(hess[c][j], fd));
            }
        }
    }
    (jac_err, hess_err)
}

#[test]
fn phase2_jacobian_and_hessian_match_central_differences() {
    let s = scenario();
    let (jac, hess) = check(&phase2(&s), 11, 6);
    assert!(jac < 1e-6, "Jacobian relative error {jac:e}");
    assert!(hess < 1e-5, "Hessian relative error {hess:e}");
}

#[test]
fn phase1_jacobian_and_hessian_match_central_differences() {
    let s = scenario();
    let (jac, hess) = check(&Phase1FreeTime::new(&s, 8).with_rows(row_budget(&s)), 12, 6);
    assert!(jac < 1e-6, "Jacobian relative error {jac:e}");
    assert!(hess < 1e-5, "Hessian relative error {hess:e}");
}

/// At the lifting of random points the defects vanish and the values
/// pass gives the model's rows.
fn assert_zero_defects<P: Blocks + nlp::Lifted>(p: &P, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..10 {
        let x = random_point(p, &mut rng);
        let mut m = SparseModel::default();
        nlp::Lifted::model(p, &x, None, &mut m);
        let worst = m.equalities.iter().fold(0.0_f64, |a, e| a.max(e.abs()));
        assert!(worst < 1e-9, "defect {worst:e} at the lifting");
        let mut v = nlp::RowValues::default();
        nlp::Lifted::values(p, &x, &mut v);
        assert_eq!(v.inequalities, m.inequalities);
        assert_eq!(v.terms, m.terms);
    }
}

#[test]
fn the_lifting_has_zero_defects_and_the_rows_of_the_values_pass() {
    assert_zero_defects(&phase2(&scenario()), 13);
}

#[test]
fn subgrid_rows_have_exact_derivatives_and_the_lifting_zero_defects() {
    let s = subgrid_scenario();
    let (jac, hess) = check(&phase2(&s), 14, 4);
    assert!(jac < 1e-6, "phase 2 Jacobian relative error {jac:e}");
    assert!(hess < 1e-5, "phase 2 Hessian relative error {hess:e}");
    let (jac, hess) = check(&Phase1FreeTime::new(&s, 8).with_rows(row_budget(&s)), 15, 4);
    assert!(jac < 1e-6, "phase 1 Jacobian relative error {jac:e}");
    assert!(hess < 1e-5, "phase 1 Hessian relative error {hess:e}");
    let (plain, safe) = (phase2(&scenario()), phase2(&s));
    let mut rng = ChaCha8Rng::seed_from_u64(16);
    for _ in 0..5 {
        let x = random_point(&plain, &mut rng);
        let (mut a, mut b) = (SparseModel::default(), SparseModel::default());
        nlp::Lifted::model(&plain, &x, None, &mut a);
        nlp::Lifted::model(&safe, &x, None, &mut b);
        // Two inner moments per interval: twice the lifted states, and
        // more rows (the pair's at every inner moment).
        assert_eq!(b.aux.len(), 3 * a.aux.len());
        assert!(b.inequalities.len() > a.inequalities.len());
        let worst = b.equalities.iter().fold(0.0_f64, |m, e| m.max(e.abs()));
        assert!(worst < 1e-9, "defect {worst:e} at the lifting");
    }
}

fn whole_free(s: &Scenario) -> WholeFreeContact {
    WholeFreeContact::new(s, 6, s.true_track()).with_rows(row_budget(s))
}

#[test]
fn whole_free_contact_jacobian_and_hessian_match_central_differences() {
    let s = scenario();
    let (jac, hess) = check(&whole_free(&s), 17, 6);
    assert!(jac < 1e-6, "Jacobian relative error {jac:e}");
    assert!(hess < 1e-5, "Hessian relative error {hess:e}");
}

#[test]
fn whole_free_contact_lifting_has_zero_defects() {
    assert_zero_defects(&whole_free(&scenario()), 18);
}

/// The model without multipliers (first-order dual numbers) has the
/// values and Jacobians of the second-order pass to the bit: the same
/// model with zero multipliers, whose Hessian is then empty.
fn assert_first_order_pass_is_exact<P: Blocks>(p: &P, seed: u64) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for _ in 0..3 {
        let x = random_point(p, &mut rng);
        let mut first = SparseModel::default();
        model_at(p, &x, None, None, &mut first);
        let zero = Multipliers {
            terms: vec![0.0; first.terms.len()],
            equalities: vec![0.0; first.equalities.len()],
            inequalities: vec![0.0; first.inequalities.len()],
        };
        let mut second = SparseModel::default();
        model_at(p, &x, None, Some(&zero), &mut second);
        assert!(first.hessian.is_empty() && second.hessian.is_empty());
        assert!(!first.inequalities_jacobian.is_empty());
        assert_eq!(first, second);
    }
}

#[test]
fn the_model_without_multipliers_is_the_second_order_pass_to_the_bit() {
    let s = scenario();
    assert_first_order_pass_is_exact(&phase2(&s), 21);
    let free = Phase1FreeTime::new(&s, 8).with_rows(row_budget(&s));
    assert_first_order_pass_is_exact(&free, 22);
    assert_first_order_pass_is_exact(&whole_free(&s), 23);
}
