//! Which joints and links make each leg of a biped.

use super::{Kinematics, RobotError, RobotModel, Shape};
use crate::gait::Foot;
use nalgebra::Vector3;

/// One leg: its degrees of freedom and its foot.
#[derive(Debug, Clone, PartialEq)]
pub struct LegLayout {
    /// Degrees of freedom of the leg, hip to knee.
    pub dofs: Vec<usize>,
    /// The foot link.
    pub foot_link: usize,
    /// Links whose weight the leg carries when it swings.
    pub links: Vec<usize>,
}

/// Both legs, and the contact geometry of the feet.
#[derive(Debug, Clone, PartialEq)]
pub struct BipedLayout {
    /// Left leg.
    pub left: LegLayout,
    /// Right leg.
    pub right: LegLayout,
    /// Radius of the foot sphere: the contact point lies this far below the foot frame [m].
    pub foot_radius: f64,
}

impl BipedLayout {
    /// Bolt's layout: `FL_*` is the left leg, `FR_*` the right, feet `FL_FOOT` and `FR_FOOT`,
    /// each a sphere whose radius is read from the URDF (both the same).
    pub fn bolt(model: &RobotModel, source: &str) -> Result<Self, RobotError> {
        let leg = |prefix: &str| -> Result<LegLayout, RobotError> {
            let missing = |element: String| RobotError::Element {
                file: source.into(),
                element,
                message: "is missing: a Bolt leg needs HAA, HFE, KFE and FOOT".into(),
            };
            let dofs = ["HAA", "HFE", "KFE"]
                .iter()
                .map(|j| {
                    let name = format!("{prefix}_{j}");
                    model
                        .dof_index(&name)
                        .ok_or_else(|| missing(format!("joint \"{name}\"")))
                })
                .collect::<Result<Vec<_>, _>>()?;
            let foot_name = format!("{prefix}_FOOT");
            let foot_link = model
                .link_index(&foot_name)
                .ok_or_else(|| missing(format!("link \"{foot_name}\"")))?;
            let hip = model.dof_joint_index(dofs[0]);
            let links = (0..model.links().len())
                .filter(|&l| model.is_ancestor(hip, l))
                .collect();
            Ok(LegLayout {
                dofs,
                foot_link,
                links,
            })
        };
        let (left, right) = (leg("FL")?, leg("FR")?);
        let radius = |l: &LegLayout| {
            let link = &model.links()[l.foot_link];
            link.visuals
                .iter()
                .find_map(|v| match v.shape {
                    Shape::Sphere { radius } => Some(radius),
                    _ => None,
                })
                .ok_or_else(|| RobotError::Element {
                    file: source.into(),
                    element: format!("link \"{}\"", link.name),
                    message: "has no sphere: a point foot is a sphere".into(),
                })
        };
        let (r_left, r_right) = (radius(&left)?, radius(&right)?);
        if (r_left - r_right).abs() > 1e-12 {
            return Err(RobotError::Element {
                file: source.into(),
                element: "the feet".into(),
                message: format!("differ: radius {r_left} m left, {r_right} m right"),
            });
        }
        Ok(Self {
            left,
            right,
            foot_radius: r_left,
        })
    }

    /// The leg of a foot.
    pub fn leg(&self, foot: Foot) -> &LegLayout {
        match foot {
            Foot::Left => &self.left,
            Foot::Right => &self.right,
        }
    }

    /// The foot frame of `foot`: its sphere's centre, world frame [m].
    pub(crate) fn foot_frame(&self, kin: &Kinematics, foot: Foot) -> Vector3<f64> {
        kin.pose(self.leg(foot).foot_link).translation.vector
    }

    /// The contact point of `foot`: its sphere's lowest point, world frame [m].
    pub(crate) fn foot_contact(&self, kin: &Kinematics, foot: Foot) -> Vector3<f64> {
        self.foot_frame(kin, foot) - Vector3::new(0.0, 0.0, self.foot_radius)
    }
}

impl BipedLayout {
    /// Newton steps on the foot Jacobians, `iterations` of them from `state.q`: joint angles
    /// that put each foot frame at its target (world frame), the base where `state` has it.
    /// Each step is clamped to 0.2 rad per joint. Returns the largest distance left [m].
    pub fn place_feet(
        &self,
        model: &RobotModel,
        kin: &mut Kinematics,
        state: &mut super::RobotState,
        targets: &[(Foot, Vector3<f64>)],
        iterations: usize,
    ) -> f64 {
        let mut cols = [Vector3::zeros(); super::MAX_DOFS];
        let cols = &mut cols[..model.dof_count()];
        for _ in 0..iterations {
            kin.update(model, state);
            for &(foot, target) in targets {
                let leg = self.leg(foot);
                let p = kin.pose(leg.foot_link).translation.vector;
                kin.point_jacobian(model, leg.foot_link, &p, cols);
                let j = nalgebra::Matrix3::from_columns(&[
                    cols[leg.dofs[0]],
                    cols[leg.dofs[1]],
                    cols[leg.dofs[2]],
                ]);
                if let Some(dq) = j.lu().solve(&(target - p)) {
                    for (k, &d) in leg.dofs.iter().enumerate() {
                        state.q[d] += dq[k].clamp(-0.2, 0.2);
                    }
                }
            }
        }
        kin.update(model, state);
        targets
            .iter()
            .map(|&(foot, target)| {
                (kin.pose(self.leg(foot).foot_link).translation.vector - target).norm()
            })
            .fold(0.0, f64::max)
    }
}
