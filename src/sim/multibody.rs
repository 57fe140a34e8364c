//! Bolt as a rapier multibody, built from the robot model that the controller uses, as MuJoCo's
//! model is: one body per link with the URDF's mass, CoM and inertia, its collision shapes, and
//! one reduced-coordinate joint per URDF joint.
//!
//! It follows rapier3d-urdf 0.36's loader, which is f32 only (its crate depends on rapier3d),
//! and gives the same runs to f32 rounding (docs/measurements.md, "rapier in f64"): a joint
//! frame completed once from the axis and used on both sides, density-0 colliders carrying no
//! mass, cylinders turned from rapier's y axis to the URDF's z, joint limits on the revolute
//! axis, self-contacts off.
//!
//! Every massless leaf link on a fixed joint (Bolt's feet) is folded into its parent, its
//! collision shapes moved there. Such a link would be one more body in rapier's multibody (its
//! mass matrix, Coriolis terms and kinematics are per link, every step) and changes nothing
//! physically: it carries no mass and moves with its parent.

use super::SimError;
use super::rapier::prelude::*;
use super::world::{real, to_pose, vector};
use crate::robot::{JointKind, RobotModel, Shape};
use nalgebra::{Isometry3, Vector3};
use std::collections::HashMap;

/// Where the model's links live in rapier.
pub(super) struct RobotBodies {
    /// Per model link: the body that carries it, its own unless it was folded.
    pub bodies: Vec<RigidBodyHandle>,
    /// Per model link: its pose in its body's frame (identity unless folded).
    pub offsets: Vec<Isometry3<f64>>,
    /// The model link each robot collider came from.
    pub link_of_collider: HashMap<ColliderHandle, usize>,
}

/// Per model link, the link whose body carries it and its pose in that link's frame.
fn carriers(model: &RobotModel) -> Vec<(usize, Isometry3<f64>)> {
    let links = model.links();
    let mut carrier: Vec<(usize, Isometry3<f64>)> = (0..links.len())
        .map(|i| (i, Isometry3::identity()))
        .collect();
    let has_children = |l: usize| model.joints().iter().any(|j| j.parent == l);
    for j in model.joints() {
        if j.kind == JointKind::Fixed && links[j.child].mass == 0.0 && !has_children(j.child) {
            carrier[j.child] = (j.parent, j.origin);
        }
    }
    carrier
}

/// A URDF shape as a rapier shape and its pose in the URDF geometry's frame.
fn shape(s: &Shape) -> (SharedShape, Isometry3<f64>) {
    let none = Isometry3::identity();
    match *s {
        Shape::Box { half_extents: h } => {
            (SharedShape::cuboid(real(h.x), real(h.y), real(h.z)), none)
        }
        // rapier's cylinder is along its y axis, the URDF's along z.
        Shape::Cylinder { radius, length } => (
            SharedShape::cylinder(real(length / 2.0), real(radius)),
            Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2),
        ),
        Shape::Capsule { radius, length } => (
            SharedShape::capsule_z(real(length / 2.0), real(radius)),
            none,
        ),
        Shape::Sphere { radius } => (SharedShape::ball(real(radius)), none),
    }
}

/// Inserts `model` (read from `source`) into `world` as one multibody, its base at
/// `world_T_base` and every joint at zero, with `friction` on every collider.
pub(super) fn insert(
    world: &mut PhysicsWorld,
    model: &RobotModel,
    source: &str,
    friction: f64,
    world_T_base: &Isometry3<f64>,
) -> Result<RobotBodies, SimError> {
    let links = model.links();
    let carrier = carriers(model);
    // Every link's pose with the joints at zero, parents before children.
    let mut pose = vec![*world_T_base; links.len()];
    for &l in model.order() {
        if let Some(j) = links[l].parent_joint.map(|j| &model.joints()[j]) {
            pose[l] = pose[j.parent] * j.origin;
        }
    }
    let mut handle: Vec<Option<RigidBodyHandle>> = vec![None; links.len()];
    let mut link_of_collider = HashMap::new();
    for (l, link) in links.iter().enumerate() {
        if carrier[l].0 != l {
            continue;
        }
        let mass = MassProperties::with_inertia_matrix(
            vector(&link.com),
            real(link.mass),
            Matrix::from_cols_array_2d(&link.inertia.map(real).into()),
        );
        let body = RigidBodyBuilder::dynamic()
            .can_sleep(false)
            .pose(to_pose(&pose[l]))
            .additional_mass_properties(mass);
        let body = world.bodies.insert(body);
        handle[l] = Some(body);
        // Its own shapes first, then those of the links folded into it.
        let folded = (0..links.len()).filter(|&c| c != l && carrier[c].0 == l);
        let owners = std::iter::once(l).chain(folded);
        for owner in owners {
            let offset = carrier[owner].1;
            for c in &links[owner].collisions {
                let (shape, local) = shape(&c.shape);
                let collider = ColliderBuilder::new(shape)
                    .density(0.0)
                    .friction(real(friction))
                    .position(to_pose(&(offset * c.origin * local)));
                let c = world
                    .colliders
                    .insert_with_parent(collider, body, &mut world.bodies);
                link_of_collider.insert(c, owner);
            }
        }
    }
    for &l in model.order() {
        let Some(j) = links[l].parent_joint.map(|j| &model.joints()[j]) else {
            continue;
        };
        let (Some(parent), Some(child)) = (handle[j.parent], handle[j.child]) else {
            continue;
        };
        let joint = match j.kind {
            JointKind::Revolute { axis, range, .. } => {
                let basis = GenericJoint::complete_ang_frame(vector(&axis));
                let basis = Pose::from_rotation(basis);
                GenericJointBuilder::new(JointAxesMask::LOCKED_REVOLUTE_AXES)
                    .local_frame1(to_pose(&j.origin) * basis)
                    .local_frame2(basis)
                    .limits(JointAxis::AngX, [real(range[0]), real(range[1])])
            }
            JointKind::Fixed => GenericJointBuilder::new(JointAxesMask::LOCKED_FIXED_AXES)
                .local_frame1(to_pose(&j.origin))
                .local_frame2(Pose::IDENTITY),
        };
        let joint = joint.contacts_enabled(false).build();
        if let Some(h) = world.multibody_joints.insert(parent, child, joint, false)
            && let Some((multibody, _)) = world.multibody_joints.get_mut(h)
        {
            multibody.set_self_contacts_enabled(false);
        }
    }
    let bodies = carrier
        .iter()
        .enumerate()
        .map(|(l, &(c, _))| {
            handle[c].ok_or_else(|| SimError::MissingLink {
                source_name: source.into(),
                link: links[l].name.clone(),
            })
        })
        .collect::<Result<_, _>>()?;
    Ok(RobotBodies {
        bodies,
        offsets: carrier.iter().map(|&(_, o)| o).collect(),
        link_of_collider,
    })
}
