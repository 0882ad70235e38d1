//! Gaze control through the robot's own kinematics: the head's joints (any number, a waist
//! included where listed) are solved so that a camera frame's optical axis points at the
//! focus of attention, using the joints' real axes, limits and the chain between them.
//!
//! A damped least-squares solve on the pointing error (the rotation that takes the optical
//! axis onto the direction to the target), with a numerical Jacobian of the chain's forward
//! kinematics: a few joints and tens of iterations, run when the focus moves, not every step.

use crate::scenario::FieldError;
use nalgebra::{DMatrix, DVector, Isometry3, Point3, UnitQuaternion, Vector3};

use crate::robot::{JointKind, RobotModel};
use crate::scenario::{HeadSpec, OpticalAxis, SpmSpec};

/// One head: the joints that turn it and the camera frame they aim.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct HeadChain {
    /// Indices of the chain's joints in the robot model, from the SES frame outwards.
    pub joints: Vec<usize>,
    /// The link the camera frame is on.
    pub camera_link: usize,
    /// The camera frame in that link, turned so that its +x is the optical axis.
    pub link_from_camera: Isometry3<f64>,
}

/// The optical axis `axis` of a frame as the +x of a frame turned within it.
fn axis_to_x(axis: OpticalAxis) -> Isometry3<f64> {
    match axis {
        OpticalAxis::X => Isometry3::identity(),
        // REP-103 `_optical` frames look along +z: x of the turned frame = z of the link.
        OpticalAxis::Z => Isometry3::from_parts(
            nalgebra::Translation3::identity(),
            UnitQuaternion::from_axis_angle(&Vector3::y_axis(), -std::f64::consts::FRAC_PI_2),
        ),
    }
}

/// Whether `joint` moves `link` (the link is its child or a descendant of it).
fn moves(model: &RobotModel, joint: usize, link: usize) -> bool {
    let mut here = link;
    while let Some(j) = model.links()[here].parent_joint {
        if j == joint {
            return true;
        }
        here = model.joints()[j].parent_link;
    }
    false
}

/// The head chains of a `[robot.head]`, checked against the model: `[[robot.head.chain]]`
/// entries, then one chain per `pan`/`tilt` pair. A chain's camera is its `camera` link (with
/// `optical_axis`), else the first SPM that holds the gaze (or, failing that, any SPM) mounted on
/// a link the chain moves (its mount's +x, as it senses), else the last joint's child link.
///
/// # Errors
/// A [`FieldError`]: an unknown joint or link, a joint that cannot turn (fixed, prismatic),
/// a joint that does not move the camera.
pub(crate) fn chains(model: &RobotModel, head: &HeadSpec, spms: &[SpmSpec]) -> Result<Vec<HeadChain>, FieldError> {
    // (field of the joints, field of the camera, joints, camera link, optical axis, camera
    // frame in the camera link)
    type Spec = (Vec<String>, String, Vec<String>, Option<String>, OpticalAxis, Isometry3<f64>);
    let mut specs: Vec<Spec> = Vec::new();
    for (i, c) in head.chain.iter().enumerate() {
        let has_frame = c.camera_offset != [0.0; 3] || c.camera_rpy != [0.0; 3] || c.optical_axis.is_some();
        if c.camera.is_none() && has_frame {
            return Err(FieldError::new(
                format!("robot.head.chain[{i}].camera"),
                "is not given, but camera_offset, camera_rpy or optical_axis is: they place a camera frame in the `camera` link, so name it",
            ));
        }
        let extra = crate::sim::iso_from(&c.camera_offset, &c.camera_rpy);
        let field = format!("robot.head.chain[{i}]");
        specs.push((
            c.joints.iter().map(|_| format!("{field}.joints")).collect(),
            format!("{field}.camera"),
            c.joints.clone(),
            c.camera.clone(),
            c.optical_axis.unwrap_or(head.optical_axis),
            extra,
        ));
    }
    if head.pan.len() != head.tilt.len() {
        return Err(FieldError::new(
            "robot.head.tilt",
            format!("{} pan joints and {} tilt joints: expected one tilt per pan", head.pan.len(), head.tilt.len()),
        ));
    }
    if !head.camera.is_empty() && head.camera.len() != head.pan.len() {
        return Err(FieldError::new(
            "robot.head.camera",
            format!(
                "{} cameras for {} pan/tilt pairs: expected one per pair, or none",
                head.camera.len(),
                head.pan.len()
            ),
        ));
    }
    for (i, (pan, tilt)) in head.pan.iter().zip(&head.tilt).enumerate() {
        specs.push((
            vec![format!("robot.head.pan[{i}]"), format!("robot.head.tilt[{i}]")],
            format!("robot.head.camera[{i}]"),
            vec![pan.clone(), tilt.clone()],
            head.camera.get(i).cloned(),
            head.optical_axis,
            Isometry3::identity(),
        ));
    }
    let mut out = Vec::with_capacity(specs.len());
    for (fields, camera_field, names, camera, axis, extra) in specs {
        if names.is_empty() {
            let field = camera_field.trim_end_matches(".camera");
            return Err(FieldError::new(format!("{field}.joints"), "is empty: expected the joints that turn the head"));
        }
        let mut joints = Vec::with_capacity(names.len());
        for (name, field) in names.iter().zip(&fields) {
            let j = model.joint_index(name).map_err(|e| FieldError::new(field.clone(), e.to_string()))?;
            let kind = model.joints()[j].kind;
            if !matches!(kind, JointKind::Revolute | JointKind::Continuous) {
                return Err(FieldError::new(
                    field.clone(),
                    format!("joint `{name}` is {kind:?}: expected a revolute or continuous joint that turns the head"),
                ));
            }
            joints.push(j);
        }
        // The most distal joint: the one whose child every other joint of the chain moves.
        let distal = joints.iter().copied().find(|&j| {
            let child = model.joints()[j].child_link;
            joints.iter().all(|&k| k == j || moves(model, k, child))
        });
        let Some(last) = distal else {
            return Err(FieldError::new(
                fields[0].clone(),
                format!("joints {names:?} are not on one chain from the SES frame outwards: each must carry the next"),
            ));
        };
        let (camera_link, link_from_camera) = match &camera {
            Some(link) => {
                let l = model.link_index(link).map_err(|e| FieldError::new(camera_field.clone(), e.to_string()))?;
                (l, extra * axis_to_x(axis))
            }
            None => {
                let mounted = |s: &&SpmSpec| model.link_index(&s.link).is_ok_and(|l| moves(model, last, l));
                let spm = spms.iter().filter(|s| s.needs_gaze).find(mounted).or_else(|| spms.iter().find(mounted));
                match spm {
                    Some(s) => (
                        model.link_index(&s.link).map_err(|e| FieldError::new(camera_field.clone(), e.to_string()))?,
                        crate::sim::iso_from(&s.offset, &s.rpy),
                    ),
                    None => (model.joints()[last].child_link, extra * axis_to_x(axis)),
                }
            }
        };
        for ((&j, name), field) in joints.iter().zip(&names).zip(&fields) {
            if !moves(model, j, camera_link) {
                return Err(FieldError::new(
                    field.clone(),
                    format!(
                        "joint `{name}` does not move the camera link `{}`: list joints on the way from the SES frame to the camera",
                        model.links()[camera_link].name
                    ),
                ));
            }
        }
        out.push(HeadChain { joints, camera_link, link_from_camera });
    }
    Ok(out)
}

/// The rotation vector that turns unit `a` onto unit `d` (its length the angle, radians).
fn pointing_error(a: &Vector3<f64>, d: &Vector3<f64>) -> Vector3<f64> {
    let cross = a.cross(d);
    let sin = cross.norm();
    let cos = a.dot(d);
    let angle = sin.atan2(cos);
    if sin > 1e-12 {
        cross * (angle / sin)
    } else if cos > 0.0 {
        Vector3::zeros()
    } else {
        // Exactly behind: any perpendicular axis; half a turn.
        let other = if a.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
        a.cross(&other).normalize() * std::f64::consts::PI
    }
}

/// Positions of every chain's joints that point each camera's optical axis at `target` (base
/// frame), within the joints' limits, starting from `q` (every joint's position; joints in
/// no chain stay where they are). Chains that share joints (two eyes on one neck, two heads on
/// one waist) are solved together, as one least-squares problem over all their errors. The
/// best reachable pointing when the target is out of reach. Returns `(joint, position)`.
pub(crate) fn solve(chains: &[HeadChain], model: &RobotModel, q: &[f64], target: &Point3<f64>) -> Vec<(usize, f64)> {
    const ITERATIONS: usize = 40;
    const STEP_RAD: f64 = 1e-6;
    const DAMPING: f64 = 0.05;
    const TOLERANCE_RAD: f64 = 1e-5;
    let mut joints: Vec<usize> = chains.iter().flat_map(|c| c.joints.iter().copied()).collect();
    joints.sort_unstable();
    joints.dedup();
    let mut x = q.to_vec();
    for &j in &joints {
        x[j] = model.joints()[j].clamp(x[j]);
    }
    let (m, n) = (3 * chains.len(), joints.len());
    if m == 0 || n == 0 {
        return Vec::new();
    }
    let errors = |x: &[f64]| -> DVector<f64> {
        DVector::from_iterator(
            m,
            chains.iter().flat_map(|c| {
                let e = c.error(model, x, target);
                [e.x, e.y, e.z]
            }),
        )
    };
    for _ in 0..ITERATIONS {
        let e = errors(&x);
        if chains.iter().enumerate().all(|(i, _)| e.rows(3 * i, 3).norm() < TOLERANCE_RAD) {
            break;
        }
        let mut jacobian = DMatrix::<f64>::zeros(m, n);
        for (col, &j) in joints.iter().enumerate() {
            let saved = x[j];
            x[j] = saved + STEP_RAD;
            let moved = errors(&x);
            x[j] = saved;
            jacobian.set_column(col, &((moved - &e) / STEP_RAD));
        }
        // dq = -J^T (J J^T + lambda^2 I)^-1 e
        let jjt = &jacobian * jacobian.transpose() + DMatrix::<f64>::identity(m, m) * (DAMPING * DAMPING);
        let Some(inverse) = jjt.try_inverse() else { break };
        let step: DVector<f64> = -(jacobian.transpose() * (inverse * &e));
        let mut largest = 0.0_f64;
        for (col, &j) in joints.iter().enumerate() {
            // At most a quarter turn an iteration: far targets converge without overshoot.
            let delta = step[col].clamp(-std::f64::consts::FRAC_PI_4, std::f64::consts::FRAC_PI_4);
            let next = model.joints()[j].clamp(x[j] + delta);
            largest = largest.max((next - x[j]).abs());
            x[j] = next;
        }
        if largest < 1e-9 {
            break;
        }
    }
    joints.iter().map(|&j| (j, x[j])).collect()
}

/// Whether any chain's joints move link `link` (the SES frame must not turn with the head).
pub(crate) fn moved_by_chains(chains: &[HeadChain], model: &RobotModel, link: usize) -> Option<usize> {
    chains.iter().flat_map(|c| c.joints.iter().copied()).find(|&j| moves(model, j, link))
}

impl HeadChain {
    /// The camera frame in the base frame for joint positions `q` (every joint of the model).
    fn camera(&self, model: &RobotModel, q: &[f64]) -> Isometry3<f64> {
        model.base_from_link(q, self.camera_link) * self.link_from_camera
    }

    fn error(&self, model: &RobotModel, q: &[f64], target: &Point3<f64>) -> Vector3<f64> {
        let camera = self.camera(model, q);
        let axis = camera.rotation * Vector3::x();
        let to_target = target.coords - camera.translation.vector;
        let norm = to_target.norm();
        if norm < 1e-9 {
            return Vector3::zeros();
        }
        pointing_error(&axis, &(to_target / norm))
    }

    /// The angle between the camera's optical axis and the direction to `target` (base
    /// frame) at joint positions `q`, degrees.
    pub(crate) fn pointing_error_deg(&self, model: &RobotModel, q: &[f64], target: &Point3<f64>) -> f64 {
        self.error(model, q, target).norm().to_degrees()
    }
}
