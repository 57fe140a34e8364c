//! The template-model closed loop: the CoM as a point mass, the stepper in the loop at 1 kHz.
//!
//! In stance the contact force obeys the virtual constraint (4): it points from the stance foot's
//! CoP to the CoM. Its magnitude follows the whole-body controller's CoM-height task, as on the
//! robot: the virtual constraint's f_z = m·ω²·(z − z_cop) plus a PD on the closed-form height
//! reference (13) of the nominal step,
//!
//! ```text
//! f_z/m = ω²(z − z_cop) + k_p(z_ref − z) + k_d(ż_ref − ż)
//! f_xy  = f_z·(x − r_cop)_xy / (z − z_cop)             (the force still points at the CoM)
//! ```
//!
//! so that on the nominal trajectory f = m·ω²·(x − r_cop) exactly. Without the height task the
//! vertical motion of running is unstable under a fixed stance time (the touchdown velocity error
//! grows by cosh(ωTs) each step); the paper's whole-body controller tracks (13) for this reason.
//! In the ballistic phase (running's flight, sneaking's reversal) the CoM is ballistic. The feet
//! land exactly where the stepper planned. When walking, a short double support reverses the
//! vertical velocity (Appendix A): at such a touchdown the vertical CoM velocity is set to the new
//! step's nominal touchdown velocity.
//! Pushes are instantaneous changes of the CoM velocity.

use crate::centroidal::{CentroidalState, HeightGains, constraint_acceleration};
use crate::gait::{Foot, GaitParams, NominalStep};
use crate::stepper::{
    Phase, StepEvent, Stepper, StepperConfig, StepperError, StepperInput, StepperOutput,
};
use nalgebra::Vector3;
use serde::{Deserialize, Serialize};

/// Gains of the template's CoM-height task.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TemplateConfig {
    /// Height stiffness k_p [1/s²] (default: 400.0).
    pub height_kp: f64,
    /// Height damping k_d [1/s] (default: 40.0).
    pub height_kd: f64,
}

impl Default for TemplateConfig {
    fn default() -> Self {
        Self {
            height_kp: 400.0,
            height_kd: 40.0,
        }
    }
}

/// One step as it happened.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepRecord {
    /// Stance foot.
    pub stance_foot: Foot,
    /// Stance foot's CoP, world frame [m].
    pub foot: Vector3<f64>,
    /// Time of the touchdown that began the step [s].
    pub start_time: f64,
    /// Realised stance time [s]; set at take-off (or at the next touchdown without flight).
    pub stance_time: Option<f64>,
    /// Realised flight time [s]; set at the next touchdown.
    pub flight_time: Option<f64>,
    /// DCM offset at the touchdown that ended the step, ξ_T − r_vrp,T, relative to the next foot's
    /// VRP with this step's ω [m].
    pub dcm_offset: Option<Vector3<f64>>,
    /// Nominal step of the gait in force.
    pub nominal: NominalStep,
    /// True when a push happened during the step.
    pub pushed: bool,
}

impl StepRecord {
    /// Realised step time T = Ts + Tf, once the step has ended [s].
    pub fn step_time(&self) -> Option<f64> {
        Some(self.stance_time? + self.flight_time?)
    }
}

/// What one tick did.
#[derive(Debug, Clone, PartialEq)]
pub struct TemplateTick {
    /// Time at the start of the tick [s].
    pub time: f64,
    /// CoM state at the start of the tick, after any push, world frame.
    pub state: CentroidalState,
    /// The stepper's decisions this tick.
    pub output: StepperOutput,
}

/// The point-mass closed loop.
pub struct TemplateSim {
    config: TemplateConfig,
    stepper: Stepper,
    state: CentroidalState,
    time: f64,
    pending_push: Vector3<f64>,
    steps: Vec<StepRecord>,
}

/// Classic RK4 over one control period for ẍ = acc(s, x, ẋ), s the time into the period.
fn rk4(
    s: &CentroidalState,
    dt: f64,
    acc: impl Fn(f64, &Vector3<f64>, &Vector3<f64>) -> Vector3<f64>,
) -> CentroidalState {
    let (x, v) = (s.com, s.com_vel);
    let k1v = acc(0.0, &x, &v);
    let k1x = v;
    let k2v = acc(0.5 * dt, &(x + 0.5 * dt * k1x), &(v + 0.5 * dt * k1v));
    let k2x = v + 0.5 * dt * k1v;
    let k3v = acc(0.5 * dt, &(x + 0.5 * dt * k2x), &(v + 0.5 * dt * k2v));
    let k3x = v + 0.5 * dt * k2v;
    let k4v = acc(dt, &(x + dt * k3x), &(v + dt * k3v));
    let k4x = v + dt * k3v;
    CentroidalState::new(
        x + dt / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
        v + dt / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
    )
}

impl TemplateSim {
    /// Starts at the nominal touchdown of a right-stance step, the right foot at y = −l_p/2.
    /// The stepper keeps only the paper's bounds: `stepper_config`'s shortest stance, the
    /// robot's swing leg, gives way to the paper's ([`StepperConfig::for_template`]).
    pub fn new(
        config: TemplateConfig,
        stepper_config: StepperConfig,
        gait: GaitParams,
    ) -> Result<Self, StepperError> {
        let foot = Vector3::new(0.0, -0.5 * gait.pelvis_width, 0.0);
        let stepper = Stepper::new(stepper_config.for_template(), gait, Foot::Right, foot)?;
        let nominal = *stepper.nominal();
        let rel = nominal.touchdown_state();
        Ok(Self {
            config,
            stepper,
            state: CentroidalState::new(rel.com + foot, rel.com_vel),
            time: 0.0,
            pending_push: Vector3::zeros(),
            steps: vec![StepRecord {
                stance_foot: Foot::Right,
                foot,
                start_time: 0.0,
                stance_time: None,
                flight_time: None,
                dcm_offset: None,
                nominal,
                pushed: false,
            }],
        })
    }

    /// Adds `delta_v` to the CoM velocity at the start of the next tick [m/s].
    pub fn push(&mut self, delta_v: Vector3<f64>) {
        self.pending_push += delta_v;
    }

    /// Sets the gait for the next touchdown.
    pub fn set_gait(&mut self, gait: GaitParams) -> Result<(), StepperError> {
        self.stepper.set_gait(gait)
    }

    /// The stepper in the loop.
    pub fn stepper(&self) -> &Stepper {
        &self.stepper
    }

    /// CoM state, world frame.
    pub fn state(&self) -> &CentroidalState {
        &self.state
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Every step so far, the current one last.
    pub fn steps(&self) -> &[StepRecord] {
        &self.steps
    }

    /// One control period: push, stepper, contact events, dynamics.
    pub fn tick(&mut self) -> TemplateTick {
        let dt = self.stepper.config().dt;
        if self.pending_push != Vector3::zeros() {
            self.state.com_vel += self.pending_push;
            self.pending_push = Vector3::zeros();
            if let Some(step) = self.steps.last_mut() {
                step.pushed = true;
            }
        }
        let out = self.stepper.tick(&StepperInput {
            state: self.state,
            yaw: 0.0,
            swing_foot: None,
            swing_velocity: None,
            stance_foot: None,
            swing_contact: false,
        });
        match out.event {
            Some(StepEvent::TakeOff) => {
                if let Some(step) = self.steps.last_mut() {
                    step.stance_time = Some(self.time - step.start_time);
                }
            }
            Some(StepEvent::Touchdown) => self.touchdown(&out),
            None => {}
        }
        let tick = TemplateTick {
            time: self.time,
            state: self.state,
            output: out,
        };
        let out = &tick.output;
        self.state = match out.phase {
            Phase::Ballistic => rk4(&self.state, dt, |_, _, _| {
                Vector3::new(0.0, 0.0, -out.nominal.gravity)
            }),
            Phase::Stance => {
                let (n, cop, t0) = (&out.nominal, out.stance_position, out.phase_time);
                let gains = HeightGains {
                    kp: self.config.height_kp,
                    kd: self.config.height_kd,
                };
                rk4(&self.state, dt, |s, x, v| {
                    let reference = n.stance_state_at(t0 + s);
                    let relative = CentroidalState::new(x - cop, *v);
                    constraint_acceleration(n.omega, &relative, &reference, gains)
                        - Vector3::new(0.0, 0.0, n.gravity)
                })
            }
        };
        self.time += dt;
        tick
    }

    fn touchdown(&mut self, out: &StepperOutput) {
        let now = self.time;
        if let Some(step) = self.steps.last_mut() {
            let stance = *step.stance_time.get_or_insert(now - step.start_time);
            step.flight_time = Some(now - step.start_time - stance);
            let omega = step.nominal.omega;
            let vrp = out.stance_position + Vector3::new(0.0, 0.0, step.nominal.vrp_height);
            step.dcm_offset = Some(self.state.dcm(omega) - vrp);
        }
        if !out.nominal.mode.is_ballistic() {
            self.state.com_vel.z = out.nominal.touchdown_velocity.z;
        }
        self.steps.push(StepRecord {
            stance_foot: out.stance_foot,
            foot: out.stance_position,
            start_time: now,
            stance_time: None,
            flight_time: None,
            dcm_offset: None,
            nominal: out.nominal,
            pushed: false,
        });
    }
}
