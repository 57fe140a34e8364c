//! The step-adaptation QP (30) on clarabel.
//!
//! ```text
//! minimise   α1‖u_T − Δu_nom‖² + α2(Γ − Γ_nom)² + α3(T_f − T_f,target)² + α4‖b − b_nom‖²
//!            + Σ (α_s·s² + α_l·s)                                                    (30a)
//! subject to u_T = T_f·ṽ_xy + ξ̃_xy(Γ) − b,   ξ̃_xy(Γ) = k + Γ·c                     (30b)
//!            Δu_min ≤ u_T − T_f·ṽ_xy ≤ Δu_max                                         (30c)
//!            Γ_min ≤ Γ ≤ Γ_max                                                         (30d)
//!            T_f,min ≤ T_f ≤ T_f,max                                                   (30e)
//!            b_min − s_lo ≤ b ≤ b_max + s_hi,  s ≥ 0                                   (30f), soft
//!            lo + k_lo·(Γ − Γ_0) ≤ u_T ≤ hi + k_hi·(Γ − Γ_0)   what the swing foot reaches (`limits`)
//!            nᵢ·u_T ≤ dᵢ                                  inside a foothold, with a terrain map
//! ```
//!
//! in the stance frame (u_0 = 0). A pinned variable (Γ in flight, T_f when walking, or a bound
//! range that collapsed) keeps its place in the layout: its coupling columns are zeroed, its value
//! moves to the right-hand side, and its own cost holds it at the pin. So one sparsity pattern
//! serves every phase and mode, and each tick only overwrites the solver's data.

// Dense KKT algebra reads best with row and column indices.
#![allow(clippy::needless_range_loop)]
use super::Weights;
use super::bounds::{MAX_FOOTHOLD_EDGES, Prediction, StepBounds};
use crate::gait::NominalStep;
use crate::qp::dense::cholesky_solve;
use crate::qp::{ActiveSet, Data, Options, QpFailure, WarmQp, csc_from};
use clarabel::solver::SolverStatus;
use nalgebra::Vector2;

pub use crate::qp::SolveMethod;

/// Indices of the QP's variables.
pub mod var {
    /// Next footstep u_T, x [m].
    pub(crate) const UX: usize = 0;
    /// Next footstep u_T, y [m].
    pub(crate) const UY: usize = 1;
    /// Γ = e^{ωTs}.
    pub(crate) const GAMMA: usize = 2;
    /// Flight time T_f [s].
    pub(crate) const TF: usize = 3;
    /// DCM offset b, x [m].
    pub(crate) const BX: usize = 4;
    /// DCM offset b, y [m].
    pub(crate) const BY: usize = 5;
    /// Slack below b_x,min.
    pub(crate) const SBX_LO: usize = 6;
    /// Slack above b_x,max.
    pub(crate) const SBX_HI: usize = 7;
    /// Slack below b_y,min.
    pub(crate) const SBY_LO: usize = 8;
    /// Slack above b_y,max.
    pub(crate) const SBY_HI: usize = 9;
    /// Number of variables.
    pub const N: usize = 10;
}

/// Indices of the QP's constraint rows, equalities first (clarabel's zero cone), then
/// inequalities a·x ≤ b (its non-negative cone).
pub mod row {
    /// (30b) along x.
    pub(crate) const DYN_X: usize = 0;
    /// (30b) along y.
    pub(crate) const DYN_Y: usize = 1;
    /// Number of equality rows.
    pub(crate) const EQUALITIES: usize = 2;
    /// (30c) upper, x.
    pub(crate) const REACH_X_HI: usize = 2;
    /// (30c) lower, x.
    pub(crate) const REACH_X_LO: usize = 3;
    /// (30c) upper, y.
    pub(crate) const REACH_Y_HI: usize = 4;
    /// (30c) lower, y.
    pub(crate) const REACH_Y_LO: usize = 5;
    /// (30d) upper.
    pub(crate) const GAMMA_HI: usize = 6;
    /// (30d) lower.
    pub(crate) const GAMMA_LO: usize = 7;
    /// (30e) upper.
    pub(crate) const TF_HI: usize = 8;
    /// (30e) lower.
    pub(crate) const TF_LO: usize = 9;
    /// (30f) upper, x.
    pub(crate) const BX_HI: usize = 10;
    /// (30f) lower, x.
    pub(crate) const BX_LO: usize = 11;
    /// (30f) upper, y.
    pub(crate) const BY_HI: usize = 12;
    /// (30f) lower, y.
    pub(crate) const BY_LO: usize = 13;
    /// The footstep box's upper x; 0 ≤ 1 when there is none.
    pub(crate) const FOOT_X_HI: usize = 14;
    /// The footstep box's lower x.
    pub(crate) const FOOT_X_LO: usize = 15;
    /// The footstep box's upper y.
    pub(crate) const FOOT_Y_HI: usize = 16;
    /// The footstep box's lower y.
    pub(crate) const FOOT_Y_LO: usize = 17;
    /// First of the foothold's edges; 0 ≤ 1 for an edge not in force.
    pub(crate) const FOOTHOLD: usize = 18;
    /// First of the four rows s ≥ 0.
    pub(crate) const SLACKS: usize = FOOTHOLD + super::super::bounds::MAX_FOOTHOLD_EDGES;
    /// Number of rows.
    pub const M: usize = SLACKS + 4;
}

use row::M;
use var::N;

/// Every structurally non-zero entry of A, as (row, column): the rows below, then each
/// foothold edge on u_T.
const PATTERN: [(usize, usize); 40 + 2 * MAX_FOOTHOLD_EDGES] = {
    use row::*;
    use var::*;
    let base = [
        (DYN_X, UX),
        (DYN_X, GAMMA),
        (DYN_X, TF),
        (DYN_X, BX),
        (DYN_Y, UY),
        (DYN_Y, GAMMA),
        (DYN_Y, TF),
        (DYN_Y, BY),
        (REACH_X_HI, UX),
        (REACH_X_HI, TF),
        (REACH_X_LO, UX),
        (REACH_X_LO, TF),
        (REACH_Y_HI, UY),
        (REACH_Y_HI, TF),
        (REACH_Y_LO, UY),
        (REACH_Y_LO, TF),
        (GAMMA_HI, GAMMA),
        (GAMMA_LO, GAMMA),
        (TF_HI, TF),
        (TF_LO, TF),
        (BX_HI, BX),
        (BX_HI, SBX_HI),
        (BX_LO, BX),
        (BX_LO, SBX_LO),
        (BY_HI, BY),
        (BY_HI, SBY_HI),
        (BY_LO, BY),
        (BY_LO, SBY_LO),
        (FOOT_X_HI, UX),
        (FOOT_X_HI, GAMMA),
        (FOOT_X_LO, UX),
        (FOOT_X_LO, GAMMA),
        (FOOT_Y_HI, UY),
        (FOOT_Y_HI, GAMMA),
        (FOOT_Y_LO, UY),
        (FOOT_Y_LO, GAMMA),
        (SLACKS, SBX_LO),
        (SLACKS + 1, SBX_HI),
        (SLACKS + 2, SBY_LO),
        (SLACKS + 3, SBY_HI),
    ];
    let mut out = [(0, 0); 40 + 2 * MAX_FOOTHOLD_EDGES];
    let mut i = 0;
    while i < base.len() {
        out[i] = base[i];
        i += 1;
    }
    let mut k = 0;
    while k < MAX_FOOTHOLD_EDGES {
        out[base.len() + 2 * k] = (FOOTHOLD + k, UX);
        out[base.len() + 2 * k + 1] = (FOOTHOLD + k, UY);
        k += 1;
    }
    out
};

/// Half-width of the loose box that keeps a pinned variable's rows inactive.
const PIN_BOX: f64 = 1.0;

/// Why a QP gave no usable answer.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum QpError {
    /// Some input of the QP was NaN or infinite.
    #[error("the step QP got a non-finite {0}")]
    NonFiniteInput(&'static str),
    /// clarabel refused the problem data.
    #[error("clarabel refused the step QP: {0}")]
    Setup(String),
    /// clarabel stopped without a solution (infeasible, iteration limit, numerical trouble).
    #[error("the step QP was not solved: clarabel status {0:?}")]
    NotSolved(SolverStatus),
    /// clarabel reported a solution that breaks a hard bound.
    #[error("the step QP's solution breaks {0}")]
    BadSolution(&'static str),
}

impl From<QpFailure> for QpError {
    fn from(failure: QpFailure) -> Self {
        match failure {
            QpFailure::Setup(e) => Self::Setup(e),
            QpFailure::NotSolved(status) => Self::NotSolved(status),
        }
    }
}

/// The QP's answer, in the stance frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct QpSolution {
    /// Next footstep relative to the stance foot, u_T − u_0 [m].
    pub step: Vector2<f64>,
    /// Γ = e^{ωTs} (exactly the pin when pinned).
    pub gamma: f64,
    /// Flight time T_f [s] (exactly the pin when pinned).
    pub flight_time: f64,
    /// DCM offset b at the end of the step [m].
    pub dcm_offset: Vector2<f64>,
    /// Slacks of the soft bounds on b: [x below, x above, y below, y above] [m].
    pub slack: [f64; 4],
    /// Interior-point iterations (0 when the last tick's active set solved it).
    pub iterations: u32,
    /// False when clarabel only reached its reduced accuracy.
    pub full_accuracy: bool,
    /// How this answer was found.
    pub method: SolveMethod,
    /// The cost (30a) at the answer, up to a constant the same for every problem of one tick.
    pub cost: f64,
}

/// Residuals of the KKT conditions of the last solve, against the data this module assembled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KktResiduals {
    /// ‖Px + q + Aᵀz‖∞.
    pub stationarity: f64,
    /// Largest violation of Ax + s = b, s ∈ K.
    pub primal: f64,
    /// Largest violation of z ∈ K* (negative multipliers of inequalities).
    pub dual: f64,
    /// max |s_i·z_i|/(1 + |z_i|) over the inequality rows: how far an active row (z_i > 0) is
    /// from its bound, in the row's units.
    pub complementarity: f64,
}

/// A reusable step QP: one warm-active-set solver ([`crate::qp`]), built once, whose data is
/// overwritten every tick. P is diagonal, so the active set's KKT system is solved through the
/// active rows' Schur complement, a Cholesky of at most M×M (28×28).
pub struct StepQp {
    qp: WarmQp,
    data: QpData,
}

/// The problem as assembled here, ½xᵀPx + qᵀx s.t. Ax + s = b, s ∈ {0}² × ℝ₊²⁶.
struct QpData {
    /// Dense mirror of A, the source of the solver's non-zeros and of the KKT check.
    a: [[f64; N]; M],
    b: Vec<f64>,
    p_diag: Vec<f64>,
    q: Vec<f64>,
    /// Column-major order of PATTERN: entries of `a` that make the CSC non-zeros.
    order: Vec<(usize, usize)>,
    nz: Vec<f64>,
    /// Cost-weight bookkeeping: weights and the Γ scale they were last set with.
    weights: Weights,
    gamma_scale: f64,
}

impl StepQp {
    /// Builds the solver around a first problem.
    pub fn new(
        weights: &Weights,
        nominal: &NominalStep,
        prediction: &Prediction,
        bounds: &StepBounds,
    ) -> Result<Self, QpError> {
        let mut order: Vec<(usize, usize)> = PATTERN.to_vec();
        order.sort_by_key(|&(r, c)| (c, r));
        let mut data = QpData {
            a: [[0.0; N]; M],
            b: vec![0.0; M],
            p_diag: vec![0.0; N],
            q: vec![0.0; N],
            nz: vec![0.0; order.len()],
            order,
            weights: *weights,
            gamma_scale: 1.0,
        };
        data.set_weights(weights, nominal);
        data.fill(nominal, prediction, bounds)?;
        let a = csc_from(&data.order, &data.nz, M, N);
        let diag: Vec<(usize, usize)> = (0..N).map(|i| (i, i)).collect();
        let p = csc_from(&diag, &data.p_diag, N, N);
        // The active-set polish refines the answer exactly; clarabel's own iterative
        // refinement doubled the solve time for nothing.
        let options = Options {
            max_iter: 100,
            iterative_refinement: false,
        };
        let qp = WarmQp::new(&p, &data.q, &a, &data.b, row::EQUALITIES, options)
            .map_err(QpError::from)?;
        Ok(Self { qp, data })
    }

    /// Turns the warm active-set start on (the default) or off, so every tick calls clarabel.
    pub fn set_warm_start(&mut self, on: bool) {
        self.qp.set_warm_start(on);
    }

    /// Sets the cost weights (30a); they apply from the next solve.
    pub(crate) fn set_weights(&mut self, weights: &Weights, nominal: &NominalStep) {
        self.data.set_weights(weights, nominal);
    }

    /// Solves one tick's problem.
    pub fn solve(
        &mut self,
        nominal: &NominalStep,
        prediction: &Prediction,
        bounds: &StepBounds,
    ) -> Result<QpSolution, QpError> {
        self.data.fill(nominal, prediction, bounds)?;
        let solved = self.qp.solve(&mut self.data)?;
        let answer = self.answer(prediction, bounds, solved);
        if answer.is_err() {
            // An answer that breaks a hard bound does not start the next tick.
            self.qp.forget();
        }
        answer
    }

    /// Checks the hard bounds on the last solution and reports it.
    fn answer(
        &self,
        prediction: &Prediction,
        bounds: &StepBounds,
        solved: crate::qp::Solved,
    ) -> Result<QpSolution, QpError> {
        let x = self.qp.x();
        use var::*;
        let tol = 1e-6;
        let gamma = if bounds.gamma.is_pinned() {
            bounds.gamma.lo
        } else {
            x[GAMMA]
        };
        let flight_time = if bounds.flight_time.is_pinned() {
            bounds.flight_time.lo
        } else {
            x[TF]
        };
        if !bounds.gamma.contains(gamma, tol * gamma) {
            return Err(QpError::BadSolution("the Γ bounds (30d)"));
        }
        if !bounds.flight_time.contains(flight_time, tol) {
            return Err(QpError::BadSolution("the flight-time bounds (30e)"));
        }
        let step = Vector2::new(x[UX], x[UY]);
        let v = prediction.takeoff_velocity.xy();
        let reach = step - flight_time * v;
        if !bounds.step_x.contains(reach.x, tol) || !bounds.step_y.contains(reach.y, tol) {
            return Err(QpError::BadSolution("the reach bounds (30c)"));
        }
        if let Some([fx, fy]) = bounds.footstep.map(|f| f.at_gamma(gamma))
            && !(fx.contains(step.x, tol) && fy.contains(step.y, tol))
        {
            return Err(QpError::BadSolution("the swing foot's footstep bounds"));
        }
        if bounds.foothold.is_some_and(|f| f.excess(&step) > tol) {
            return Err(QpError::BadSolution("the foothold"));
        }
        let cost = (0..N)
            .map(|j| 0.5 * self.data.p_diag[j] * x[j] * x[j] + self.data.q[j] * x[j])
            .sum();
        Ok(QpSolution {
            step,
            gamma,
            flight_time,
            // (30b) with the pinned values exact: the offset the step actually produces.
            dcm_offset: prediction.dcm_const + gamma * prediction.dcm_per_gamma + flight_time * v
                - step,
            slack: [x[SBX_LO], x[SBX_HI], x[SBY_LO], x[SBY_HI]],
            iterations: solved.iterations,
            full_accuracy: solved.full_accuracy,
            method: solved.method,
            cost,
        })
    }

    /// KKT residuals of the last solve against the problem assembled here.
    pub fn kkt_residuals(&self) -> KktResiduals {
        let (x, z) = (self.qp.x(), self.qp.z());
        let mut stationarity: f64 = 0.0;
        for j in 0..N {
            let atz: f64 = (0..M).map(|i| self.data.a[i][j] * z[i]).sum();
            stationarity =
                stationarity.max((self.data.p_diag[j] * x[j] + self.data.q[j] + atz).abs());
        }
        let (mut primal, mut dual, mut complementarity): (f64, f64, f64) = (0.0, 0.0, 0.0);
        for i in 0..M {
            let slack = self.data.b[i] - (0..N).map(|j| self.data.a[i][j] * x[j]).sum::<f64>();
            if i < row::EQUALITIES {
                primal = primal.max(slack.abs());
            } else {
                primal = primal.max(-slack);
                dual = dual.max(-z[i]);
                complementarity = complementarity.max((slack * z[i]).abs() / (1.0 + z[i].abs()));
            }
        }
        KktResiduals {
            stationarity,
            primal,
            dual,
            complementarity,
        }
    }
}

impl ActiveSet for QpData {
    fn data(&self) -> Data<'_> {
        Data {
            p: &self.p_diag,
            q: &self.q,
            a: &self.nz,
            b: &self.b,
        }
    }

    fn solve_active_set(&mut self, active: &[bool], out_x: &mut [f64], out_z: &mut [f64]) -> bool {
        // P is diagonal and positive (the weights are validated positive), so the system
        // reduces to the active rows' Schur complement: x = P⁻¹(−q − A_Eᵀz_E), and
        // (A_E P⁻¹ A_Eᵀ) z_E = A_E·(−P⁻¹q) − b_E, solved by Cholesky.
        if self.p_diag.iter().any(|&p| p <= 0.0 || !p.is_finite()) {
            return false;
        }
        let mut rows = [0usize; M];
        let mut m = 0;
        for (i, &on) in active.iter().enumerate() {
            if on {
                rows[m] = i;
                m += 1;
            }
        }
        let rows = &rows[..m];
        let mut free = [0.0; N];
        for j in 0..N {
            free[j] = -self.q[j] / self.p_diag[j];
        }
        let mut schur = [[0.0; M]; M];
        let mut z = [0.0; M];
        for (e, &r) in rows.iter().enumerate() {
            for (f, &c) in rows.iter().enumerate().take(e + 1) {
                let v: f64 = (0..N)
                    .map(|j| self.a[r][j] * self.a[c][j] / self.p_diag[j])
                    .sum();
                schur[e][f] = v;
            }
            z[e] = (0..N).map(|j| self.a[r][j] * free[j]).sum::<f64>() - self.b[r];
        }
        if !cholesky_solve(&mut schur, &mut z, m) {
            return false;
        }
        let mut x = free;
        for (e, &r) in rows.iter().enumerate() {
            for j in 0..N {
                x[j] -= self.a[r][j] * z[e] / self.p_diag[j];
            }
        }
        if !x.iter().chain(&z[..m]).all(|v| v.is_finite()) {
            return false;
        }
        let mut duals = [0.0; M];
        for (e, &r) in rows.iter().enumerate() {
            duals[r] = z[e];
        }
        let tol = 1e-9;
        for i in row::EQUALITIES..M {
            let slack = self.b[i] - (0..N).map(|j| self.a[i][j] * x[j]).sum::<f64>();
            if slack < -tol * (1.0 + self.b[i].abs()) || duals[i] < -tol {
                return false;
            }
        }
        out_x.copy_from_slice(&x);
        out_z.copy_from_slice(&duals);
        true
    }
}

impl QpData {
    /// Sets the cost weights for the mode of `nominal`; the stance-time weight is scaled to Γ
    /// with dΓ/dTs = ωΓ_nom.
    pub(crate) fn set_weights(&mut self, weights: &Weights, nominal: &NominalStep) {
        self.weights = *weights;
        self.gamma_scale = nominal.omega * nominal.gamma;
        use var::*;
        let w = weights;
        let mut p = [0.0; N];
        p[UX] = 2.0 * w.step;
        p[UY] = 2.0 * w.step;
        let stance_time = if nominal.mode.is_ballistic() {
            w.stance_time_flight
        } else {
            w.stance_time
        };
        p[GAMMA] = 2.0 * stance_time / (self.gamma_scale * self.gamma_scale);
        p[TF] = 2.0 * w.flight_time;
        p[BX] = 2.0 * w.dcm_offset;
        p[BY] = 2.0 * w.dcm_offset;
        for s in [SBX_LO, SBX_HI, SBY_LO, SBY_HI] {
            p[s] = 2.0 * w.slack;
        }
        self.p_diag.copy_from_slice(&p);
    }

    /// Writes one problem into the dense mirror and the non-zero list.
    fn fill(
        &mut self,
        nominal: &NominalStep,
        pr: &Prediction,
        bounds: &StepBounds,
    ) -> Result<(), QpError> {
        check_inputs(pr, bounds)?;
        self.fill_constraints(pr, bounds);
        self.fill_cost(nominal, pr, bounds);
        for (k, &(r, c)) in self.order.iter().enumerate() {
            self.nz[k] = self.a[r][c];
        }
        Ok(())
    }

    /// The rows of A and b: the DCM dynamics (30b), reach (26), Γ and T_f boxes, the soft DCM
    /// offset bounds (30f) and their slacks.
    fn fill_constraints(&mut self, pr: &Prediction, bounds: &StepBounds) {
        use row::*;
        use var::*;
        let b_ = bounds;
        let a = &mut self.a;
        let b = &mut self.b;
        *a = [[0.0; N]; M];
        let v = pr.takeoff_velocity.xy();
        let c = pr.dcm_per_gamma;
        let (gamma_pin, tf_pin) = (b_.gamma.is_pinned(), b_.flight_time.is_pinned());
        // Pinned variables drop out of the coupling rows; their values move to the right.
        let (cg, gamma_fixed) = if gamma_pin {
            (Vector2::zeros(), b_.gamma.lo)
        } else {
            (c, 0.0)
        };
        let (vt, tf_fixed) = if tf_pin {
            (Vector2::zeros(), b_.flight_time.lo)
        } else {
            (v, 0.0)
        };
        let fixed = pr.dcm_const + gamma_fixed * c + tf_fixed * v;

        for (axis, (dyn_row, u, bcol)) in [(DYN_X, UX, BX), (DYN_Y, UY, BY)].into_iter().enumerate()
        {
            a[dyn_row][u] = 1.0;
            a[dyn_row][GAMMA] = -cg[axis];
            a[dyn_row][TF] = -vt[axis];
            a[dyn_row][bcol] = 1.0;
            b[dyn_row] = fixed[axis];
        }
        for (axis, (hi, lo, u, reach)) in [
            (REACH_X_HI, REACH_X_LO, UX, b_.step_x),
            (REACH_Y_HI, REACH_Y_LO, UY, b_.step_y),
        ]
        .into_iter()
        .enumerate()
        {
            a[hi][u] = 1.0;
            a[hi][TF] = -vt[axis];
            b[hi] = reach.hi + tf_fixed * v[axis];
            a[lo][u] = -1.0;
            a[lo][TF] = vt[axis];
            b[lo] = -reach.lo - tf_fixed * v[axis];
        }
        let boxed = |i: &super::bounds::Interval| {
            if i.is_pinned() {
                (i.lo - PIN_BOX, i.lo + PIN_BOX)
            } else {
                (i.lo, i.hi)
            }
        };
        for (hi, lo, col, interval) in [
            (GAMMA_HI, GAMMA_LO, GAMMA, &b_.gamma),
            (TF_HI, TF_LO, TF, &b_.flight_time),
        ] {
            let (l, h) = boxed(interval);
            a[hi][col] = 1.0;
            b[hi] = h;
            a[lo][col] = -1.0;
            b[lo] = -l;
        }
        for (hi, lo, col, s_hi, s_lo, interval) in [
            (BX_HI, BX_LO, BX, SBX_HI, SBX_LO, &b_.dcm_offset_x),
            (BY_HI, BY_LO, BY, SBY_HI, SBY_LO, &b_.dcm_offset_y),
        ] {
            a[hi][col] = 1.0;
            a[hi][s_hi] = -1.0;
            b[hi] = interval.hi;
            a[lo][col] = -1.0;
            a[lo][s_lo] = -1.0;
            b[lo] = -interval.lo;
        }
        for (k, s) in [SBX_LO, SBX_HI, SBY_LO, SBY_HI].into_iter().enumerate() {
            a[SLACKS + k][s] = -1.0;
            b[SLACKS + k] = 0.0;
        }
        for (axis, (hi, lo, u)) in [(FOOT_X_HI, FOOT_X_LO, UX), (FOOT_Y_HI, FOOT_Y_LO, UY)]
            .into_iter()
            .enumerate()
        {
            if let Some(f) = b_.footstep {
                // u ≤ hi + k_hi(Γ − Γ_0), −u ≤ −lo − k_lo(Γ − Γ_0); a pinned Γ moves right.
                let [k_lo, k_hi] = f.per_gamma[axis];
                let at = f.at[axis];
                let shift = if gamma_pin {
                    gamma_fixed - f.gamma
                } else {
                    -f.gamma
                };
                let (k_lo, k_hi) = if gamma_pin { (0.0, 0.0) } else { (k_lo, k_hi) };
                a[hi][u] = 1.0;
                a[hi][GAMMA] = -k_hi;
                b[hi] = at.hi + f.per_gamma[axis][1] * shift;
                a[lo][u] = -1.0;
                a[lo][GAMMA] = k_lo;
                b[lo] = -at.lo - f.per_gamma[axis][0] * shift;
            } else {
                b[hi] = 1.0;
                b[lo] = 1.0;
            }
        }
        for k in 0..MAX_FOOTHOLD_EDGES {
            match b_.foothold.filter(|f| k < f.count) {
                Some(f) => {
                    let [nx, ny, d] = f.rows[k];
                    a[FOOTHOLD + k][UX] = nx;
                    a[FOOTHOLD + k][UY] = ny;
                    b[FOOTHOLD + k] = d;
                }
                None => b[FOOTHOLD + k] = 1.0,
            }
        }
    }

    /// The cost's linear term: ½xᵀPx + qᵀx with P = diag(2α), q = −2α·target.
    fn fill_cost(&mut self, nominal: &NominalStep, pr: &Prediction, bounds: &StepBounds) {
        use var::*;
        let b_ = bounds;
        let (gamma_pin, tf_pin) = (b_.gamma.is_pinned(), b_.flight_time.is_pinned());
        let gamma_target = if gamma_pin {
            b_.gamma.lo
        } else {
            nominal.gamma
        };
        let tf_target = if tf_pin {
            b_.flight_time.lo
        } else {
            pr.flight_time_target
        };
        let targets = [
            (UX, nominal.step.x),
            (UY, nominal.step.y),
            (GAMMA, gamma_target),
            (TF, tf_target),
            (BX, nominal.dcm_offset.x),
            (BY, nominal.dcm_offset.y),
        ];
        for (i, t) in targets {
            self.q[i] = -self.p_diag[i] * t;
        }
        for s in [SBX_LO, SBX_HI, SBY_LO, SBY_HI] {
            self.q[s] = self.weights.slack_linear;
        }
    }
}

/// Refuses a prediction or bounds with non-finite values before they reach the solver.
fn check_inputs(pr: &Prediction, bounds: &StepBounds) -> Result<(), QpError> {
    let finite = |xs: &[f64]| xs.iter().all(|v| v.is_finite());
    if !finite(&[
        pr.dcm_const.x,
        pr.dcm_const.y,
        pr.dcm_per_gamma.x,
        pr.dcm_per_gamma.y,
    ]) || !finite(pr.takeoff_velocity.as_slice())
        || !finite(&[pr.flight_time_target])
    {
        return Err(QpError::NonFiniteInput("prediction"));
    }
    let b_ = bounds;
    let all_bounds = [
        b_.gamma,
        b_.flight_time,
        b_.step_x,
        b_.step_y,
        b_.dcm_offset_x,
        b_.dcm_offset_y,
    ];
    let footstep = b_.footstep.iter().flat_map(|f| f.at);
    let slopes = b_
        .footstep
        .iter()
        .flat_map(|f| f.per_gamma.into_iter().flatten());
    if !all_bounds
        .iter()
        .copied()
        .chain(footstep)
        .all(|i| i.lo.is_finite() && i.hi.is_finite())
        || !slopes
            .chain(b_.footstep.map(|f| f.gamma))
            .all(f64::is_finite)
        || !b_
            .foothold
            .iter()
            .flat_map(|f| f.rows[..f.count].iter().flatten())
            .all(|v| v.is_finite())
    {
        return Err(QpError::NonFiniteInput("bound"));
    }
    Ok(())
}
