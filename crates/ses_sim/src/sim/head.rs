//! The head controller: the focus of attention (or the script) turned into joint targets
//! through the robot's kinematics ([`crate::gaze`]).

use nalgebra::{Isometry3, Point3};
use ses_core::Focus;
use ses_dome::unit_from_az_el;

use super::{FAR_M, HEAD_DEADBAND_RAD, Simulation};
use crate::robot::SimRobot;
use crate::scenario::HeadController;

impl Simulation {
    /// The head controller: with `controller = "follow"`, every head turns toward the focus
    /// of attention (within its joints' limits and velocities), as a direction seen from the
    /// SES frame's origin. See [`Simulation::on_focus_at`] for a focus at a known range.
    pub fn on_focus(&mut self, focus: Option<&Focus>) {
        self.on_focus_at(focus, None);
    }

    /// As [`Simulation::on_focus`], for a focus whose events put it `range_m` from the SES
    /// frame's origin: each head aims from its pan joint at that point, so a head mounted far
    /// from the origin (Robonaut's, 0.8 m above its chest) looks at the thing, not parallel to
    /// the direction in which the chest sees it.
    pub fn on_focus_at(&mut self, focus: Option<&Focus>, range_m: Option<f64>) {
        let (Some(robot), Some(focus)) = (&mut self.robot, focus) else { return };
        if self.head.controller != HeadController::Follow {
            return;
        }
        let range = range_m.filter(|r| r.is_finite() && *r > 0.0).unwrap_or(FAR_M);
        let target = Point3::from(unit_from_az_el(focus.az_deg, focus.el_deg) * range);
        Self::aim(robot, &self.chains, &self.ses_frame, &self.link_from_ses, &target);
    }

    /// Commands every head chain so that its camera's optical axis points at `target` (a point
    /// in the SES frame), solved through the robot's kinematics from where the joints are.
    pub(super) fn aim(
        robot: &mut SimRobot,
        chains: &[crate::gaze::HeadChain],
        ses_frame: &str,
        link_from_ses: &Isometry3<f64>,
        target: &Point3<f64>,
    ) {
        let Ok(base_from_ses) = robot.frame_pose(ses_frame, link_from_ses) else { return };
        let target = base_from_ses * target;
        // From the current targets of the head joints (where the head is going), the other
        // joints where they are.
        let mut q = robot.joint_positions().to_vec();
        let targets = robot.joint_targets();
        for chain in chains {
            for &j in &chain.joints {
                q[j] = targets[j];
            }
        }
        let solution = crate::gaze::solve(chains, robot.model(), &q, &target);
        // A deadband: sub-degree changes (a focus whose events' ranges vary) would keep a
        // dynamic robot awake, re-solving its whole multibody every step.
        let unchanged = solution.iter().all(|&(j, goal)| (targets[j] - goal).abs() < HEAD_DEADBAND_RAD);
        if unchanged {
            return;
        }
        for &(j, goal) in &solution {
            // The chains hold moving joints only; a goal the solver could not make finite
            // leaves that joint's target as it was.
            robot.set_joint_target_at(j, goal).ok();
        }
    }
}
