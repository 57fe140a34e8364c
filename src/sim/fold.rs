//! The URDF rapier is given: every massless leaf link on a fixed joint (Bolt's feet) folded into
//! its parent, its collision shapes moved there. Such a link is one more body in rapier's
//! multibody (its mass matrix, Coriolis terms and kinematics are per link, every step) and
//! changes nothing physically: it carries no mass and moves with its parent.

use crate::robot::{JointKind, RobotModel, urdf_pose};
use nalgebra::Isometry3;

/// The folded URDF and where each model link ended up.
pub(super) struct Folded {
    /// The URDF for rapier.
    pub urdf: urdf_rs::Robot,
    /// Per model link: the model link whose body carries it (itself unless folded) and its pose
    /// in that link's frame.
    pub carrier: Vec<(usize, Isometry3<f64>)>,
    /// Per model link that has a body: the model link each of its URDF collision elements came
    /// from, in the folded URDF's order.
    pub collision_owner: Vec<Vec<usize>>,
}

fn pose(i: &Isometry3<f64>) -> urdf_rs::Pose {
    let t = i.translation.vector;
    let (r, p, y) = i.rotation.euler_angles();
    urdf_rs::Pose {
        xyz: urdf_rs::Vec3([t.x, t.y, t.z]),
        rpy: urdf_rs::Vec3([r, p, y]),
    }
}

/// Folds the massless fixed leaves of `urdf`, whose model is `model`.
pub(super) fn fold(model: &RobotModel, urdf: &urdf_rs::Robot) -> Folded {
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
    let mut folded = urdf.clone();
    let mut collision_owner: Vec<Vec<usize>> = links
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let n = urdf
                .links
                .iter()
                .find(|u| u.name == l.name)
                .map_or(0, |u| u.collision.len());
            vec![i; n]
        })
        .collect();
    for child in 0..carrier.len() {
        let (parent, origin) = carrier[child];
        if parent == child {
            continue;
        }
        let name = &links[child].name;
        let leaf = folded.links.iter().position(|u| &u.name == name);
        let owner = folded
            .links
            .iter()
            .position(|u| u.name == links[parent].name);
        let (Some(k), Some(_)) = (leaf, owner) else {
            // Not in the URDF as the model has it: left as it is.
            carrier[child] = (child, Isometry3::identity());
            continue;
        };
        let leaf = folded.links.remove(k);
        folded.joints.retain(|j| &j.child.link != name);
        if let Some(owner) = folded
            .links
            .iter_mut()
            .find(|u| u.name == links[parent].name)
        {
            for mut c in leaf.collision {
                c.origin = pose(&(origin * urdf_pose(&c.origin)));
                owner.collision.push(c);
                collision_owner[parent].push(child);
            }
        }
        collision_owner[child].clear();
    }
    Folded {
        urdf: folded,
        carrier,
        collision_owner,
    }
}
