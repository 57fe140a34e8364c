//! The warm-active-set QP on clarabel that both of gaitlab's QPs run on: the step adaptation
//! (30) and the whole-body inverse dynamics.
//!
//! ```text
//! minimise ½xᵀPx + qᵀx   subject to   Ax + s = b,   s ∈ {0}ᵉ × ℝ₊ᵐ⁻ᵉ        (P ≻ 0)
//! ```
//!
//! Consecutive control ticks differ little, so the active set of the last answer usually stays
//! optimal. Each tick first solves the KKT system of that set, the active rows E as equalities
//! and the others dropped,
//!
//! ```text
//! [P  A_Eᵀ] [x  ]   [−q ]
//! [A_E  0 ] [z_E] = [b_E]
//! ```
//!
//! and keeps the result when it is primal and dual feasible: it then meets every KKT condition
//! and, P being positive definite, is the unique optimum. Otherwise clarabel's interior point
//! solves the tick; the rows whose multiplier exceeds their slack (an interior point stops a
//! little inside its bounds) are the active ones, and solving that set the same way polishes
//! the answer to rounding (as OSQP does) and starts the next tick. How the KKT system is solved
//! depends on the problem's structure, so the problem provides it ([`ActiveSet`]), with the
//! kernels of [`dense`].

pub mod dense;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};

/// A problem as the solver sees it: its data in clarabel's order, and its own KKT solve on its
/// dense mirror of that data.
pub(crate) trait ActiveSet {
    /// This tick's data.
    fn data(&self) -> Data<'_>;

    /// Solves the problem with the rows in `active` as equalities and the others dropped. Only
    /// when the result is primal and dual feasible does it write the primal `x` and the duals
    /// `z` (zero off the active set) and return true; otherwise it leaves both as they were.
    fn solve_active_set(&mut self, active: &[bool], x: &mut [f64], z: &mut [f64]) -> bool;
}

/// How a tick's QP was solved. Both give the optimum: a warm answer meets every KKT condition
/// of the strictly convex QP, which identifies the unique minimiser.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SolveMethod {
    /// The last tick's active set, solved as equalities, was primal and dual feasible.
    WarmActiveSet,
    /// clarabel's interior point, then the active-set polish.
    InteriorPoint,
}

/// clarabel's settings that differ between the QPs.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Options {
    /// Largest number of interior-point iterations.
    pub max_iter: u32,
    /// clarabel's iterative refinement of each linear solve.
    pub iterative_refinement: bool,
}

/// This tick's data in clarabel's order: the non-zeros of P's upper triangle and of A, in the
/// column-major patterns the solver was built with, and q, b (vectors: clarabel's updates take
/// sized data).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Data<'a> {
    /// Non-zeros of P's upper triangle.
    pub p: &'a Vec<f64>,
    /// The linear cost.
    pub q: &'a Vec<f64>,
    /// Non-zeros of A.
    pub a: &'a Vec<f64>,
    /// The right-hand side.
    pub b: &'a Vec<f64>,
}

/// How a solve went.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Solved {
    /// Which way the answer was found.
    pub method: SolveMethod,
    /// Interior-point iterations (0 for a warm answer).
    pub iterations: u32,
    /// False when clarabel only reached its reduced accuracy.
    pub full_accuracy: bool,
}

/// Why a solve gave no answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub(crate) enum QpFailure {
    /// clarabel refused the problem data.
    #[error("{0}")]
    Setup(String),
    /// clarabel stopped without a solution (infeasible, iteration limit, numerical trouble).
    #[error("clarabel status {0:?}")]
    NotSolved(SolverStatus),
}

/// One clarabel solver, built once around a fixed sparsity pattern, and the active set of the
/// last exact answer.
pub(crate) struct WarmQp {
    solver: DefaultSolver<f64>,
    equalities: usize,
    /// Rows active at the last exact answer, valid while `has_active`.
    active: Vec<bool>,
    has_active: bool,
    warm_start: bool,
    /// Primal and dual solution of the last answer.
    x: Vec<f64>,
    z: Vec<f64>,
}

impl WarmQp {
    /// Builds the solver around a first problem whose first `equalities` rows are equalities.
    pub fn new(
        p: &CscMatrix<f64>,
        q: &[f64],
        a: &CscMatrix<f64>,
        b: &[f64],
        equalities: usize,
        options: Options,
    ) -> Result<Self, QpFailure> {
        let (m, n) = (a.m, a.n);
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .max_iter(options.max_iter)
            .iterative_refinement_enable(options.iterative_refinement)
            .build()
            .map_err(|e| QpFailure::Setup(e.to_string()))?;
        let cones = [
            SupportedConeT::ZeroConeT(equalities),
            SupportedConeT::NonnegativeConeT(m - equalities),
        ];
        let solver = DefaultSolver::new(p, q, a, b, &cones, settings)
            .map_err(|e| QpFailure::Setup(e.to_string()))?;
        Ok(Self {
            solver,
            equalities,
            active: vec![false; m],
            has_active: false,
            warm_start: true,
            x: vec![0.0; n],
            z: vec![0.0; m],
        })
    }

    /// Turns the warm active-set start on (the default) or off, so every tick calls clarabel.
    pub fn set_warm_start(&mut self, on: bool) {
        self.warm_start = on;
        self.has_active = false;
    }

    /// Drops the active set, so the next tick starts with clarabel (after an answer its caller
    /// refused).
    pub(crate) fn forget(&mut self) {
        self.has_active = false;
    }

    /// Solves one tick of `problem`: the last active set if it still holds, else clarabel.
    pub fn solve(&mut self, problem: &mut impl ActiveSet) -> Result<Solved, QpFailure> {
        if self.warm_start
            && self.has_active
            && problem.solve_active_set(&self.active, &mut self.x, &mut self.z)
        {
            return Ok(Solved {
                method: SolveMethod::WarmActiveSet,
                iterations: 0,
                full_accuracy: true,
            });
        }
        self.has_active = false;
        let setup = |e: clarabel::solver::DataUpdateError| QpFailure::Setup(e.to_string());
        let data = problem.data();
        self.solver.update_P(data.p).map_err(setup)?;
        self.solver.update_q(data.q).map_err(setup)?;
        self.solver.update_A(data.a).map_err(setup)?;
        self.solver.update_b(data.b).map_err(setup)?;
        self.solver.solve();
        let sol = &self.solver.solution;
        let full_accuracy = match sol.status {
            SolverStatus::Solved => true,
            SolverStatus::AlmostSolved => false,
            status => return Err(QpFailure::NotSolved(status)),
        };
        if !sol.x.iter().chain(&sol.z).all(|v| v.is_finite()) {
            return Err(QpFailure::NotSolved(sol.status));
        }
        self.x.copy_from_slice(&sol.x);
        self.z.copy_from_slice(&sol.z);
        for (i, active) in self.active.iter_mut().enumerate() {
            *active = i < self.equalities || sol.z[i] > sol.s[i];
        }
        let iterations = sol.iterations;
        self.has_active = problem.solve_active_set(&self.active, &mut self.x, &mut self.z);
        Ok(Solved {
            method: SolveMethod::InteriorPoint,
            iterations,
            full_accuracy,
        })
    }

    /// The primal solution of the last answer.
    pub fn x(&self) -> &[f64] {
        &self.x
    }

    /// The dual solution of the last answer (zero off the active set after a polish).
    pub fn z(&self) -> &[f64] {
        &self.z
    }
}

/// A CSC matrix with the non-zeros `values` at `order`, which is sorted by column, then row.
pub(crate) fn csc_from(
    order: &[(usize, usize)],
    values: &[f64],
    rows: usize,
    cols: usize,
) -> CscMatrix<f64> {
    let mut colptr = vec![0usize; cols + 1];
    for &(_, c) in order {
        colptr[c + 1] += 1;
    }
    for c in 0..cols {
        colptr[c + 1] += colptr[c];
    }
    let rowval = order.iter().map(|&(r, _)| r).collect();
    CscMatrix::new(rows, cols, colptr, rowval, values.to_vec())
}
