//! The lifted, second-order view of a transcription (SPEC §5, "Lifting"):
//! the states at the sampling moments become auxiliary variables tied to
//! the decision vector by the RK4 defects `x_{k+1} − RK4(x_k, u_k, h_k)`.
//!
//! A transcription splits its simulation into small *blocks* — one RK4
//! step of one vehicle with that moment's constraints, the pair's
//! constraints at one moment, the final moment — each a function of at
//! most [`LOCAL`] inputs (a state, the collocation values of the segment it
//! reads, the final time). The engine here evaluates every block with
//! second-order dual numbers seeded on its own inputs, through the same
//! generic model code as the swarm's fitness, and scatters the values,
//! sparse Jacobian rows and the block's Lagrangian Hessian into an
//! [`nlp::SparseModel`]. The auxiliary values are the transcription's own
//! simulation of `x`, so every row equals the single-shooting row at the
//! same point.

use super::sym_dual::{self, SymDual1, SymDual2};
use crate::model::{Family, Real, Sink, State};
use nalgebra::{Const, U1};
use num_dual::DualSVec64;

/// Most inputs a block may have.
pub const LOCAL: usize = sym_dual::DIRECTIONS;

/// First-order scalar of a values pass (its gradient tells constant rows).
type Dual1 = DualSVec64<LOCAL>;
/// Second-order scalar of a model pass.
type Dual2 = SymDual2;

crate::model::real::impl_real_for_dual!(Dual1);

/// One input of a block.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Input {
    /// Decision variable `j`.
    Decision(usize),
    /// The six state components of a lifted vehicle at a sampling moment;
    /// moment 0 is the known start and is a constant.
    State { vehicle: usize, moment: usize },
}

/// One block: what it computes (the transcription's own description) and
/// its inputs, in the order the transcription reads them.
#[derive(Clone, Debug)]
pub struct Block<K> {
    pub kind: K,
    pub inputs: Vec<Input>,
}

/// What a block emits: inequality rows (through [`Sink`]), the RK4 result
/// that defines a lifted state, and the objective terms.
#[derive(Debug)]
pub struct BlockOut<T> {
    rows: Vec<T>,
    defects: Vec<(usize, usize, State<T>)>,
    terms: Vec<T>,
    debris_rows_in_air: bool,
}

impl<T> BlockOut<T> {
    /// An empty block output; `debris_rows_in_air` as
    /// [`super::RowBudget::debris_rows_in_air`].
    pub fn new(debris_rows_in_air: bool) -> Self {
        BlockOut {
            rows: Vec::new(),
            defects: Vec::new(),
            terms: Vec::new(),
            debris_rows_in_air,
        }
    }
}

impl<T: Real> Sink<T> for BlockOut<T> {
    fn constraint(&mut self, _family: Family, value: T) {
        self.rows.push(value);
    }
    fn smooth_rows(&self) -> bool {
        true
    }
    fn debris_rows_in_air(&self) -> bool {
        self.debris_rows_in_air
    }
}

impl<T: Real> BlockOut<T> {
    /// `state` is RK4's result for `vehicle` at `moment`: its defect against
    /// the lifted state there becomes six equality rows.
    pub fn defect(&mut self, vehicle: usize, moment: usize, state: State<T>) {
        self.defects.push((vehicle, moment, state));
    }
    /// The objective terms (emitted by one block only).
    pub fn terms(&mut self, terms: Vec<T>) {
        self.terms = terms;
    }
}

/// A transcription split into blocks.
pub trait Blocks: nlp::Problem {
    /// What a block computes.
    type Kind;
    /// Lengths of the objective terms.
    fn block_term_dims(&self) -> &[usize];
    /// The transcription's rows: its `backoff` tightens every row that
    /// depends on `x` (see [`super::derivatives::linearize_with`]), its
    /// `debris_rows_in_air` goes to every block's sink.
    fn row_budget(&self) -> &super::RowBudget;
    /// The states of every lifted vehicle at every sampling moment of `x`
    /// (moment 0 first), from the transcription's own simulation.
    fn trajectories(&self, x: &[f64]) -> Vec<Vec<State<f64>>>;
    /// The blocks at `x`, given its trajectories.
    fn blocks(&self, x: &[f64], trajectories: &[Vec<State<f64>>]) -> Vec<Block<Self::Kind>>;
    /// Evaluates one block on its inputs (six values per state input).
    fn evaluate_block<T: Real>(&self, kind: &Self::Kind, local: &[T], out: &mut BlockOut<T>);
}

/// The scalars of the two passes: seeding and reading derivatives.
trait Seeded: Real {
    fn seed(value: f64, direction: Option<usize>) -> Self;
    fn gradient(&self) -> [f64; LOCAL];
    /// `Σ_ab w h_ab` accumulated into `out` (row-major `LOCAL × LOCAL`).
    fn add_hessian(&self, _weight: f64, _out: &mut [f64]) {}
}

impl Seeded for Dual1 {
    fn seed(value: f64, direction: Option<usize>) -> Self {
        let d = Dual1::from_re(value);
        direction.map_or(d, |i| d.derivative(i))
    }
    fn gradient(&self) -> [f64; LOCAL] {
        let v = self.eps.unwrap_generic(Const::<LOCAL>, U1);
        std::array::from_fn(|i| v[i])
    }
}

impl Seeded for SymDual1 {
    fn seed(value: f64, direction: Option<usize>) -> Self {
        direction.map_or(SymDual1::cst(value), |i| SymDual1::variable(value, i))
    }
    fn gradient(&self) -> [f64; LOCAL] {
        SymDual1::gradient(self)
    }
}

impl Seeded for Dual2 {
    fn seed(value: f64, direction: Option<usize>) -> Self {
        direction.map_or(SymDual2::cst(value), |i| SymDual2::variable(value, i))
    }
    fn gradient(&self) -> [f64; LOCAL] {
        SymDual2::gradient(self)
    }
    fn add_hessian(&self, weight: f64, out: &mut [f64]) {
        if weight != 0.0 {
            self.add_weighted_hessian(weight, out);
        }
    }
}

/// Where the lifted states live: column of `(vehicle, moment)`'s first
/// component, moments from 1.
struct Layout {
    offsets: Vec<usize>,
}

impl Layout {
    fn new(dim: usize, trajectories: &[Vec<State<f64>>]) -> (Self, Vec<f64>) {
        let mut offsets = Vec::new();
        let mut aux = Vec::new();
        for t in trajectories {
            offsets.push(dim + aux.len());
            for s in &t[1..] {
                aux.extend(s.components());
            }
        }
        (Layout { offsets }, aux)
    }
    fn column(&self, vehicle: usize, moment: usize) -> usize {
        self.offsets[vehicle] + 6 * (moment - 1)
    }
}

/// The state of a block input as a [`State`], from six local values.
pub fn local_state<T: Copy>(v: &[T]) -> State<T> {
    State {
        position: [v[0], v[1], v[2]],
        speed: v[3],
        theta: v[4],
        phi: v[5],
    }
}

/// A block's inputs: values, seeded scalars and their columns.
struct Local<T> {
    values: Vec<T>,
    /// Column of every seeded direction.
    columns: Vec<usize>,
}

fn seed_inputs<T: Seeded>(
    inputs: &[Input],
    x: &[f64],
    trajectories: &[Vec<State<f64>>],
    layout: &Layout,
) -> Local<T> {
    let mut values = Vec::with_capacity(LOCAL);
    let mut columns = Vec::with_capacity(LOCAL);
    let mut seeded = |value: f64, column: Option<usize>, values: &mut Vec<T>| {
        let direction = column.map(|c| {
            columns.push(c);
            columns.len() - 1
        });
        assert!(
            columns.len() <= LOCAL,
            "a block has more than {LOCAL} inputs"
        );
        values.push(T::seed(value, direction));
    };
    for input in inputs {
        match *input {
            Input::Decision(j) => seeded(x[j], Some(j), &mut values),
            Input::State { vehicle, moment } => {
                let s = trajectories[vehicle][moment].components();
                for (i, v) in s.into_iter().enumerate() {
                    let column = (moment > 0).then(|| layout.column(vehicle, moment) + i);
                    seeded(v, column, &mut values);
                }
            }
        }
    }
    Local { values, columns }
}

/// Values and gradient columns of one row.
fn push_row<T: Seeded>(
    value: &T,
    columns: &[usize],
    row: usize,
    backoff: f64,
    out: &mut Vec<f64>,
    jacobian: &mut nlp::Triplets,
) {
    let g = value.gradient();
    let mut depends = false;
    for (i, &c) in columns.iter().enumerate() {
        if g[i] != 0.0 {
            jacobian.push(row, c, g[i]);
            depends = true;
        }
    }
    out.push(value.re() + if depends { backoff } else { 0.0 });
}

/// Multipliers to weigh each block's rows by, if they fit this point.
struct Weights<'a> {
    multipliers: Option<&'a nlp::Multipliers>,
}

impl Weights<'_> {
    fn get(&self, pick: impl Fn(&nlp::Multipliers) -> &Vec<f64>, row: usize) -> f64 {
        self.multipliers.map_or(0.0, |m| pick(m)[row])
    }
}

/// Fills the model of `problem` at `x`; see the module docs.
pub fn model<P: Blocks>(
    problem: &P,
    x: &[f64],
    multipliers: Option<&nlp::Multipliers>,
    out: &mut nlp::SparseModel,
) {
    model_at(problem, x, None, multipliers, out);
}

/// [`model`] at given auxiliary values `aux` (the lifted states off the
/// simulation, so the defects need not vanish) instead of the lifting of
/// `x`; `None` is the lifting. The blocks are those of `x`'s lifting. For
/// tests of the derivatives, and for solvers that keep states apart.
pub fn model_at<P: Blocks>(
    problem: &P,
    x: &[f64],
    aux: Option<&[f64]>,
    multipliers: Option<&nlp::Multipliers>,
    out: &mut nlp::SparseModel,
) {
    let mut trajectories = problem.trajectories(x);
    let blocks = problem.blocks(x, &trajectories);
    if let Some(aux) = aux {
        set_states(&mut trajectories, aux);
    }
    let (layout, aux) = Layout::new(x.len(), &trajectories);
    *out = nlp::SparseModel {
        aux,
        ..Default::default()
    };
    let context = Context {
        x,
        trajectories: &trajectories,
        blocks: &blocks,
        layout: &layout,
    };
    match multipliers {
        Some(_) => fill_model::<P, Dual2>(problem, &context, multipliers, out),
        None => fill_model::<P, SymDual1>(problem, &context, None, out),
    }
}

/// What [`fill_model`] evaluates the blocks at.
struct Context<'a, K> {
    x: &'a [f64],
    trajectories: &'a [Vec<State<f64>>],
    blocks: &'a [Block<K>],
    layout: &'a Layout,
}

/// Evaluates every block in the dual numbers `T` and scatters its rows,
/// Jacobians and (with multipliers that fit) Hessian into `out`. Without
/// multipliers there is no Hessian to form: [`SymDual1`] gives the values
/// and Jacobians of [`SymDual2`] to the bit (a test) without the second
/// derivatives, which are most of the cost.
fn fill_model<P: Blocks, T: Seeded>(
    problem: &P,
    context: &Context<'_, P::Kind>,
    multipliers: Option<&nlp::Multipliers>,
    out: &mut nlp::SparseModel,
) {
    let Context {
        x,
        trajectories,
        blocks,
        layout,
    } = *context;
    let evaluated: Vec<(Local<T>, BlockOut<T>)> = blocks
        .iter()
        .map(|block| {
            let local = seed_inputs::<T>(&block.inputs, x, trajectories, layout);
            let mut emitted = BlockOut::new(problem.row_budget().debris_rows_in_air);
            problem.evaluate_block(&block.kind, &local.values, &mut emitted);
            (local, emitted)
        })
        .collect();
    let weights = Weights {
        multipliers: multipliers.filter(|m| fits(&evaluated, m)),
    };
    for (local, emitted) in &evaluated {
        let mut hessian = vec![0.0; LOCAL * LOCAL];
        scatter_block(
            problem,
            local,
            emitted,
            layout,
            trajectories,
            &weights,
            &mut hessian,
            out,
        );
        push_hessian(&local.columns, &hessian, out);
    }
}

/// Overwrites the states of moments 1.. with `aux`, in layout order.
fn set_states(trajectories: &mut [Vec<State<f64>>], aux: &[f64]) {
    let mut values = aux.chunks_exact(6);
    for t in trajectories.iter_mut() {
        for s in &mut t[1..] {
            *s = local_state(values.next().expect("one state per lifted moment"));
        }
    }
}

/// The multipliers were computed for rows of the same counts as these
/// evaluated blocks have.
fn fits<T>(evaluated: &[(Local<T>, BlockOut<T>)], m: &nlp::Multipliers) -> bool {
    let count = |f: fn(&BlockOut<T>) -> usize| evaluated.iter().map(|(_, e)| f(e)).sum::<usize>();
    m.inequalities.len() == count(|e| e.rows.len())
        && m.equalities.len() == count(|e| 6 * e.defects.len())
        && m.terms.len() == count(|e| e.terms.len())
}

/// Writes one block's rows into `out` and accumulates its weighted Hessian.
#[allow(clippy::too_many_arguments)]
fn scatter_block<P: Blocks, T: Seeded>(
    problem: &P,
    local: &Local<T>,
    emitted: &BlockOut<T>,
    layout: &Layout,
    trajectories: &[Vec<State<f64>>],
    weights: &Weights<'_>,
    hessian: &mut [f64],
    out: &mut nlp::SparseModel,
) {
    let backoff = problem.row_budget().backoff;
    for value in &emitted.rows {
        let row = out.inequalities.len();
        value.add_hessian(weights.get(|m| &m.inequalities, row), hessian);
        push_row(
            value,
            &local.columns,
            row,
            backoff,
            &mut out.inequalities,
            &mut out.inequalities_jacobian,
        );
    }
    for (vehicle, moment, state) in &emitted.defects {
        let column = layout.column(*vehicle, *moment);
        let lifted = trajectories[*vehicle][*moment].components();
        for (i, value) in state.components().iter().enumerate() {
            let row = out.equalities.len();
            value.add_hessian(weights.get(|m| &m.equalities, row), hessian);
            push_row(
                value,
                &local.columns,
                row,
                0.0,
                &mut out.equalities,
                &mut out.equalities_jacobian,
            );
            *out.equalities.last_mut().expect("pushed") -= lifted[i];
            out.equalities_jacobian.push(row, column + i, -1.0);
        }
    }
    for value in &emitted.terms {
        let row = out.terms.len();
        value.add_hessian(weights.get(|m| &m.terms, row), hessian);
        push_row(
            value,
            &local.columns,
            row,
            0.0,
            &mut out.terms,
            &mut out.terms_jacobian,
        );
    }
}

/// Keeps a block's Hessian over its seeded inputs, unless it is zero.
fn push_hessian(columns: &[usize], hessian: &[f64], out: &mut nlp::SparseModel) {
    let k = columns.len();
    let values: Vec<f64> = (0..k * k)
        .map(|p| hessian[(p / k) * LOCAL + p % k])
        .collect();
    if values.iter().any(|&v| v != 0.0) {
        out.hessian.push(nlp::HessianBlock {
            variables: columns.to_vec(),
            values,
        });
    }
}

/// Terms and inequality rows of `problem` at `x`, as [`model`] gives them.
pub fn values<P: Blocks>(problem: &P, x: &[f64], out: &mut nlp::RowValues) {
    let trajectories = problem.trajectories(x);
    let blocks = problem.blocks(x, &trajectories);
    let (layout, _) = Layout::new(x.len(), &trajectories);
    let backoff = problem.row_budget().backoff;
    out.terms.clear();
    out.inequalities.clear();
    let mut scratch = nlp::Triplets::default();
    for block in &blocks {
        let local = seed_inputs::<Dual1>(&block.inputs, x, &trajectories, &layout);
        let mut emitted = BlockOut::new(problem.row_budget().debris_rows_in_air);
        problem.evaluate_block(&block.kind, &local.values, &mut emitted);
        for value in &emitted.rows {
            scratch.clear();
            push_row(
                value,
                &local.columns,
                0,
                backoff,
                &mut out.inequalities,
                &mut scratch,
            );
        }
        out.terms.extend(emitted.terms.iter().map(|t| t.re()));
    }
}
