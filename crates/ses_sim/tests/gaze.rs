//! Gaze control through the robot's kinematics, any SES frame, and the robot's pose in the
//! world: the head's camera points at the focus whatever the joints' axes and signs, and every
//! sensor reports true directions in the SES frame wherever that frame and the robot are.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::{Path, PathBuf};

use nalgebra::{Point3, Vector3};
use ses_core::{Dome, Focus};
use ses_dome::{az_el_from_unit, unit_from_az_el};
use ses_sim::scenario::Scenario;
use ses_sim::sim::Simulation;

fn repo() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// A focus at a direction (the node is irrelevant to the head controller).
fn focus(az: f64, el: f64) -> Focus {
    let dome = Dome::new(4).unwrap();
    Focus { t: 0.0, node: dome.node_id(0).unwrap(), az_deg: az, el_deg: el, salience: 1.0, contributors: Vec::new() }
}

/// Steps `sim` for `secs` at its physics rate from `t0`; returns the end time.
fn run_for(sim: &mut Simulation, t0: f64, secs: f64) -> f64 {
    let dt = sim.timestep_secs();
    let steps = (secs / dt).round() as usize;
    let mut t = t0;
    for _ in 0..steps {
        t += dt;
        sim.step(t).unwrap();
        while sim.pop_release(t).is_some() {}
    }
    t
}

fn scenario(text: &str, dir: &Path) -> Scenario {
    Scenario::parse(text, &dir.join("test.toml")).unwrap()
}

/// ISAC's two pan-tilt heads aim their cameras at the focus within a degree, in kinematic
/// and dynamic mode, for directions inside the joints' reach.
#[test]
fn isacs_cameras_point_at_the_focus() {
    for mode in ["kinematic", "dynamic"] {
        let text = format!(
            r#"
[scenario]
name = "gaze"
duration = 10.0
[robot]
urdf = "robots/isac.urdf"
mode = "{mode}"
[robot.head]
pan = ["l_pan", "r_pan"]
tilt = ["l_tilt", "r_tilt"]
[[robot.spm]]
name = "left_camera"
sensor = "visual"
detects = "face"
link = "l_camera_link"
needs_gaze = true
[[robot.spm]]
name = "right_camera"
sensor = "visual"
detects = "face"
link = "r_camera_link"
needs_gaze = true
"#
        );
        let mut sim = Simulation::new(&scenario(&text, &repo()), 1).unwrap();
        let mut t = 0.0;
        for (az, el, range) in [(40.0, 10.0, Some(1.5)), (-35.0, -15.0, Some(2.0)), (10.0, 20.0, None)] {
            sim.on_focus_at(Some(&focus(az, el)), range);
            t = run_for(&mut sim, t, 3.0);
            let target = Point3::from(unit_from_az_el(az, el) * range.unwrap_or(1000.0));
            for (head, error) in sim.gaze_error_deg(&target).iter().enumerate() {
                assert!(*error < 1.0, "{mode}: head {head} points {error:.2} deg off ({az}, {el})");
            }
        }
    }
}

/// A humanoid built unlike ours: its root link faces backward (the SES frame turned by
/// `ses_frame_rpy` to face forward), the neck's yaw axis points down (positive yaw turns it
/// right), positive pitch looks down, and the camera is a REP-103 `_optical` frame (z
/// forward). A voice 45 deg to the left and 20 deg up still turns the camera onto it.
#[test]
fn a_backward_root_flipped_joints_and_an_optical_frame_still_aim() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = r#"<?xml version="1.0"?>
<robot name="backwards">
  <link name="pelvis">
    <inertial><mass value="10"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.2 0.3 0.2"/></geometry></collision>
  </link>
  <link name="torso">
    <inertial><mass value="8"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="0 0 0.2"/><geometry><box size="0.2 0.3 0.4"/></geometry></collision>
  </link>
  <joint name="waist" type="fixed"><parent link="pelvis"/><child link="torso"/><origin xyz="0 0 0.1"/></joint>
  <link name="neck">
    <inertial><mass value="0.5"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
  </link>
  <joint name="neck_yaw" type="revolute">
    <parent link="torso"/><child link="neck"/><origin xyz="0 0 0.45"/><axis xyz="0 0 -1"/>
    <limit lower="-1.5" upper="1.5" effort="20" velocity="3"/>
  </joint>
  <link name="head">
    <inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><origin xyz="-0.05 0 0.08"/><geometry><sphere radius="0.09"/></geometry></collision>
  </link>
  <joint name="head_pitch" type="revolute">
    <parent link="neck"/><child link="head"/><origin xyz="0 0 0.05"/><axis xyz="0 -1 0"/>
    <limit lower="-0.8" upper="0.8" effort="20" velocity="3"/>
  </joint>
  <link name="camera_optical"/>
  <joint name="camera_mount" type="fixed">
    <parent link="head"/><child link="camera_optical"/>
    <origin xyz="-0.12 0 0.08" rpy="-1.5707963267948966 0 1.5707963267948966"/>
  </joint>
</robot>
"#;
    // The head looks along the pelvis's -x: its optical frame (z forward, x right, y down)
    // turned so that z is -x of the pelvis.
    std::fs::write(dir.path().join("backwards.urdf"), urdf).unwrap();
    for mode in ["kinematic", "dynamic"] {
        let text = format!(
            r#"
[scenario]
name = "backwards"
duration = 10.0
[robot]
urdf = "backwards.urdf"
ses_frame = "pelvis"
ses_frame_rpy = [0.0, 0.0, 180.0]
mode = "{mode}"
[[robot.head.chain]]
joints = ["neck_yaw", "head_pitch"]
camera = "camera_optical"
optical_axis = "z"
"#
        );
        let mut sim = Simulation::new(&scenario(&text, dir.path()), 1).unwrap();
        let mut t = 0.0;
        for (az, el) in [(45.0, 20.0), (-30.0, -10.0)] {
            sim.on_focus_at(Some(&focus(az, el)), Some(2.0));
            t = run_for(&mut sim, t, 3.0);
            let target = Point3::from(unit_from_az_el(az, el) * 2.0);
            let errors = sim.gaze_error_deg(&target);
            assert_eq!(errors.len(), 1);
            assert!(errors[0] < 1.0, "{mode}: the camera points {:.2} deg off ({az}, {el})", errors[0]);
        }
    }
}

/// Head settings that cannot work are refused by field: an unknown joint, a fixed joint, a
/// joint that does not move the camera, a camera link that does not exist.
#[test]
fn bad_head_chains_are_named() {
    let base = r#"
[scenario]
name = "bad"
duration = 1.0
[robot]
urdf = "robots/isac.urdf"
"#;
    for (head, wanted) in [
        ("[[robot.head.chain]]\njoints = [\"l_pan\", \"no_such_joint\"]\n", "robot.head.chain[0].joints"),
        (
            "[[robot.head.chain]]\njoints = [\"l_pan\", \"l_tilt\"]\ncamera = \"r_camera_link\"\n",
            "does not move the camera",
        ),
        ("[[robot.head.chain]]\njoints = [\"l_tilt\"]\ncamera = \"nowhere\"\n", "robot.head.chain[0].camera"),
        ("[[robot.head.chain]]\njoints = []\n", "is empty"),
        ("[robot.head]\npan = [\"l_pan\"]\ntilt = [\"l_tilt\"]\ncamera = [\"a\", \"b\"]\n", "robot.head.camera"),
    ] {
        let text = format!("{base}{head}");
        let err = Simulation::new(&scenario(&text, &repo()), 1).err().unwrap().to_string();
        assert!(err.contains(wanted), "{head}: {err}");
    }
}

/// Every exteroceptive report of a run with the robot rotated and moved in the world
/// (`[robot.pose]`) and the SES frame on a link other than the root: the reported direction
/// is the true direction of the source from the SES frame, within the sensors' resolution.
#[test]
fn reports_are_true_in_any_ses_frame_and_any_robot_pose() {
    let cases = [
        ("base_link", "[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]"),
        ("l_palm_link", "[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]"),
        ("l_tilt_link", "[0.02, 0.0, 0.05]", "[0.0, 10.0, 30.0]", "[0.0, 0.0, 0.0]"),
        ("base_link", "[0.0, 0.0, 0.0]", "[0.0, 0.0, 0.0]", "[0.0, 0.0, 90.0]"),
        ("l_camera_link", "[0.0, 0.0, 0.0]", "[0.0, 0.0, 180.0]", "[5.0, -3.0, 35.0]"),
    ];
    for (frame, offset, rpy, pose_rpy) in cases {
        let text = format!(
            r#"
[scenario]
name = "frames"
duration = 2.0
[robot]
urdf = "robots/isac.urdf"
ses_frame = "{frame}"
ses_frame_offset = {offset}
ses_frame_rpy = {rpy}
pose = {{ position = [0.3, -0.2, 0.1], rpy = {pose_rpy} }}
[robot.head]
controller = "fixed"
[[robot.spm]]
name = "camera"
sensor = "visual"
detects = "object"
link = "l_camera_link"
resolution = 0.01
noise = 0.0
fov = 360.0
range = 20.0
[[robot.spm]]
name = "palm"
sensor = "hand"
detects = "object"
link = "l_palm_proximity_link"
resolution = 0.01
noise = 0.0
fov = 360.0
range = 20.0
[[source]]
name = "ahead"
kind = "box"
shape = {{ type = "sphere", radius = 0.1 }}
path = [{{ at = 0.0, position = [2.5, 0.4, 0.5] }}]
[[source]]
name = "left"
kind = "ball"
shape = {{ type = "sphere", radius = 0.1 }}
path = [{{ at = 0.0, position = [0.2, 2.0, 1.2] }}]
"#
        );
        let s = scenario(&text, &repo());
        let mut sim = Simulation::new(&s, 1).unwrap();
        let truth: std::collections::HashMap<String, Vector3<f64>> =
            sim.source_positions().into_iter().map(|(n, p)| (n.to_owned(), p)).collect();
        let dt = sim.timestep_secs();
        let mut t = 0.0;
        let mut checked = 0;
        while t < 1.0 {
            t += dt;
            sim.step(t).unwrap();
            while let Some((_, input)) = sim.pop_release(t) {
                let Some(source) = &input.source else { continue };
                let (az, el) = az_el_from_unit(&truth[source]);
                let reported = unit_from_az_el(input.az_deg, input.el_deg.unwrap());
                let angle = reported.angle(&unit_from_az_el(az, el)).to_degrees();
                assert!(
                    angle < 0.1,
                    "ses_frame {frame} {offset} {rpy}, pose {pose_rpy}: {} saw {source} at ({:.2}, {:.2}), truly ({az:.2}, {el:.2})",
                    input.spm,
                    input.az_deg,
                    input.el_deg.unwrap()
                );
                checked += 1;
            }
        }
        assert!(checked >= 10, "ses_frame {frame}, pose {pose_rpy}: only {checked} reports");
    }
}

/// A y-up model (its links stacked along +y) stands upright with `pose.rpy = [90, 0, 0]`: its
/// head is above its pelvis in the world, in both modes, and stays there under gravity.
#[test]
fn a_y_up_model_stands_upright_when_posed() {
    let dir = tempfile::tempdir().unwrap();
    let urdf = r#"<?xml version="1.0"?>
<robot name="y_up">
  <link name="pelvis">
    <inertial><mass value="10"/><inertia ixx="0.1" iyy="0.1" izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><box size="0.3 0.2 0.2"/></geometry></collision>
  </link>
  <link name="head">
    <inertial><mass value="2"/><inertia ixx="0.02" iyy="0.02" izz="0.02" ixy="0" ixz="0" iyz="0"/></inertial>
    <collision><geometry><sphere radius="0.1"/></geometry></collision>
  </link>
  <joint name="neck" type="revolute">
    <parent link="pelvis"/><child link="head"/><origin xyz="0 0.6 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="50" velocity="2"/>
  </joint>
</robot>
"#;
    std::fs::write(dir.path().join("y_up.urdf"), urdf).unwrap();
    for mode in ["kinematic", "dynamic"] {
        let text = format!(
            r#"
[scenario]
name = "y-up"
duration = 3.0
[robot]
urdf = "y_up.urdf"
ses_frame = "pelvis"
ses_frame_rpy = [-90.0, 0.0, 0.0]
pose = {{ position = [0.0, 0.0, 1.0], rpy = [90.0, 0.0, 0.0] }}
mode = "{mode}"
[robot.head]
controller = "fixed"
"#
        );
        let mut sim = Simulation::new(&scenario(&text, dir.path()), 1).unwrap();
        run_for(&mut sim, 0.0, 2.0);
        let world_from_ses = sim.world_from_ses();
        let height = |link: &str| {
            let (_, pose) = sim.link_poses().into_iter().find(|(n, _)| n == link).unwrap();
            (world_from_ses * pose).translation.z
        };
        let (pelvis, head) = (height("pelvis"), height("head"));
        assert!((pelvis - 1.0).abs() < 1e-6, "{mode}: the pelvis stands where posed, at {pelvis}");
        assert!(head > pelvis + 0.55, "{mode}: the head is {:.3} m above the pelvis, expected 0.6", head - pelvis);
        // The SES frame, turned back in the pelvis (whose y is up), has z up in the world.
        let up = world_from_ses.rotation * Vector3::z();
        assert!(up.z > 0.999, "{mode}: the SES frame's z is {up:?} in the world");
    }
}

/// Two eyes on one neck and waist: the chains share joints and are solved together, so each
/// camera points at the focus (solved one by one, the second would undo the first's waist).
/// The joints may be listed in any order, and the chain order does not matter.
#[test]
fn chains_that_share_joints_are_solved_together() {
    let dir = tempfile::tempdir().unwrap();
    let inertial =
        r#"<inertial><mass value="1"/><inertia ixx="0.01" iyy="0.01" izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial>"#;
    let urdf = format!(
        r#"<?xml version="1.0"?>
<robot name="two_eyes">
  <link name="pelvis">{inertial}</link>
  <link name="torso">{inertial}</link>
  <joint name="waist" type="revolute"><parent link="pelvis"/><child link="torso"/><origin xyz="0 0 0.2"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="50" velocity="2"/></joint>
  <link name="head">{inertial}</link>
  <joint name="neck" type="revolute"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.5"/>
    <axis xyz="0 -1 0"/><limit lower="-0.6" upper="0.6" effort="50" velocity="2"/></joint>
  <link name="l_eye">{inertial}</link>
  <joint name="l_eye_pan" type="revolute"><parent link="head"/><child link="l_eye"/><origin xyz="0.08 0.05 0.05"/>
    <axis xyz="0 0 1"/><limit lower="-0.5" upper="0.5" effort="5" velocity="4"/></joint>
  <link name="r_eye">{inertial}</link>
  <joint name="r_eye_pan" type="revolute"><parent link="head"/><child link="r_eye"/><origin xyz="0.08 -0.05 0.05"/>
    <axis xyz="0 0 1"/><limit lower="-0.5" upper="0.5" effort="5" velocity="4"/></joint>
</robot>
"#
    );
    std::fs::write(dir.path().join("two_eyes.urdf"), urdf).unwrap();
    let text = r#"
[scenario]
name = "two-eyes"
duration = 10.0
[robot]
urdf = "two_eyes.urdf"
ses_frame = "pelvis"
[[robot.head.chain]]
joints = ["l_eye_pan", "neck", "waist"]
camera = "l_eye"
[[robot.head.chain]]
joints = ["waist", "neck", "r_eye_pan"]
camera = "r_eye"
"#;
    let mut sim = Simulation::new(&scenario(text, dir.path()), 1).unwrap();
    let mut t = 0.0;
    for (az, el, range) in [(60.0, 15.0, 1.5), (-40.0, -10.0, 3.0)] {
        sim.on_focus_at(Some(&focus(az, el)), Some(range));
        t = run_for(&mut sim, t, 3.0);
        let target = Point3::from(unit_from_az_el(az, el) * range);
        let errors = sim.gaze_error_deg(&target);
        assert_eq!(errors.len(), 2);
        for (eye, error) in errors.iter().enumerate() {
            assert!(*error < 1.0, "eye {eye} points {error:.2} deg off ({az}, {el}, {range} m)");
        }
    }
}

/// Set-ups the controller cannot work with are refused at load, by field: joints that are not
/// one chain, a camera frame given without its camera link, an SES frame the head turns.
#[test]
fn head_set_ups_that_cannot_aim_are_refused() {
    let base = "[scenario]\nname = \"bad\"\nduration = 1.0\n[robot]\nurdf = \"robots/isac.urdf\"\n";
    for (extra, wanted) in [
        ("[[robot.head.chain]]\njoints = [\"l_pan\", \"r_tilt\"]\n", "not on one chain"),
        (
            "[[robot.head.chain]]\njoints = [\"l_pan\", \"l_tilt\"]\noptical_axis = \"z\"\n",
            "robot.head.chain[0].camera",
        ),
        ("ses_frame = \"l_camera_link\"\n[robot.head]\npan = [\"l_pan\"]\ntilt = [\"l_tilt\"]\n", "robot.ses_frame"),
        ("[robot.head]\npan = [\"l_pan\"]\ntilt = [\"nope\"]\n", "robot.head.tilt[0]"),
    ] {
        let text = format!("{base}{extra}");
        let err = Simulation::new(&scenario(&text, &repo()), 1).err().unwrap().to_string();
        assert!(err.contains(wanted), "{extra}: {err}");
    }
    // A chain listed from the camera inwards aims as well as one listed outwards.
    let text = format!("{base}[[robot.head.chain]]\njoints = [\"l_tilt\", \"l_pan\"]\ncamera = \"l_camera_link\"\n");
    let mut sim = Simulation::new(&scenario(&text, &repo()), 1).unwrap();
    sim.on_focus_at(Some(&focus(30.0, 10.0)), None);
    run_for(&mut sim, 0.0, 3.0);
    let error = sim.gaze_error_deg(&Point3::from(unit_from_az_el(30.0, 10.0) * 1000.0))[0];
    assert!(error < 1.0, "reversed chain points {error:.2} deg off");
}

/// A joint script on a joint that does not exist or cannot move is refused when the
/// simulation is built, by field; it used to pass and be ignored at every step.
#[test]
fn scripts_on_fixed_or_unknown_joints_are_refused_by_field() {
    for (joint, wanted) in [("l_camera_joint", "is fixed"), ("no_such_joint", "no_such_joint")] {
        let text = format!(
            "[scenario]\nname = \"bad\"\nduration = 1.0\n[robot]\nurdf = \"robots/isac.urdf\"\n\
             [[robot.script]]\njoint = \"{joint}\"\npoints = [{{ at = 0.0, position = 10.0 }}]\n"
        );
        let err = Simulation::new(&scenario(&text, &repo()), 1).err().unwrap().to_string();
        assert!(err.contains("robot.script[0].joint") && err.contains(wanted), "{joint}: {err}");
    }
}
