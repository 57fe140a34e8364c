//! The rapier world that holds Bolt, the ground and the balls.

use super::rapier::prelude::*;
use super::terrain::TerrainError;
use super::terrain::{Terrain, TerrainConfig};
use crate::config::{Checker, RangeError};
use crate::robot::{JointKind, JointVector, RobotDescription, RobotModel, RobotState};
use nalgebra::{Isometry3, Quaternion, Translation3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

/// How far the base may be from rapier's origin, horizontally, before the floating origin moves
/// the world back under it [m] ([`SimConfig::floating_origin`]).
pub const FLOATING_ORIGIN_RADIUS: f64 = 1.0;

/// The simulation section's range checks.
pub(super) const SIM: Checker = Checker::new("simulation");

/// Simulation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SimConfig {
    /// Simulation step [s] (default: 0.001).
    pub dt: f64,
    /// Gravity g [m/s²] (default: 9.81).
    pub gravity: f64,
    /// Friction coefficient between the feet and the ground (default: 1.0).
    pub friction: f64,
    /// Torque limit of every joint [N·m]; `None` takes each joint's URDF effort limit (Bolt:
    /// 2.7 N·m, the hardware's peak). The paper's simulation enforced none (default: none).
    pub torque_limit: Option<f64>,
    /// Armature of every joint, the motor's reflected rotor inertia [kg·m²] (default: 3.6e-4,
    /// Bolt's 4.5e-6 kg·m² rotor behind a 9:1 gear).
    pub armature: f64,
    /// Viscous damping of every joint [N·m·s/rad] (default: 0.0).
    pub joint_damping: f64,
    /// The ground's shape by `kind` (heightfield, stairs, stones); `None` is flat (default:
    /// none). A table without `kind` is a heightfield.
    #[serde(deserialize_with = "super::terrain::deserialize_terrain")]
    pub terrain: Option<TerrainConfig>,
    /// rapier's `num_solver_iterations`, which in rapier 0.36 are substeps of dt, in [1, 64]
    /// (default: 1; rapier's 4 cost 4× the time for the same outcomes: docs/measurements.md).
    pub solver_iterations: usize,
    /// Keeps rapier's frame under the robot: whenever the base is more than
    /// [`FLOATING_ORIGIN_RADIUS`] (1 m) from rapier's origin horizontally, the robot, the balls
    /// and a terrain move back by whole metres (a flat ground is the same everywhere), and every
    /// position is reported in the world frame. f32 loses precision far from the origin, and
    /// long runs slowed down with it (docs/measurements.md, "A floating origin for rapier").
    /// rapier only; MuJoCo is f64 (default: true).
    pub floating_origin: bool,
    /// The physics engine (default: rapier).
    pub engine: super::Engine,
    /// MuJoCo's contact and solver parameters, checked only when the engine is MuJoCo
    /// (default: [`super::MujocoContact`]'s, each with its reason).
    pub mujoco: super::MujocoContact,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 0.001,
            gravity: 9.81,
            friction: 1.0,
            torque_limit: None,
            armature: 3.6e-4,
            joint_damping: 0.0,
            terrain: None,
            solver_iterations: 1,
            floating_origin: true,
            engine: super::Engine::Rapier,
            mujoco: super::MujocoContact::default(),
        }
    }
}

/// Why a world could not be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// A setting is out of range.
    #[error(transparent)]
    Config(#[from] RangeError),
    /// The URDF produced no rapier body for a link.
    #[error("URDF `{source_name}`: link \"{link}\" has no rigid body in the simulation")]
    MissingLink {
        /// The URDF.
        source_name: String,
        /// The link.
        link: String,
    },
    /// The robot needs a foot link that the URDF lacks.
    #[error("URDF `{source_name}` has no link \"{link}\"")]
    MissingFoot {
        /// The URDF.
        source_name: String,
        /// The link.
        link: String,
    },
    /// The engine asked for is not in this build.
    #[error(
        "this gaitlab was built without MuJoCo: run `source scripts/mujoco-env.sh`, then build \
         with `--features mujoco`"
    )]
    EngineUnavailable,
    /// The engine cannot do what was asked of it (yet).
    #[error("{engine} cannot {what}")]
    Unsupported {
        /// The engine.
        engine: &'static str,
        /// What it cannot do.
        what: &'static str,
    },
    /// The terrain cannot be built.
    #[error(transparent)]
    Terrain(#[from] TerrainError),
    /// MuJoCo refused to build the world.
    #[error("MuJoCo: {0}")]
    Mujoco(String),
}

/// Contact of one foot with the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FootContact {
    /// Mean contact point, world frame [m].
    pub point: Vector3<f64>,
    /// Force of the ground on the foot over the last step, normal force and friction [N].
    pub force: Vector3<f64>,
}

/// What touches the ground.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ContactReport {
    /// The left foot's contact.
    pub left: Option<FootContact>,
    /// The right foot's contact.
    pub right: Option<FootContact>,
    /// Links other than the feet that touch the ground (a fall).
    pub other_links: Vec<usize>,
    /// Links a thrown ball touches.
    pub ball_hits: Vec<usize>,
    /// The ground's force on each foot, left then right, from contacts it does not touch yet
    /// [N]: rapier pushes a foot that would reach the ground within the step before it does
    /// (its speculative contacts, at every landing); MuJoCo has none. Not a touch: a foot
    /// pushed so has no contact above.
    pub speculative: [Vector3<f64>; 2],
}

impl ContactReport {
    /// The contact of `foot`, if it touches.
    pub fn foot(&self, foot: crate::gait::Foot) -> Option<FootContact> {
        match foot {
            crate::gait::Foot::Left => self.left,
            crate::gait::Foot::Right => self.right,
        }
    }

    /// The whole force of the ground on the feet over the last step [N]: their contacts' and
    /// the speculative pushes'. With gravity it is what changes the robot's momentum while no
    /// other link touches.
    pub fn feet_force(&self) -> Vector3<f64> {
        let touching = [self.left, self.right]
            .into_iter()
            .flatten()
            .map(|c| c.force)
            .sum::<Vector3<f64>>();
        touching + self.speculative[0] + self.speculative[1]
    }
}

/// A thrown ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ball {
    /// Its body.
    pub handle: RigidBodyHandle,
    /// When it is removed [s].
    pub expires: f64,
    /// Its radius [m].
    pub radius: f64,
}

/// Bolt in its world.
pub struct Sim {
    config: SimConfig,
    world: PhysicsWorld,
    /// Body of each model link: its own, or its parent's when it was folded into it
    /// ([`super::multibody`]).
    bodies: Vec<RigidBodyHandle>,
    /// Pose of each model link in its body's frame (identity unless folded).
    link_offsets: Vec<Isometry3<f64>>,
    link_of_collider: HashMap<ColliderHandle, usize>,
    feet: [usize; 2],
    /// The ground's colliders: a box, or the terrain and the flat ground around it.
    ground: Vec<ColliderHandle>,
    /// Where rapier's origin is in the world frame [m]: whole metres, horizontal, moved by the
    /// floating origin. Every position in and out of [`Sim`] is in the world frame.
    origin: Vector3<f64>,
    terrain: Option<Terrain>,
    torque_limits: Vec<f64>,
    applied: Vec<f64>,
    pending_forces: Vec<(usize, Vector3<f64>, Vector3<f64>)>,
    balls: Vec<Ball>,
    time: f64,
}

/// A value in rapier's precision (f32, or f64 with the `rapier-f64` feature).
#[allow(clippy::unnecessary_cast)]
pub(super) fn real(x: f64) -> Real {
    x as Real
}

/// A value of rapier's in f64.
#[allow(clippy::unnecessary_cast)]
fn wide(x: Real) -> f64 {
    x as f64
}

/// A vector in rapier's types.
pub(super) fn vector(v: &Vector3<f64>) -> Vector {
    Vector::new(real(v.x), real(v.y), real(v.z))
}

/// A vector of rapier's in nalgebra's f64.
fn from_vector(v: Vector) -> Vector3<f64> {
    Vector3::new(wide(v.x), wide(v.y), wide(v.z))
}

/// A pose in rapier's types.
pub(super) fn to_pose(p: &Isometry3<f64>) -> Pose {
    let q = p.rotation.quaternion();
    Pose::from_parts(
        vector(&p.translation.vector),
        Rotation::from_xyzw(real(q.i), real(q.j), real(q.k), real(q.w)),
    )
}

/// A pose of rapier's in nalgebra's f64.
fn from_pose(p: &Pose) -> Isometry3<f64> {
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::from(from_vector(p.translation)),
        UnitQuaternion::from_quaternion(Quaternion::new(
            wide(q.w),
            wide(q.x),
            wide(q.y),
            wide(q.z),
        )),
    )
}

/// The links of the feet named `left` and `right`, or which one the URDF lacks.
pub(super) fn foot_links(
    robot: &RobotDescription,
    left: &str,
    right: &str,
) -> Result<[usize; 2], SimError> {
    let find = |link: &str| {
        robot
            .model
            .link_index(link)
            .ok_or_else(|| SimError::MissingFoot {
                source_name: robot.source.clone(),
                link: link.into(),
            })
    };
    Ok([find(left)?, find(right)?])
}

impl Sim {
    /// Builds the world with the robot in `initial` (at rest). The foot links are named
    /// `left_foot` and `right_foot`.
    pub fn new(
        robot: &RobotDescription,
        config: SimConfig,
        initial: &RobotState,
        left_foot: &str,
        right_foot: &str,
    ) -> Result<Self, SimError> {
        let terrain = Terrain::for_sim(config.terrain.as_ref())?;
        Self::with_terrain(robot, config, terrain, initial, left_foot, right_foot)
    }

    /// [`Self::new`] on `terrain`, built from `config.terrain` already.
    pub(super) fn with_terrain(
        robot: &RobotDescription,
        config: SimConfig,
        terrain: Option<Terrain>,
        initial: &RobotState,
        left_foot: &str,
        right_foot: &str,
    ) -> Result<Self, SimError> {
        config.validate()?;
        let model = &robot.model;
        let feet = foot_links(robot, left_foot, right_foot)?;

        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -real(config.gravity));
        world.integration_parameters.dt = real(config.dt);
        world.integration_parameters.num_solver_iterations = config.solver_iterations;

        let super::multibody::RobotBodies {
            bodies,
            offsets: link_offsets,
            link_of_collider,
        } = super::multibody::insert(
            &mut world,
            model,
            &robot.source,
            config.friction,
            &initial.world_T_base,
        )?;
        set_joints(&mut world, model, &bodies, &config, initial);
        let ground = insert_ground(&mut world, terrain.as_ref(), config.friction);
        let torque_limits = config.torque_limits(model);
        Ok(Self {
            config,
            world,
            bodies,
            link_offsets,
            link_of_collider,
            feet,
            ground,
            origin: Vector3::zeros(),
            terrain,
            torque_limits,
            applied: vec![0.0; model.dof_count()],
            pending_forces: Vec::new(),
            balls: Vec::new(),
            time: 0.0,
        })
    }

    /// Settings.
    pub fn config(&self) -> &SimConfig {
        &self.config
    }

    /// Simulated time [s].
    pub fn time(&self) -> f64 {
        self.time
    }

    /// The terrain, when the ground is uneven.
    pub fn terrain(&self) -> Option<&Terrain> {
        self.terrain.as_ref()
    }

    /// Ground height under (x, y) [m].
    pub fn ground_height(&self, x: f64, y: f64) -> f64 {
        self.terrain.as_ref().map_or(0.0, |t| t.height_at(x, y))
    }

    /// The torque limit of each degree of freedom [N·m].
    pub fn torque_limits(&self) -> &[f64] {
        &self.torque_limits
    }

    /// Enforces `limit` [N·m] on every joint from the next step; a limit that is not positive
    /// and finite is refused and the old ones kept.
    pub(crate) fn set_torque_limit(&mut self, limit: f64) -> Result<(), SimError> {
        SIM.check("torque_limit", limit, "positive", limit > 0.0)?;
        self.torque_limits.fill(limit);
        self.config.torque_limit = Some(limit);
        Ok(())
    }

    /// The torques applied in the last step, after clamping [N·m].
    pub fn applied_torques(&self) -> &[f64] {
        &self.applied
    }

    /// The measured state: base pose and twist (of the base frame's origin), joint angles and
    /// speeds.
    pub fn measure(&self, model: &RobotModel) -> RobotState {
        let body = |link: usize| &self.world.bodies[self.bodies[link]];
        let base = body(model.root());
        let mut world_T_base = from_pose(base.position());
        world_T_base.translation.vector += self.origin;
        let omega = from_vector(base.angvel());
        let com = from_vector(base.center_of_mass()) + self.origin;
        let v_origin =
            from_vector(base.linvel()) + omega.cross(&(world_T_base.translation.vector - com));
        let mut q = JointVector::zeros(model.dof_count());
        let mut qd = JointVector::zeros(model.dof_count());
        for dof in 0..model.dof_count() {
            let joint = model.dof_joint(dof);
            let JointKind::Revolute { axis, .. } = joint.kind else {
                continue;
            };
            let parent = from_pose(body(joint.parent).position());
            let child = from_pose(body(joint.child).position());
            let rel = ((parent * joint.origin).rotation.inverse() * child.rotation).into_inner();
            q[dof] = 2.0 * rel.imag().dot(&axis).atan2(rel.w);
            // 2·atan2 spans (−2π, 2π]; joint angles are reported in (−π, π].
            let tau = std::f64::consts::TAU;
            q[dof] -= tau * ((q[dof] + std::f64::consts::PI) / tau).floor();
            let world_axis = child.rotation * axis;
            let w_rel =
                from_vector(body(joint.child).angvel()) - from_vector(body(joint.parent).angvel());
            qd[dof] = w_rel.dot(&world_axis);
        }
        RobotState {
            world_T_base,
            base_linear_velocity: v_origin,
            base_angular_velocity: omega,
            q,
            qd,
        }
    }

    /// World pose of every link, by model link index.
    pub fn link_poses(&self) -> Vec<Isometry3<f64>> {
        self.bodies
            .iter()
            .zip(&self.link_offsets)
            .map(|(h, offset)| self.to_world(from_pose(self.world.bodies[*h].position())) * offset)
            .collect()
    }

    /// Applies `impulse` [N·s] at `point` (world) on `link`, spread over the next step.
    pub fn push_link(&mut self, link: usize, point: Vector3<f64>, impulse: Vector3<f64>) {
        self.pending_forces
            .push((link, impulse / self.config.dt, point));
    }

    /// Throws a ball of `mass` [kg] and `radius` [m] from `from` with `velocity` [m/s]; it is
    /// removed after `lifetime` seconds.
    pub fn throw_ball(
        &mut self,
        from: Vector3<f64>,
        velocity: Vector3<f64>,
        mass: f64,
        radius: f64,
        lifetime: f64,
    ) -> Ball {
        let body = RigidBodyBuilder::dynamic()
            .translation(vector(&(from - self.origin)))
            .linvel(vector(&velocity))
            .ccd_enabled(true);
        let handle = self.world.bodies.insert(body);
        let collider = ColliderBuilder::ball(real(radius))
            .mass(real(mass))
            .restitution(0.5);
        self.world
            .colliders
            .insert_with_parent(collider, handle, &mut self.world.bodies);
        let ball = Ball {
            handle,
            expires: self.time + lifetime,
            radius,
        };
        self.balls.push(ball);
        ball
    }

    /// The first robot link hit by a ray from `origin` along `direction` within `max` metres:
    /// the link's index and the hit point, world frame. The ground and balls are ignored.
    pub fn ray_cast(
        &self,
        origin: &Vector3<f64>,
        direction: &Vector3<f64>,
        max: f64,
    ) -> Option<(usize, Vector3<f64>)> {
        let norm = direction.norm();
        if !(norm.is_finite() && norm > 0.0 && origin.iter().all(|v| v.is_finite())) {
            return None;
        }
        let dir = direction / norm;
        let ray = Ray::new(vector(&(origin - self.origin)), vector(&dir));
        let robot =
            |handle: ColliderHandle, _: &Collider| self.link_of_collider.contains_key(&handle);
        let filter = QueryFilter::default().predicate(&robot);
        let (handle, toi) = self.world.cast_ray(&ray, real(max), true, filter)?;
        let link = *self.link_of_collider.get(&handle)?;
        Some((link, origin + dir * wide(toi)))
    }

    /// The ground's height under (x, y) as rapier's colliders have it, by a ray from 10 m above
    /// [m]: a check of the colliders against [`Terrain::height_at`]. `None` off the ground, or
    /// before the first step (rapier builds its query structures in the step).
    pub fn ground_height_by_ray(&self, x: f64, y: f64) -> Option<f64> {
        let top = 10.0;
        let ray = Ray::new(
            Vector::new(real(x - self.origin.x), real(y - self.origin.y), real(top)),
            Vector::new(0.0, 0.0, -1.0),
        );
        let ground = |handle: ColliderHandle, _: &Collider| self.ground.contains(&handle);
        let filter = QueryFilter::default().predicate(&ground);
        let (_, toi) = self.world.cast_ray(&ray, 20.0, true, filter)?;
        Some(top - wide(toi))
    }

    /// Position of a ball still in the world.
    pub fn ball_position(&self, ball: &Ball) -> Option<Vector3<f64>> {
        self.world
            .bodies
            .get(ball.handle)
            .map(|b| from_vector(b.translation()) + self.origin)
    }

    /// The robot link of a ball–link collider pair, in either order.
    fn ball_hit(&self, a: ColliderHandle, b: ColliderHandle) -> Option<usize> {
        let is_ball = |c: ColliderHandle| {
            let parent = self.world.colliders.get(c).and_then(|c| c.parent());
            self.balls.iter().any(|ball| Some(ball.handle) == parent)
        };
        match (self.link_of_collider.get(&a), self.link_of_collider.get(&b)) {
            (Some(&link), None) if is_ball(b) => Some(link),
            (None, Some(&link)) if is_ball(a) => Some(link),
            _ => None,
        }
    }

    /// Balls in flight.
    pub fn balls(&self) -> &[Ball] {
        &self.balls
    }

    /// What touches the ground, from the last step's contacts.
    pub fn contacts(&self) -> ContactReport {
        let mut report = ContactReport::default();
        let dt = self.config.dt;
        for pair in self.world.contact_pairs() {
            let other = if self.ground.contains(&pair.collider1) {
                pair.collider2
            } else if self.ground.contains(&pair.collider2) {
                pair.collider1
            } else {
                if let Some(link) = self.ball_hit(pair.collider1, pair.collider2)
                    && pair.has_any_active_contact()
                {
                    report.ball_hits.push(link);
                }
                continue;
            };
            let Some(&link) = self.link_of_collider.get(&other) else {
                continue;
            };
            let foot = self.feet.iter().position(|&f| f == link);
            let active = pair.has_any_active_contact();
            if !active && (foot.is_none() || pair.total_impulse() == Vector::ZERO) {
                // Apart, and not pushed: most of the pairs rapier keeps near the ground.
                continue;
            }
            // The pair's impulse is the push on collider2 (the contact test checks the sign).
            let sign = if self.ground.contains(&pair.collider1) {
                1.0
            } else {
                -1.0
            };
            let mut point = Vector3::zeros();
            let mut count = 0.0;
            let mut friction = Vector3::zeros();
            let frame1 = self.world.colliders[pair.collider1].position();
            for m in pair.manifolds() {
                for p in m.points.iter().filter(|p| p.dist <= 0.0) {
                    point += from_vector(frame1.transform_point(p.local_p1)) + self.origin;
                    count += 1.0;
                }
            }
            // The impulses live on the manifolds the solver saw: contact clusters where rapier
            // merged a pair's manifolds (a foot on a heightfield edge), the plain ones otherwise.
            for m in pair.solver_manifolds() {
                // rapier keeps the last substep's friction impulse in world axes; the step's
                // total has the same direction when there is one substep, and its magnitude
                // is `tangent_impulse`, in a tangent basis rapier does not expose.
                for p in &m.points {
                    let last = p.data.warmstart_tangent_impulse.norm();
                    if last > 0.0 {
                        let total = p.data.tangent_impulse.norm();
                        friction +=
                            from_vector(p.data.warmstart_tangent_world) * wide(total / last);
                    }
                }
            }
            // Friction is the impulse on collider1: the opposite sign of the normal's.
            let force = sign * (from_vector(pair.total_impulse()) - friction) / dt;
            if count == 0.0 || !active {
                // Not touching: the solver may still have pushed it (a speculative contact).
                if let Some(side) = foot {
                    report.speculative[side] += force;
                }
                continue;
            }
            let contact = FootContact {
                point: point / count,
                force,
            };
            // A foot on two of the ground's colliders (a step's edge, two boxes) is pushed by
            // both: the forces add, the points average by force.
            let merge = |old: Option<FootContact>| match old {
                None => contact,
                Some(o) => {
                    let (a, b) = (o.force.norm(), contact.force.norm());
                    let w = if a + b > 0.0 { b / (a + b) } else { 0.5 };
                    FootContact {
                        point: o.point + (contact.point - o.point) * w,
                        force: o.force + contact.force,
                    }
                }
            };
            if link == self.feet[0] {
                report.left = Some(merge(report.left));
            } else if link == self.feet[1] {
                report.right = Some(merge(report.right));
            } else {
                report.other_links.push(link);
            }
        }
        report
    }

    /// One step: clamp and apply the joint torques (by degree of freedom), pushes, then rapier.
    pub fn step(&mut self, model: &RobotModel, torques: &[f64]) {
        for h in &self.bodies {
            let b = &mut self.world.bodies[*h];
            b.reset_forces(true);
            b.reset_torques(true);
        }
        for (dof, &raw) in torques.iter().enumerate().take(model.dof_count()) {
            let limit = self.torque_limits[dof];
            let tau = if raw.is_finite() {
                raw.clamp(-limit, limit)
            } else {
                0.0
            };
            self.applied[dof] = tau;
            let joint = model.dof_joint(dof);
            let JointKind::Revolute { axis, .. } = joint.kind else {
                continue;
            };
            let child = self.bodies[joint.child];
            let rot = from_pose(self.world.bodies[child].position()).rotation;
            let torque = vector(&(rot * axis * tau));
            self.world.bodies[child].add_torque(torque, true);
            self.world.bodies[self.bodies[joint.parent]].add_torque(-torque, true);
        }
        for (link, force, point) in self.pending_forces.drain(..) {
            self.world.bodies[self.bodies[link]].add_force_at_point(
                vector(&force),
                vector(&(point - self.origin)),
                true,
            );
        }
        self.world.step();
        if self.config.floating_origin {
            self.follow_robot(model.root());
        }
        self.time += self.config.dt;
        let now = self.time;
        let world = &mut self.world;
        self.balls.retain(|b| {
            let keep = b.expires > now;
            if !keep {
                world.remove_body_with_colliders(b.handle, true);
            }
            keep
        });
    }
}

impl Sim {
    /// A pose in rapier's frame, in the world frame.
    fn to_world(&self, mut pose: Isometry3<f64>) -> Isometry3<f64> {
        pose.translation.vector += self.origin;
        pose
    }

    /// Where rapier's origin is in the world frame [m] ([`SimConfig::floating_origin`]).
    pub fn origin(&self) -> Vector3<f64> {
        self.origin
    }

    /// The floating origin: moves the robot, the balls and a terrain back by whole metres when
    /// the base is more than [`FLOATING_ORIGIN_RADIUS`] from rapier's origin horizontally.
    /// Whole metres are exact in f32, so world positions lose nothing; velocities and contacts
    /// do not change.
    fn follow_robot(&mut self, root: usize) {
        let base = self.bodies[root];
        let at = from_vector(self.world.bodies[base].translation());
        if at.x.abs() <= FLOATING_ORIGIN_RADIUS && at.y.abs() <= FLOATING_ORIGIN_RADIUS {
            return;
        }
        let shift = Vector3::new(at.x.round(), at.y.round(), 0.0);
        let Some(root) = self.world.multibody_joints.rigid_body_link(base).copied() else {
            return;
        };
        let world = &mut self.world;
        let moved = |b: &mut RigidBody| {
            let t = b.translation() - vector(&shift);
            b.set_translation(t, false);
        };
        let Some(mb) = world.multibody_joints.get_multibody_mut(root.multibody) else {
            return;
        };
        // Moved as bodies first, so that rapier moves their colliders before the next contacts
        // (the multibody's own update below does not), then as the multibody.
        for link in mb.links() {
            moved(&mut world.bodies[link.rigid_body_handle()]);
        }
        // The free root joint's first three coordinates are the base's world translation.
        let mut disp = vec![0.0; mb.ndofs()];
        disp[0] = -real(shift.x);
        disp[1] = -real(shift.y);
        mb.apply_displacements(&disp);
        mb.forward_kinematics(&world.bodies, false);
        mb.update_rigid_bodies(&mut world.bodies, true);
        // A flat ground is the same under any shift, and its box stays centred under the robot:
        // parry computes a contact in the box's frame, where a point 9 m from its centre is as
        // imprecise as one 9 m from the origin. A terrain moves with the world.
        let ground_body = self
            .ground
            .first()
            .and_then(|c| world.colliders[*c].parent());
        if let (Some(_), Some(body)) = (&self.terrain, ground_body) {
            moved(&mut world.bodies[body]);
        }
        for ball in &self.balls {
            if let Some(b) = world.bodies.get_mut(ball.handle) {
                moved(b);
            }
        }
        self.origin += shift;
    }
}

impl SimConfig {
    /// The torque limit of each degree of freedom of `model`: `torque_limit`, else the joint's
    /// URDF effort limit [N·m].
    pub(crate) fn torque_limits(&self, model: &RobotModel) -> Vec<f64> {
        (0..model.dof_count())
            .map(|d| match (self.torque_limit, model.dof_joint(d).kind) {
                (Some(t), _) => t,
                (None, JointKind::Revolute { effort_limit, .. }) => effort_limit,
                (None, JointKind::Fixed) => 0.0,
            })
            .collect()
    }

    /// Refuses settings out of range, naming the field and its range.
    pub fn validate(&self) -> Result<(), SimError> {
        let check = |name, value, range, ok| SIM.check(name, value, range, ok);
        check(
            "dt",
            self.dt,
            "in (0, 0.01] s",
            self.dt > 0.0 && self.dt <= 0.01,
        )?;
        check(
            "gravity",
            self.gravity,
            "in [0, 100] m/s²",
            (0.0..=100.0).contains(&self.gravity),
        )?;
        check(
            "friction",
            self.friction,
            "in [0, 10]",
            (0.0..=10.0).contains(&self.friction),
        )?;
        check(
            "armature",
            self.armature,
            "non-negative",
            self.armature >= 0.0,
        )?;
        check(
            "joint_damping",
            self.joint_damping,
            "non-negative",
            self.joint_damping >= 0.0,
        )?;
        if let Some(t) = self.torque_limit {
            check("torque_limit", t, "positive", t > 0.0)?;
        }
        if self.engine == super::Engine::Mujoco {
            self.mujoco.validate(self.dt)?;
        }
        if let Some(t) = &self.terrain {
            t.validate()?;
        }
        let iterations = self.solver_iterations;
        check(
            "solver_iterations",
            iterations as f64,
            "in [1, 64]",
            (1..=64).contains(&iterations),
        )?;
        Ok(())
    }
}

/// Sets the joints' armature and damping, frees the floating base of rapier's default damping,
/// and puts the joints at `initial`'s angles, all in the multibody's coordinates.
fn set_joints(
    world: &mut PhysicsWorld,
    model: &crate::robot::RobotModel,
    bodies: &[RigidBodyHandle],
    config: &SimConfig,
    initial: &RobotState,
) {
    // Joint armature, damping and the initial joint angles, in the multibody's coordinates.
    let root_link = world
        .multibody_joints
        .rigid_body_link(bodies[model.root()])
        .copied();
    if let Some(root) = root_link {
        let mut assembly = Vec::with_capacity(model.dof_count());
        if let Some(mb) = world.multibody_joints.get_multibody(root.multibody) {
            for dof in 0..model.dof_count() {
                let body = bodies[model.dof_joint(dof).child];
                let id = world.multibody_joints.rigid_body_link(body).map(|l| l.id);
                assembly.push(id.and_then(|id| mb.link(id)).map(|l| l.assembly_id()));
            }
        }
        if let Some(mb) = world.multibody_joints.get_multibody_mut(root.multibody) {
            let n = mb.ndofs();
            let mut disp = vec![0.0; n];
            for k in 0..n.min(6) {
                mb.damping_mut()[k] = 0.0;
            }
            for (dof, a) in assembly.iter().enumerate() {
                if let Some(a) = *a {
                    mb.armature_mut()[a] = real(config.armature);
                    mb.damping_mut()[a] = real(config.joint_damping);
                    disp[a] = real(initial.q[dof]);
                }
            }
            mb.apply_displacements(&disp);
            mb.forward_kinematics(&world.bodies, true);
            mb.update_rigid_bodies(&mut world.bodies, true);
        }
    }
}

/// Inserts the ground: a large box top at z = 0, or the terrain's heightfield and the flat
/// ground around it, all on one fixed body.
fn insert_ground(
    world: &mut PhysicsWorld,
    terrain: Option<&Terrain>,
    friction: f64,
) -> Vec<ColliderHandle> {
    let ground_body = world.bodies.insert(RigidBodyBuilder::fixed());
    let colliders = match terrain {
        None => {
            vec![ColliderBuilder::cuboid(50.0, 50.0, 0.5).translation(Vector::new(0.0, 0.0, -0.5))]
        }
        Some(t) => {
            let mut all = Vec::with_capacity(t.blocks.len() + 1);
            if let Some(f) = &t.field {
                // parry's heightfield lies in its x–z plane, rows along z: rotated by +90°
                // about x, local z is world −y.
                let n = f.samples;
                let mut data = vec![0.0; n * n];
                for r in 0..n {
                    for j in 0..n {
                        data[r + j * n] = real(f.heights[(n - 1 - r) * n + j]);
                    }
                }
                let heights = super::rapier::parry::utils::Array2::new(n, n, data);
                let side = real(2.0 * f.half_side());
                all.push(
                    ColliderBuilder::heightfield(heights, Vector::new(side, 1.0, side))
                        .rotation(Vector::new(real(std::f64::consts::FRAC_PI_2), 0.0, 0.0)),
                );
            }
            for b in &t.blocks {
                let (c, h) = (b.centre, b.half);
                all.push(
                    ColliderBuilder::cuboid(real(h[0]), real(h[1]), real(h[2]))
                        .translation(Vector::new(real(c[0]), real(c[1]), real(c[2]))),
                );
            }
            all
        }
    };
    colliders
        .into_iter()
        .map(|c| {
            world.colliders.insert_with_parent(
                c.friction(real(friction)),
                ground_body,
                &mut world.bodies,
            )
        })
        .collect()
}
