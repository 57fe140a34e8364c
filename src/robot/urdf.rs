//! Reading a URDF into a [`RobotModel`], with errors that name the file and the element.

use super::model::{Collision, JointKind, JointModel, LinkModel, RobotModel, Shape, Visual};
use nalgebra::{Isometry3, Matrix3, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// A URDF that cannot be used, naming the file and the element.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RobotError {
    /// The file could not be read.
    #[error("cannot read URDF `{file}`: {message}")]
    Io {
        /// The file.
        file: String,
        /// What went wrong.
        message: String,
    },
    /// The text is not valid URDF XML.
    #[error("URDF `{file}` does not parse: {message}")]
    Parse {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// An element is invalid or unsupported.
    #[error("URDF `{file}`, {element}: {message}")]
    Element {
        /// The file.
        file: String,
        /// The element, e.g. `joint "FL_HAA"`.
        element: String,
        /// What is wrong with it.
        message: String,
    },
}

/// The text of a URDF file and the name it goes by in errors.
pub(super) fn read_urdf(path: &Path) -> Result<(String, String), RobotError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| RobotError::Io {
        file: file.clone(),
        message: e.to_string(),
    })?;
    Ok((text, file))
}

/// A URDF `<origin>` as an isometry (rpy: fixed-axis roll, pitch, yaw).
pub(crate) fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

fn finite(values: &[f64]) -> bool {
    values.iter().all(|v| v.is_finite())
}

impl RobotModel {
    /// Reads a URDF file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Self, RobotError> {
        let path = path.as_ref();
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| RobotError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        Self::from_urdf_str(&text, &file)
    }

    /// Parses URDF text; `file` names it in errors.
    pub fn from_urdf_str(text: &str, file: &str) -> Result<Self, RobotError> {
        let robot = urdf_rs::read_from_string(text).map_err(|e| RobotError::Parse {
            file: file.into(),
            message: e.to_string(),
        })?;
        Self::from_urdf(&robot, file)
    }

    /// Builds the model from a parsed URDF: revolute, continuous and fixed joints, one root.
    // Over 80 lines by design: one check per URDF rule, each with the error that names the
    // element, in the order a reader of the file meets them.
    pub(crate) fn from_urdf(robot: &urdf_rs::Robot, file: &str) -> Result<Self, RobotError> {
        let err = |element: String, message: String| RobotError::Element {
            file: file.into(),
            element,
            message,
        };
        if robot.links.is_empty() {
            return Err(err("robot".into(), "has no <link>".into()));
        }
        let mut index = HashMap::new();
        for (i, l) in robot.links.iter().enumerate() {
            if index.insert(l.name.as_str(), i).is_some() {
                return Err(err(
                    format!("link \"{}\"", l.name),
                    "is defined twice".into(),
                ));
            }
        }
        let colors: HashMap<&str, [f32; 4]> = robot
            .materials
            .iter()
            .filter_map(|m| {
                let c = m.color.as_ref()?.rgba.0;
                Some((m.name.as_str(), c.map(|v| v as f32)))
            })
            .collect();
        let mut links = robot
            .links
            .iter()
            .map(|l| link_model(l, &colors, file))
            .collect::<Result<Vec<_>, _>>()?;
        let mut joints = Vec::with_capacity(robot.joints.len());
        for j in &robot.joints {
            let element = format!("joint \"{}\"", j.name);
            let parent = *index.get(j.parent.link.as_str()).ok_or_else(|| {
                err(
                    element.clone(),
                    format!("parent link \"{}\" does not exist", j.parent.link),
                )
            })?;
            let child = *index.get(j.child.link.as_str()).ok_or_else(|| {
                err(
                    element.clone(),
                    format!("child link \"{}\" does not exist", j.child.link),
                )
            })?;
            if links[child].parent_joint.is_some() {
                return Err(err(
                    element,
                    format!("link \"{}\" already has a parent joint", j.child.link),
                ));
            }
            if !finite(&j.origin.xyz.0) || !finite(&j.origin.rpy.0) {
                return Err(err(element, "<origin> has a non-finite value".into()));
            }
            let kind = joint_kind(j).map_err(|message| err(element, message))?;
            links[child].parent_joint = Some(joints.len());
            joints.push(JointModel {
                name: j.name.clone(),
                kind,
                parent,
                child,
                origin: pose(&j.origin),
                dof: None,
            });
        }
        let roots: Vec<_> = links
            .iter()
            .enumerate()
            .filter(|(_, l)| l.parent_joint.is_none())
            .map(|(i, _)| i)
            .collect();
        if roots.len() != 1 {
            let names: Vec<_> = roots.iter().map(|&i| links[i].name.as_str()).collect();
            return Err(err(
                "robot".into(),
                format!("needs exactly one root link, found {names:?}"),
            ));
        }
        RobotModel::assemble(robot.name.clone(), links, joints, roots[0])
            .map_err(|(element, message)| err(element, message))
    }
}

/// The model of one `<link>`: mass, CoM, inertia about the CoM in link axes, its visuals and
/// its collision shapes.
fn link_model(
    l: &urdf_rs::Link,
    colors: &HashMap<&str, [f32; 4]>,
    file: &str,
) -> Result<LinkModel, RobotError> {
    let element = format!("link \"{}\"", l.name);
    let err = |message: String| RobotError::Element {
        file: file.into(),
        element: element.clone(),
        message,
    };
    let i = &l.inertial;
    let inertia = Matrix3::new(
        i.inertia.ixx,
        i.inertia.ixy,
        i.inertia.ixz,
        i.inertia.ixy,
        i.inertia.iyy,
        i.inertia.iyz,
        i.inertia.ixz,
        i.inertia.iyz,
        i.inertia.izz,
    );
    if !finite(&[i.mass.value]) || i.mass.value < 0.0 {
        return Err(err(format!(
            "mass {} is not a non-negative number",
            i.mass.value
        )));
    }
    if !finite(inertia.as_slice()) || !finite(&i.origin.xyz.0) || !finite(&i.origin.rpy.0) {
        return Err(err("<inertial> has a non-finite value".into()));
    }
    let frame = pose(&i.origin);
    let visuals = l
        .visual
        .iter()
        .map(|v| visual(v, colors).map_err(err))
        .collect::<Result<Vec<_>, _>>()?;
    let collisions = l
        .collision
        .iter()
        .map(|c| {
            Ok(Collision {
                shape: shape(&c.geometry).map_err(err)?,
                origin: pose(&c.origin),
            })
        })
        .collect::<Result<Vec<_>, RobotError>>()?;
    Ok(LinkModel {
        name: l.name.clone(),
        mass: i.mass.value,
        com: frame.translation.vector,
        // Inertia about the CoM, in link axes.
        inertia: frame.rotation.to_rotation_matrix()
            * inertia
            * frame.rotation.to_rotation_matrix().transpose(),
        parent_joint: None,
        visuals,
        collisions,
    })
}

/// One `<visual>`: its shape, pose and colour (its own, its named material's, or grey).
fn visual(v: &urdf_rs::Visual, colors: &HashMap<&str, [f32; 4]>) -> Result<Visual, String> {
    let shape = shape(&v.geometry)?;
    let rgba = v
        .material
        .as_ref()
        .and_then(|m| {
            m.color
                .as_ref()
                .map(|c| c.rgba.0.map(|x| x as f32))
                .or_else(|| colors.get(m.name.as_str()).copied())
        })
        .unwrap_or([0.7, 0.7, 0.7, 1.0]);
    Ok(Visual {
        shape,
        origin: pose(&v.origin),
        rgba,
    })
}

/// A URDF geometry as a primitive shape; meshes are refused.
fn shape(geometry: &urdf_rs::Geometry) -> Result<Shape, String> {
    Ok(match geometry {
        urdf_rs::Geometry::Box { size } => Shape::Box {
            half_extents: Vector3::from(size.0) * 0.5,
        },
        urdf_rs::Geometry::Cylinder { radius, length } => Shape::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Shape::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => Shape::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, .. } => {
            return Err(format!(
                "mesh `{filename}` is not supported: use boxes, cylinders, capsules or spheres"
            ));
        }
    })
}

/// A `<joint>`'s kind: revolute (with its effort limit and range) or continuous, or fixed.
fn joint_kind(j: &urdf_rs::Joint) -> Result<JointKind, String> {
    let kind = match j.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
            let axis = Vector3::from(j.axis.xyz.0);
            if !finite(axis.as_slice()) || axis.norm() < 1e-9 {
                return Err("<axis> must be a non-zero vector".into());
            }
            let limited = j.joint_type == urdf_rs::JointType::Revolute;
            JointKind::Revolute {
                axis: axis.normalize(),
                effort_limit: if limited && j.limit.effort > 0.0 {
                    j.limit.effort
                } else {
                    f64::INFINITY
                },
                range: if limited {
                    [j.limit.lower, j.limit.upper]
                } else {
                    [f64::NEG_INFINITY, f64::INFINITY]
                },
            }
        }
        urdf_rs::JointType::Fixed => JointKind::Fixed,
        ref other => {
            return Err(format!(
                "type {other:?} is not supported: use revolute, continuous or fixed"
            ));
        }
    };
    Ok(kind)
}
