//! The task-space inverse-dynamics QP on clarabel: joint torques that realise the virtual
//! constraint on the real multibody, within the torque limits.
//!
//! ```text
//! x = [ν̇, f]      ν̇: generalized accelerations (base v̇_B, ω̇_B, q̈), f: stance-foot force
//! minimise   Σ_t w_t‖A_t·x − b_t‖² + ε‖x‖²
//! subject to M_b·ν̇ − J_bᵀ·f = −h_b                     floating-base rows of M·ν̇ + h = Sᵀτ + Jᵀf
//!            J·ν̇ = −J̇ν − k_v·Jν        (stance)       the contact point does not accelerate
//!            f = 0                       (flight)
//!            |f_x|, |f_y| ≤ μ·f_z,   f_min ≤ f_z ≤ f_max  friction pyramid
//!            −τ_max ≤ M_j·ν̇ + h_j − J_jᵀ·f ≤ τ_max       joint torques, τ = the joint rows
//!            q_lo ≤ q + q̇·T + ½q̈·T² ≤ q_hi              joint limits over the horizon T
//! ```
//!
//! The tasks (their rows A_t, b_t) are the caller's: [`TaskCost`]. The layout of the variables
//! and rows is [`InverseDynamicsLayout`]; one sparsity pattern serves stance and flight, so each tick only
//! overwrites clarabel's data.

use crate::qp::dense::lu_solve_in_place;
use crate::qp::{ActiveSet, Data, Options, QpFailure, Solved, WarmQp, csc_from};
use crate::robot::{BASE_DOFS, JointVector};
use clarabel::solver::SolverStatus;
use nalgebra::{DMatrix, DVector, Vector3};

pub use crate::qp::SolveMethod;

/// Where each variable and row of the QP lives, for a robot with `joints` degrees of freedom.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct InverseDynamicsLayout {
    /// Joint degrees of freedom.
    pub joints: usize,
    /// The relaxed problem that stands in when the exact one is infeasible: the contact rows
    /// carry a slack s (J·ν̇ − s = −J̇ν − k_v·Jν) weighted by [`CONTACT_SLACK_WEIGHT`], and the
    /// joint limits are dropped. The exact problem is infeasible when the torque limits and
    /// the friction cone cannot hold the contact, or cannot stop a joint before its limit;
    /// with both given way, any torques within the limits and any force in the cone have
    /// accelerations, so the relaxed problem always has an answer.
    pub relaxed: bool,
}

/// Weight of the contact slack in the relaxed problem [s⁴/m²]: 1 m/s² of contact-point
/// acceleration costs as much as 100 N of force error.
pub(crate) const CONTACT_SLACK_WEIGHT: f64 = 1e4;

impl InverseDynamicsLayout {
    /// Generalized accelerations: 6 + joints.
    pub fn velocities(&self) -> usize {
        BASE_DOFS + self.joints
    }
    /// Column of f_x (f_y, f_z follow).
    pub fn force(&self) -> usize {
        self.velocities()
    }
    /// Column of the first contact slack, in the relaxed layout.
    pub fn slack(&self) -> usize {
        self.velocities() + 3
    }
    /// Number of variables.
    pub(crate) fn variables(&self) -> usize {
        self.velocities() + if self.relaxed { 6 } else { 3 }
    }
    /// First of the six floating-base rows.
    pub(crate) const BASE: usize = 0;
    /// First of the three contact rows (f = 0 in flight).
    pub(crate) const CONTACT: usize = 6;
    /// Number of equality rows.
    pub(crate) const EQUALITIES: usize = 9;
    /// First of the four friction rows: f_x ≤ μf_z, −f_x ≤ μf_z, f_y ≤ μf_z, −f_y ≤ μf_z.
    pub(crate) const FRICTION: usize = 9;
    /// −f_z ≤ −f_min.
    pub(crate) const NORMAL_MIN: usize = 13;
    /// f_z ≤ f_max.
    pub(crate) const NORMAL_MAX: usize = 14;
    /// First of the rows τ_k ≤ τ_max.
    pub(crate) fn torque_hi(&self) -> usize {
        15
    }
    /// First of the rows −τ_k ≤ τ_max.
    pub(crate) fn torque_lo(&self) -> usize {
        15 + self.joints
    }
    /// First of the rows q̈_k ≤ upper joint-limit bound.
    pub(crate) fn limit_hi(&self) -> usize {
        15 + 2 * self.joints
    }
    /// First of the rows −q̈_k ≤ −lower joint-limit bound.
    pub(crate) fn limit_lo(&self) -> usize {
        15 + 3 * self.joints
    }
    /// Number of rows.
    pub fn rows(&self) -> usize {
        15 + 4 * self.joints
    }

    /// Every structurally non-zero entry of the constraint matrix, as (row, column).
    fn pattern(&self) -> Vec<(usize, usize)> {
        let n = self.variables();
        let f = self.force();
        let mut p = Vec::new();
        for r in 0..Self::EQUALITIES {
            p.extend((0..n).map(|c| (r, c)));
        }
        for (k, axis) in [0, 0, 1, 1].into_iter().enumerate() {
            p.push((Self::FRICTION + k, f + axis));
            p.push((Self::FRICTION + k, f + 2));
        }
        p.push((Self::NORMAL_MIN, f + 2));
        p.push((Self::NORMAL_MAX, f + 2));
        for k in 0..self.joints {
            p.extend((0..n).map(|c| (self.torque_hi() + k, c)));
            p.extend((0..n).map(|c| (self.torque_lo() + k, c)));
            p.push((self.limit_hi() + k, BASE_DOFS + k));
            p.push((self.limit_lo() + k, BASE_DOFS + k));
        }
        p
    }
}

/// Whether the stance foot carries the robot this tick.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ContactState {
    /// The stance foot's point is fixed: its Jacobian J (3 × nv, world), its drift J̇ν and its
    /// velocity Jν.
    Stance,
    /// No contact: f = 0.
    Flight,
}

/// The robot's dynamics and contact at this tick, as the QP needs them.
#[derive(Debug, Clone)]
pub struct TickDynamics {
    /// Mass matrix M (nv × nv).
    pub mass: DMatrix<f64>,
    /// Bias forces h (nv).
    pub bias: DVector<f64>,
    /// Stance-foot contact Jacobian J (3 × nv).
    pub contact_jacobian: DMatrix<f64>,
    /// J̇ν of the contact point [m/s²].
    pub contact_drift: Vector3<f64>,
    /// Jν of the contact point [m/s].
    pub contact_velocity: Vector3<f64>,
    /// Stance or flight.
    pub contact: ContactState,
    /// Joint positions and speeds [rad], [rad/s].
    pub q: Vec<f64>,
    /// Joint speeds [rad/s].
    pub qd: Vec<f64>,
}

impl TickDynamics {
    /// Zeroed buffers for `layout`.
    pub fn new(layout: InverseDynamicsLayout) -> Self {
        let nv = layout.velocities();
        Self {
            mass: DMatrix::zeros(nv, nv),
            bias: DVector::zeros(nv),
            contact_jacobian: DMatrix::zeros(3, nv),
            contact_drift: Vector3::zeros(),
            contact_velocity: Vector3::zeros(),
            contact: ContactState::Flight,
            q: vec![0.0; layout.joints],
            qd: vec![0.0; layout.joints],
        }
    }
}

/// Limits the QP enforces.
#[derive(Debug, Clone, PartialEq)]
pub struct InverseDynamicsLimits {
    /// Largest |τ| per joint [N·m].
    pub torque: Vec<f64>,
    /// Joint position range per joint [rad] (±∞ where the URDF has none).
    pub position: Vec<[f64; 2]>,
    /// Horizon T over which the joint limits are kept [s].
    pub horizon: f64,
    /// Friction coefficient μ of the pyramid.
    pub friction: f64,
    /// Smallest normal force in stance [N].
    pub normal_min: f64,
    /// Largest normal force [N].
    pub normal_max: f64,
    /// Contact-velocity damping k_v [1/s].
    pub contact_damping: f64,
}

/// The cost of one tick: its weighted tasks, accumulated as ½xᵀPx + qᵀx by [`TaskCost::add`].
#[derive(Debug, Clone)]
pub struct TaskCost {
    p: DMatrix<f64>,
    q: DVector<f64>,
}

impl TaskCost {
    /// An empty set for `layout`, with room for the relaxed layout's slacks.
    pub fn new(layout: InverseDynamicsLayout) -> Self {
        let n = layout.velocities() + 6;
        Self {
            p: DMatrix::zeros(n, n),
            q: DVector::zeros(n),
        }
    }

    /// Removes every task, leaving the regulariser ε‖x‖².
    pub fn clear(&mut self, regularisation: f64) {
        self.p.fill(0.0);
        // ½xᵀ(2ε·1)x = ε‖x‖²
        self.p.fill_diagonal(2.0 * regularisation);
        self.q.fill(0.0);
    }

    /// Adds w‖A·x − b‖² (`a`: k × (variables of the exact layout), or wider).
    pub(crate) fn add(&mut self, a: &DMatrix<f64>, b: &[f64], weight: f64) {
        let b = nalgebra::DVectorView::from_slice(b, b.len());
        // ½xᵀ(2wAᵀA)x − (2wAᵀb)ᵀx
        let n = a.ncols();
        let (mut p, mut q) = (self.p.view_mut((0, 0), (n, n)), self.q.rows_mut(0, n));
        p.gemm_tr(2.0 * weight, a, a, 1.0);
        q.gemv_tr(-2.0 * weight, a, &b, 1.0);
    }

    /// Adds w·(x_k − target)² for one variable.
    pub fn add_variable(&mut self, k: usize, target: f64, weight: f64) {
        self.p[(k, k)] += 2.0 * weight;
        self.q[k] -= 2.0 * weight * target;
    }
}

/// Why the whole-body controller could not be built, or its QP gave no answer this tick.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WbcError {
    /// clarabel could not be set up or updated.
    #[error("the inverse-dynamics QP could not be set up: {0}")]
    Setup(String),
    /// clarabel did not reach a solution (infeasible or stalled).
    #[error("the inverse-dynamics QP was not solved: clarabel status {0:?}")]
    NotSolved(SolverStatus),
    /// A datum was NaN or infinite.
    #[error("the inverse-dynamics QP got a non-finite input")]
    NonFiniteInput,
    /// A setting is out of its range.
    #[error(transparent)]
    Range(#[from] crate::config::RangeError),
    /// A limit or the posture is sized for another robot, or not positive.
    #[error("whole-body control: {0}")]
    Config(String),
}

/// The QP's answer, held inline (no allocation).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InverseDynamicsSolution {
    /// Base acceleration v̇_B, world frame [m/s²].
    pub base_linear: Vector3<f64>,
    /// Base angular acceleration ω̇_B, world frame [rad/s²].
    pub base_angular: Vector3<f64>,
    /// Joint accelerations q̈ [rad/s²].
    pub joint: JointVector,
    /// Stance-foot ground force, world frame [N] (zero in flight).
    pub force: Vector3<f64>,
    /// The contact point's acceleration that the relaxed problem allowed [m/s²]; zero in the
    /// exact one.
    pub contact_slack: Vector3<f64>,
    /// Joint torques τ = M_j·ν̇ + h_j − J_jᵀ·f [N·m].
    pub torques: JointVector,
    /// Joints whose torque bound is active (within 1e-6 N·m).
    pub torque_bound_active: usize,
    /// Interior-point iterations (0 when the last tick's active set solved it).
    pub iterations: u32,
    /// How it was found.
    pub method: SolveMethod,
}

impl InverseDynamicsSolution {
    /// ν̇ component `k`.
    pub fn nu_dot(&self, k: usize) -> f64 {
        match k {
            0..3 => self.base_linear[k],
            3..6 => self.base_angular[k - 3],
            _ => self.joint[k - BASE_DOFS],
        }
    }
}

impl From<QpFailure> for WbcError {
    fn from(failure: QpFailure) -> Self {
        match failure {
            QpFailure::Setup(e) => Self::Setup(e),
            QpFailure::NotSolved(status) => Self::NotSolved(status),
        }
    }
}

/// A reusable inverse-dynamics QP: one warm-active-set solver ([`crate::qp`]) built once, its
/// data overwritten every tick.
pub struct InverseDynamicsQp {
    layout: InverseDynamicsLayout,
    qp: WarmQp,
    mirror: Mirror,
}

/// The problem of this tick, dense and in clarabel's order, and the KKT solve's workspace.
struct Mirror {
    layout: InverseDynamicsLayout,
    /// Dense mirror of A.
    a: DMatrix<f64>,
    b: Vec<f64>,
    /// Column-major order of the pattern, entries of `a` that make the CSC non-zeros.
    order: Vec<(usize, usize)>,
    nz: Vec<f64>,
    /// Upper triangle of P, column-major, as (row, column).
    p_order: Vec<(usize, usize)>,
    p_nz: Vec<f64>,
    q: Vec<f64>,
    /// Full symmetric P of this tick, for the active-set solves.
    p: DMatrix<f64>,
    /// Workspace of the KKT solve: matrix, right-hand side, the rows it holds.
    kkt: DMatrix<f64>,
    rhs: Vec<f64>,
    kkt_rows: Vec<usize>,
}

impl InverseDynamicsQp {
    /// Builds the solver for `layout`.
    pub fn new(layout: InverseDynamicsLayout) -> Result<Self, WbcError> {
        let (m, n) = (layout.rows(), layout.variables());
        let mut order = layout.pattern();
        order.sort_by_key(|&(r, c)| (c, r));
        let mut p_order = Vec::new();
        for c in 0..n {
            p_order.extend((0..=c).map(|r| (r, c)));
        }
        let mut p_nz = vec![0.0; p_order.len()];
        for (k, &(r, c)) in p_order.iter().enumerate() {
            if r == c {
                p_nz[k] = 1.0;
            }
        }
        let nz = vec![0.0; order.len()];
        let a = csc_from(&order, &nz, m, n);
        let p = csc_from(&p_order, &p_nz, n, n);
        let q = vec![0.0; n];
        let b = vec![1.0; m];
        let options = Options {
            max_iter: 50,
            iterative_refinement: true,
        };
        let qp = WarmQp::new(&p, &q, &a, &b, InverseDynamicsLayout::EQUALITIES, options)?;
        Ok(Self {
            layout,
            qp,
            mirror: Mirror {
                layout,
                a: DMatrix::zeros(m, n),
                b,
                order,
                nz,
                p_order,
                p_nz,
                q,
                p: DMatrix::zeros(n, n),
                kkt: DMatrix::zeros(n + m, n + m),
                rhs: vec![0.0; n + m],
                kkt_rows: Vec::with_capacity(m),
            },
        })
    }

    /// The layout it was built for.
    pub fn layout(&self) -> InverseDynamicsLayout {
        self.layout
    }

    /// Solves one tick: the constraints from `dynamics` and `limits`, the cost from `tasks`.
    pub fn solve(
        &mut self,
        dynamics: &TickDynamics,
        limits: &InverseDynamicsLimits,
        tasks: &TaskCost,
    ) -> Result<InverseDynamicsSolution, WbcError> {
        self.mirror.fill(dynamics, limits, tasks)?;
        let solved = self.qp.solve(&mut self.mirror)?;
        Ok(self.solution(dynamics, limits, solved))
    }
    /// The answer in `x`, with the torques it implies: τ_k = M_k·ν̇ + h_k − J_kᵀf.
    fn solution(
        &self,
        dynamics: &TickDynamics,
        limits: &InverseDynamicsLimits,
        solved: Solved,
    ) -> InverseDynamicsSolution {
        let l = self.layout;
        let x = self.qp.x();
        let nv = l.velocities();
        let mut out = InverseDynamicsSolution {
            base_linear: Vector3::new(x[0], x[1], x[2]),
            base_angular: Vector3::new(x[3], x[4], x[5]),
            joint: JointVector::from_slice(&x[BASE_DOFS..nv]),
            force: Vector3::new(x[nv], x[nv + 1], x[nv + 2]),
            contact_slack: if l.relaxed {
                Vector3::new(x[nv + 3], x[nv + 4], x[nv + 5])
            } else {
                Vector3::zeros()
            },
            torques: JointVector::zeros(l.joints),
            torque_bound_active: 0,
            iterations: solved.iterations,
            method: solved.method,
        };
        for k in 0..l.joints {
            // τ_k = M_k·ν̇ + h_k − J_kᵀf, from the dynamics (the torque rows of A are empty for
            // a joint without a limit).
            let row = BASE_DOFS + k;
            let stance = dynamics.contact == ContactState::Stance;
            let tau: f64 = (0..nv).map(|c| dynamics.mass[(row, c)] * x[c]).sum::<f64>()
                + dynamics.bias[row]
                - if stance {
                    (0..3)
                        .map(|i| dynamics.contact_jacobian[(i, row)] * x[nv + i])
                        .sum::<f64>()
                } else {
                    0.0
                };
            let bound = limits.torque[k];
            if tau.abs() > bound - 1e-6 {
                out.torque_bound_active += 1;
            }
            // The interior point may end a hair outside a bound.
            out.torques[k] = if bound.is_finite() {
                tau.clamp(-bound, bound)
            } else {
                tau
            };
        }
        out
    }

    /// Turns the warm active-set start on (the default) or off, so every tick calls clarabel.
    pub fn set_warm_start(&mut self, on: bool) {
        self.qp.set_warm_start(on);
    }

    /// The largest violation of the equality rows by `x` = [ν̇, f] against the last tick's
    /// data: how exactly a solution meets the dynamics and the contact condition.
    pub fn equality_residual(&self, solution: &InverseDynamicsSolution) -> f64 {
        let nv = self.layout.velocities();
        (0..InverseDynamicsLayout::EQUALITIES)
            .map(|r| {
                let ax: f64 = (0..nv)
                    .map(|c| self.mirror.a[(r, c)] * solution.nu_dot(c))
                    .sum::<f64>()
                    + (0..3)
                        .map(|i| self.mirror.a[(r, nv + i)] * solution.force[i])
                        .sum::<f64>()
                    + if self.layout.relaxed {
                        (0..3)
                            .map(|i| self.mirror.a[(r, nv + 3 + i)] * solution.contact_slack[i])
                            .sum::<f64>()
                    } else {
                        0.0
                    };
                (ax - self.mirror.b[r]).abs()
            })
            .fold(0.0, f64::max)
    }
}

impl Mirror {
    /// Fills this tick's constraints from `dynamics` and `limits` and its cost from `tasks`.
    fn fill(
        &mut self,
        dynamics: &TickDynamics,
        limits: &InverseDynamicsLimits,
        tasks: &TaskCost,
    ) -> Result<(), WbcError> {
        self.fill_constraints(dynamics, limits);
        for (v, &(r, c)) in self.nz.iter_mut().zip(&self.order) {
            *v = self.a[(r, c)];
        }
        let l = self.layout;
        for (v, &(r, c)) in self.p_nz.iter_mut().zip(&self.p_order) {
            *v = tasks.p[(r, c)];
            if l.relaxed && r == c && r >= l.slack() {
                *v += 2.0 * CONTACT_SLACK_WEIGHT;
            }
        }
        let n = l.variables();
        self.q.copy_from_slice(&tasks.q.as_slice()[..n]);
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        if !(finite(&self.nz) && finite(&self.b) && finite(&self.p_nz) && finite(&self.q)) {
            return Err(WbcError::NonFiniteInput);
        }
        for (v, &(r, c)) in self.p_nz.iter().zip(&self.p_order) {
            self.p[(r, c)] = *v;
            self.p[(c, r)] = *v;
        }
        Ok(())
    }

    /// Fills the constraints of this tick into the dense mirror.
    // Over 80 lines by design: the rows in the layout's order, as the module doc writes them.
    fn fill_constraints(&mut self, dynamics: &TickDynamics, limits: &InverseDynamicsLimits) {
        let l = self.layout;
        let (nv, f) = (l.velocities(), l.force());
        let (a, b) = (&mut self.a, &mut self.b);
        a.fill(0.0);
        let j = &dynamics.contact_jacobian;
        let stance = dynamics.contact == ContactState::Stance;
        // Floating base: M_b ν̇ − J_bᵀ f = −h_b.
        for r in 0..BASE_DOFS {
            for c in 0..nv {
                a[(InverseDynamicsLayout::BASE + r, c)] = dynamics.mass[(r, c)];
            }
            for i in 0..3 {
                a[(InverseDynamicsLayout::BASE + r, f + i)] = if stance { -j[(i, r)] } else { 0.0 };
            }
            b[InverseDynamicsLayout::BASE + r] = -dynamics.bias[r];
        }
        for i in 0..3 {
            let row = InverseDynamicsLayout::CONTACT + i;
            if stance {
                for c in 0..nv {
                    a[(row, c)] = j[(i, c)];
                }
                if l.relaxed {
                    a[(row, l.slack() + i)] = -1.0;
                }
                b[row] = -dynamics.contact_drift[i]
                    - limits.contact_damping * dynamics.contact_velocity[i];
            } else {
                a[(row, f + i)] = 1.0;
                b[row] = 0.0;
            }
        }
        let mu = limits.friction;
        for (k, (axis, sign)) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)]
            .into_iter()
            .enumerate()
        {
            a[(InverseDynamicsLayout::FRICTION + k, f + axis)] = sign;
            a[(InverseDynamicsLayout::FRICTION + k, f + 2)] = -mu;
            // In flight f = 0 by the equalities: these rows get room, so that none is active
            // beside them and the active set's KKT system stays regular.
            b[InverseDynamicsLayout::FRICTION + k] = if stance { 0.0 } else { 1.0 };
        }
        a[(InverseDynamicsLayout::NORMAL_MIN, f + 2)] = -1.0;
        b[InverseDynamicsLayout::NORMAL_MIN] = if stance { -limits.normal_min } else { 1.0 };
        a[(InverseDynamicsLayout::NORMAL_MAX, f + 2)] = 1.0;
        b[InverseDynamicsLayout::NORMAL_MAX] = limits.normal_max;
        let t = limits.horizon;
        for k in 0..l.joints {
            let row = BASE_DOFS + k;
            let (hi, lo) = (l.torque_hi() + k, l.torque_lo() + k);
            for c in 0..nv {
                a[(hi, c)] = dynamics.mass[(row, c)];
                a[(lo, c)] = -dynamics.mass[(row, c)];
            }
            for i in 0..3 {
                let jt = if stance { j[(i, row)] } else { 0.0 };
                a[(hi, f + i)] = -jt;
                a[(lo, f + i)] = jt;
            }
            // A joint without a limit (continuous, or no effort in the URDF) keeps its rows,
            // emptied: 0 ≤ 1 never binds, and a huge bound would upset clarabel's scaling.
            if limits.torque[k].is_finite() {
                b[hi] = limits.torque[k] - dynamics.bias[row];
                b[lo] = limits.torque[k] + dynamics.bias[row];
            } else {
                for c in 0..l.variables() {
                    a[(hi, c)] = 0.0;
                    a[(lo, c)] = 0.0;
                }
                b[hi] = 1.0;
                b[lo] = 1.0;
            }
            // q + q̇T + ½q̈T² ≤ q_hi  ⇒  q̈ ≤ 2(q_hi − q − q̇T)/T². Where less travel is left
            // than q̇T/2 (a limit close ahead at speed, or already broken), the bound only asks
            // to stop within T, so that it stays reachable within the torque limits.
            let [q_lo, q_hi] = limits.position[k];
            let (q, qd) = (dynamics.q[k], dynamics.qd[k]);
            let reach = |bound: f64| 2.0 * (bound - q - qd * t) / (t * t);
            // No range (or the relaxed problem): the rows are emptied, 0 ≤ 1.
            let (hi, lo) = (l.limit_hi() + k, l.limit_lo() + k);
            if q_hi.is_finite() && !l.relaxed {
                a[(hi, BASE_DOFS + k)] = 1.0;
                b[hi] = reach(q_hi).max(-qd.max(0.0) / t);
            } else {
                b[hi] = 1.0;
            }
            if q_lo.is_finite() && !l.relaxed {
                a[(lo, BASE_DOFS + k)] = -1.0;
                b[lo] = (-reach(q_lo)).max(qd.min(0.0) / t);
            } else {
                b[lo] = 1.0;
            }
        }
    }
}

impl ActiveSet for Mirror {
    fn data(&self) -> Data<'_> {
        Data {
            p: &self.p_nz,
            q: &self.q,
            a: &self.nz,
            b: &self.b,
        }
    }

    fn solve_active_set(&mut self, active: &[bool], out_x: &mut [f64], out_z: &mut [f64]) -> bool {
        let n = self.layout.variables();
        let m = self.layout.rows();
        self.kkt_rows.clear();
        self.kkt_rows.extend((0..m).filter(|&i| active[i]));
        let k = n + self.kkt_rows.len();
        let kkt = &mut self.kkt;
        for r in 0..k {
            for c in 0..k {
                kkt[(r, c)] = 0.0;
            }
        }
        for r in 0..n {
            for c in 0..n {
                kkt[(r, c)] = self.p[(r, c)];
            }
            self.rhs[r] = -self.q[r];
        }
        for (e, &row) in self.kkt_rows.iter().enumerate() {
            for c in 0..n {
                let v = self.a[(row, c)];
                kkt[(n + e, c)] = v;
                kkt[(c, n + e)] = v;
            }
            self.rhs[n + e] = self.b[row];
        }
        if !lu_solve_in_place(kkt, &mut self.rhs, k) || !self.rhs[..k].iter().all(|v| v.is_finite())
        {
            return false;
        }
        let tol = 1e-7;
        let x = &self.rhs[..n];
        for i in (InverseDynamicsLayout::EQUALITIES..m).filter(|&i| !active[i]) {
            let ax: f64 = (0..n).map(|c| self.a[(i, c)] * x[c]).sum();
            if ax > self.b[i] + tol * (1.0 + self.b[i].abs()) {
                return false;
            }
        }
        for (e, &row) in self.kkt_rows.iter().enumerate() {
            if row >= InverseDynamicsLayout::EQUALITIES && self.rhs[n + e] < -tol {
                return false;
            }
        }
        out_x.copy_from_slice(&self.rhs[..n]);
        out_z.fill(0.0);
        for (e, &row) in self.kkt_rows.iter().enumerate() {
            out_z[row] = self.rhs[n + e];
        }
        true
    }
}
