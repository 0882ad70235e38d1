//! Public-API tests of the robot and world modules: loading the testbed's robots and
//! real-file traps, forward kinematics of massless frames, joint limits, both simulation
//! modes, and the queries the sensors use.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, Vector3};
use ses_sim::robot::{
    JointKind, LoadWarning, LoadedModel, RobotError, RobotMode, RobotModel, ShapeSource, SimRobot, SimRobotOptions,
};
use ses_sim::world::{ColliderTag, HitFilter, ObjectMotion, PhysicsWorld, Shape, WorldOptions};

const RATE_HZ: f64 = 240.0;

fn robot_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../robots").join(format!("{name}.urdf"))
}

fn load(name: &str) -> LoadedModel {
    RobotModel::load(robot_path(name), &[]).expect("the testbed's robots load")
}

fn world() -> PhysicsWorld {
    PhysicsWorld::new(WorldOptions { timestep_secs: 1.0 / RATE_HZ, ..WorldOptions::default() })
        .expect("a valid timestep")
}

fn spawn(name: &str, mode: RobotMode) -> (PhysicsWorld, SimRobot) {
    let mut world = world();
    let robot = SimRobot::new(load(name).model, &mut world, &SimRobotOptions { mode, ..SimRobotOptions::default() })
        .expect("the robot spawns");
    (world, robot)
}

fn run(robot: &mut SimRobot, world: &mut PhysicsWorld, secs: f64) {
    #[allow(clippy::cast_possible_truncation, clippy::cast_sign_loss)]
    let steps = (secs * RATE_HZ).round() as usize;
    for _ in 0..steps {
        robot.step(world, 1.0 / RATE_HZ);
    }
}

/// Azimuth and elevation (deg, SES convention) of a frame's +x axis.
fn az_el_deg(pose: &Isometry3<f64>) -> (f64, f64) {
    let x = pose.rotation * Vector3::x();
    (x.y.atan2(x.x).to_degrees(), x.z.asin().to_degrees())
}

fn is_finite(pose: &Isometry3<f64>) -> bool {
    pose.translation.vector.iter().chain(pose.rotation.coords.iter()).all(|v| v.is_finite())
}

/// A temporary folder for URDF and mesh files written by one test.
fn temp_dir(test: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("robot_tests").join(test);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("the target tmp dir is writable");
    dir
}

/// A link with mass, inertia and a collision box.
fn massive_link(name: &str, mass_kg: f64, inertia_kg_m2: f64) -> String {
    format!(
        r#"<link name="{name}">
    <inertial><mass value="{mass_kg}"/>
      <inertia ixx="{inertia_kg_m2}" ixy="0" ixz="0" iyy="{inertia_kg_m2}" iyz="0" izz="{inertia_kg_m2}"/></inertial>
    <collision><geometry><box size="0.1 0.1 0.1"/></geometry></collision>
  </link>"#
    )
}

fn revolute(name: &str, parent: &str, child: &str, xyz: &str, axis: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute">
    <origin xyz="{xyz}" rpy="0 0 0"/><parent link="{parent}"/><child link="{child}"/>
    <axis xyz="{axis}"/><limit lower="-2" upper="2" velocity="1" effort="10"/>
  </joint>"#
    )
}

fn fixed(name: &str, parent: &str, child: &str, xyz: &str, rpy: &str) -> String {
    format!(
        r#"<joint name="{name}" type="fixed">
    <origin xyz="{xyz}" rpy="{rpy}"/><parent link="{parent}"/><child link="{child}"/>
  </joint>"#
    )
}

fn write_urdf(dir: &Path, body: &str) -> PathBuf {
    let path = dir.join("robot.urdf");
    std::fs::write(&path, format!("<?xml version=\"1.0\"?>\n<robot name=\"test\">\n{body}\n</robot>\n"))
        .expect("the test URDF is written");
    path
}

#[test]
fn both_robots_load_cleanly_with_the_documented_links() {
    for (name, links, joints, actuated) in [("isac", 38, 37, 18), ("robonaut", 33, 32, 22)] {
        let loaded = load(name);
        assert!(loaded.warnings.is_empty(), "{name}: {:?}", loaded.warnings);
        let model = &loaded.model;
        assert_eq!(model.links().len(), links, "{name} links");
        assert_eq!(model.joints().len(), joints, "{name} joints");
        assert_eq!(model.actuated_joint_names().count(), actuated, "{name} actuated joints");
        assert_eq!(model.root_link().name, "base_link");
        for frame in ["l_wrist_ft_link", "r_wrist_ft_link", "l_palm_proximity_link", "r_palm_touch_link"] {
            let index = model.link_index(frame).unwrap();
            assert!(model.links()[index].is_massless_frame, "{name}: {frame}");
        }
    }
    let isac = load("isac").model;
    for frame in [
        "l_camera_link",
        "r_camera_link",
        "l_mic_link",
        "r_mic_link",
        "ir_right60_link",
        "ir_right30_link",
        "ir_center_link",
        "ir_left30_link",
        "ir_left60_link",
    ] {
        assert!(isac.links()[isac.link_index(frame).unwrap()].is_massless_frame, "{frame}");
    }
    let robonaut = load("robonaut").model;
    for frame in ["left_camera_link", "right_camera_link"] {
        assert!(robonaut.links()[robonaut.link_index(frame).unwrap()].is_massless_frame, "{frame}");
    }
}

#[test]
fn isac_infrared_sensors_face_their_azimuths() {
    let model = load("isac").model;
    let q = model.neutral_positions();
    for (frame, az) in [
        ("ir_right60_link", -60.0),
        ("ir_right30_link", -30.0),
        ("ir_center_link", 0.0),
        ("ir_left30_link", 30.0),
        ("ir_left60_link", 60.0),
    ] {
        let pose = model.frame_pose_in_base(&q, frame, &Isometry3::identity()).unwrap();
        let (got_az, got_el) = az_el_deg(&pose);
        assert!((got_az - az).abs() < 1e-6 && got_el.abs() < 1e-6, "{frame}: {got_az} {got_el}");
    }
}

#[test]
fn camera_frame_follows_the_pan_joint() {
    // ISAC, through the simulated robot in kinematic mode.
    let (mut world, mut robot) = spawn("isac", RobotMode::Kinematic);
    robot.set_joint_target("l_pan", 30_f64.to_radians()).unwrap();
    robot.set_joint_target("l_tilt", 10_f64.to_radians()).unwrap();
    run(&mut robot, &mut world, 1.0);
    let (az, el) = az_el_deg(&robot.frame_pose("l_camera_link", &Isometry3::identity()).unwrap());
    assert!((az - 30.0).abs() < 1e-6, "az = {az}");
    assert!((el - 10.0).abs() < 1e-6, "positive tilt looks up: el = {el}");
    let (az, _) = az_el_deg(&robot.frame_pose("r_camera_link", &Isometry3::identity()).unwrap());
    assert!(az.abs() < 1e-9, "the other head did not move: {az}");

    // Robonaut, through the model's forward kinematics: both stereo cameras turn together.
    let model = load("robonaut").model;
    let mut q = model.neutral_positions();
    q[model.joint_index("neck_pan").unwrap()] = 30_f64.to_radians();
    for camera in ["left_camera_link", "right_camera_link"] {
        let (az, el) = az_el_deg(&model.frame_pose_in_base(&q, camera, &Isometry3::identity()).unwrap());
        assert!((az - 30.0).abs() < 1e-9 && el.abs() < 1e-9, "{camera}: {az} {el}");
    }
}

#[test]
fn kinematic_joints_respect_velocity_and_position_limits() {
    let (mut world, mut robot) = spawn("isac", RobotMode::Kinematic);
    let velocity_limit = 2.0; // l_pan in isac.urdf
    let dt = 1.0 / RATE_HZ;
    robot.set_joint_target("l_pan", 1.0).unwrap();
    let mut previous = robot.joint_position("l_pan").unwrap();
    let mut reached_at_secs = None;
    for step in 1..=240 {
        robot.step(&mut world, dt);
        let q = robot.joint_position("l_pan").unwrap();
        assert!((q - previous).abs() <= velocity_limit * dt + 1e-12, "step {step}: {previous} -> {q}");
        assert!(robot.joint_velocity("l_pan").unwrap().abs() <= velocity_limit + 1e-9);
        if reached_at_secs.is_none() && (q - 1.0).abs() < 1e-12 {
            reached_at_secs = Some(f64::from(step) * dt);
        }
        previous = q;
    }
    let reached_at_secs = reached_at_secs.expect("the joint reaches its target");
    assert!(reached_at_secs >= 1.0 / velocity_limit - 1e-9, "reached after {reached_at_secs} s");
    assert!(reached_at_secs <= 1.0 / velocity_limit + 2.0 * dt, "reached after {reached_at_secs} s");

    // A target past the limit is clamped to it (l_tilt: -0.8 .. 0.5 rad).
    robot.set_joint_target("l_tilt", 3.0).unwrap();
    assert!((robot.joint_target("l_tilt").unwrap() - 0.5).abs() < 1e-12);
    run(&mut robot, &mut world, 1.0);
    assert!((robot.joint_position("l_tilt").unwrap() - 0.5).abs() < 1e-12);
}

#[test]
fn joint_commands_are_checked() {
    let (_world, mut robot) = spawn("isac", RobotMode::Kinematic);
    let err = robot.set_joint_target("l_elbow_typo", 0.1).unwrap_err();
    assert!(matches!(&err, RobotError::UnknownJoint { name, available }
        if name == "l_elbow_typo" && available.iter().any(|j| j == "l_elbow_pitch")));
    assert!(matches!(robot.set_joint_target("l_camera_joint", 0.1), Err(RobotError::FixedJoint { .. })));
    assert!(matches!(robot.set_joint_target("l_pan", f64::NAN), Err(RobotError::NonFinite { .. })));
}

#[test]
fn dynamic_mode_is_stable_keeps_the_base_fixed_and_tracks_motor_targets() {
    for name in ["isac", "robonaut"] {
        let (mut world, mut robot) = spawn(name, RobotMode::Dynamic);
        let base_body = robot.link_body("base_link").unwrap().expect("the base is a body");
        let base_before = *world.rapier().bodies[base_body].position();
        let pan = if name == "isac" { "l_pan" } else { "neck_pan" };
        robot.set_joint_target("l_shoulder_pitch", -1.0).unwrap();
        robot.set_joint_target("r_elbow_pitch", -0.8).unwrap();
        robot.set_joint_target(pan, 0.5).unwrap();
        run(&mut robot, &mut world, 2.0);

        assert!(robot.joint_positions().iter().all(|q| q.is_finite()), "{name}: {:?}", robot.joint_positions());
        for link in robot.model().links() {
            let pose = robot.frame_pose(&link.name, &Isometry3::identity()).unwrap();
            assert!(is_finite(&pose), "{name}: {} is not finite", link.name);
        }
        assert_eq!(*world.rapier().bodies[base_body].position(), base_before, "{name}: the base moved");
        let base = robot.frame_pose("base_link", &Isometry3::identity()).unwrap();
        assert!(base.translation.vector.norm() < 1e-6 && base.rotation.angle() < 1e-6, "{name}: {base:?}");

        for (joint, target) in [("l_shoulder_pitch", -1.0), ("r_elbow_pitch", -0.8), (pan, 0.5)] {
            let q = robot.joint_position(joint).unwrap();
            assert!((q - target).abs() < 0.05, "{name}: {joint} at {q}, target {target}");
        }
        // The shoulder holds the arm up against gravity: its effort estimate shows the load.
        let effort = robot.joint_effort_estimate("l_shoulder_pitch").unwrap().expect("dynamic mode");
        assert!(effort.is_finite() && effort.abs() > 1.0, "{name}: effort {effort}");
        assert!(robot.joint_effort_estimate(pan).unwrap().unwrap().abs() < 1.0, "{name}: pan carries no load");
    }
}

#[test]
fn kinematic_mode_has_no_effort_estimate() {
    let (_world, robot) = spawn("robonaut", RobotMode::Kinematic);
    assert_eq!(robot.joint_effort_estimate("l_shoulder_pitch").unwrap(), None);
}

#[test]
fn massless_frames_have_poses_in_both_modes() {
    for mode in [RobotMode::Kinematic, RobotMode::Dynamic] {
        let (mut world, mut robot) = spawn("robonaut", mode);
        robot.set_joint_target("neck_tilt", 0.3).unwrap();
        robot.set_joint_target("l_shoulder_pitch", -0.7).unwrap();
        run(&mut robot, &mut world, 1.0);
        let model = robot.model().clone();
        for frame in ["left_camera_link", "l_palm_proximity_link", "l_wrist_ft_link"] {
            assert!(robot.link_body(frame).unwrap().is_none(), "{frame} is massless");
            let pose = robot.frame_pose(frame, &Isometry3::identity()).unwrap();
            let expected = model.frame_pose_in_base(robot.joint_positions(), frame, &Isometry3::identity()).unwrap();
            // Dynamic poses come from rapier's f32 bodies composed with the fixed joints.
            assert!((pose.translation.vector - expected.translation.vector).norm() < 1e-4, "{mode:?} {frame}");
            assert!(pose.rotation.angle_to(&expected.rotation) < 1e-4, "{mode:?} {frame}");
        }
        let offset = Isometry3::translation(0.1, 0.0, 0.0);
        let with_offset = robot.frame_pose("left_camera_link", &offset).unwrap();
        let camera = robot.frame_pose("left_camera_link", &Isometry3::identity()).unwrap();
        assert!((with_offset.translation.vector - (camera * Point3::new(0.1, 0.0, 0.0)).coords).norm() < 1e-12);
    }
}

#[test]
fn frames_on_squeezed_links_follow_their_joint_in_dynamic_mode() {
    // `mount` is empty and moved by `hinge`, with a fixed child `a` that rapier3d-urdf makes
    // take over the hinge, and a sensor frame on `mount` itself that rapier3d-urdf drops.
    let dir = temp_dir("squeezed");
    let body = [
        massive_link("base", 5.0, 0.05),
        r#"<link name="mount"/>"#.to_owned(),
        massive_link("a", 1.0, 0.01),
        r#"<link name="sensor"/>"#.to_owned(),
        revolute("hinge", "base", "mount", "0 0 0.5", "0 0 1"),
        fixed("a_joint", "mount", "a", "0.3 0 0", "0 0 0"),
        fixed("sensor_joint", "mount", "sensor", "0.2 0.1 0", "0 0 0.4"),
    ]
    .join("\n");
    let path = write_urdf(&dir, &body);
    let loaded = RobotModel::load(&path, &[]).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let mut world = world();
    let options = SimRobotOptions { mode: RobotMode::Dynamic, ..SimRobotOptions::default() };
    let mut robot = SimRobot::new(loaded.model, &mut world, &options).unwrap();
    robot.set_joint_target("hinge", 0.8).unwrap();
    run(&mut robot, &mut world, 2.0);
    let q = robot.joint_position("hinge").unwrap();
    assert!((q - 0.8).abs() < 0.02, "hinge at {q}");
    for frame in ["mount", "sensor", "a"] {
        let pose = robot.frame_pose(frame, &Isometry3::identity()).unwrap();
        let expected =
            robot.model().frame_pose_in_base(robot.joint_positions(), frame, &Isometry3::identity()).unwrap();
        assert!((pose.translation.vector - expected.translation.vector).norm() < 1e-4, "{frame}: {pose:?}");
        assert!(pose.rotation.angle_to(&expected.rotation) < 1e-4, "{frame}");
    }
    let (az, _) = az_el_deg(&robot.frame_pose("sensor", &Isometry3::identity()).unwrap());
    assert!((az - (0.8_f64 + 0.4).to_degrees()).abs() < 1.5, "sensor az {az}");
}

#[test]
fn unknown_sensor_link_is_an_error_naming_it() {
    let (_world, robot) = spawn("isac", RobotMode::Kinematic);
    let err = robot.frame_pose("l_eyebrow_link", &Isometry3::identity()).unwrap_err();
    let RobotError::UnknownLink { name, available } = &err else {
        panic!("expected UnknownLink, got {err:?}");
    };
    assert_eq!(name, "l_eyebrow_link");
    assert!(available.iter().any(|l| l == "l_camera_link"));
    assert!(err.to_string().contains("l_eyebrow_link"), "{err}");

    let model = robot.model();
    let err = model.frame_pose_in_base(&model.neutral_positions(), "nope", &Isometry3::identity()).unwrap_err();
    assert!(matches!(err, RobotError::UnknownLink { ref name, .. } if name == "nope"));
    assert!(matches!(
        model.frame_pose_in_base(&[0.0], "base_link", &Isometry3::identity()),
        Err(RobotError::JointCountMismatch { expected: 37, got: 1 })
    ));
}

#[test]
fn malformed_xml_and_missing_files_are_errors_naming_the_file() {
    let dir = temp_dir("malformed");
    let path = dir.join("broken.urdf");
    std::fs::write(&path, r#"<robot name="broken"><link name="a"></robot>"#).unwrap();
    let err = RobotModel::load(&path, &[]).unwrap_err();
    assert!(matches!(err, RobotError::Parse { .. }), "{err:?}");
    assert!(err.to_string().contains("broken.urdf"), "{err}");

    let missing = dir.join("missing.urdf");
    let err = RobotModel::load(&missing, &[]).unwrap_err();
    assert!(matches!(err, RobotError::Io { .. }), "{err:?}");
    assert!(err.to_string().contains("missing.urdf"), "{err}");

    // Parses, but is not one tree.
    let path = write_urdf(&dir, &[massive_link("a", 1.0, 0.01), massive_link("b", 1.0, 0.01)].join("\n"));
    let err = RobotModel::load(&path, &[]).unwrap_err();
    assert!(matches!(err, RobotError::InvalidTree { .. }), "{err:?}");
    assert!(err.to_string().contains("robot.urdf") && err.to_string().contains("root"), "{err}");
    let path = write_urdf(&dir, &[massive_link("a", 1.0, 0.01), fixed("j", "a", "ghost", "0 0 0", "0 0 0")].join("\n"));
    let err = RobotModel::load(&path, &[]).unwrap_err();
    assert!(err.to_string().contains("ghost"), "{err}");
}

#[test]
fn missing_package_mesh_falls_back_to_a_primitive_with_a_warning() {
    let dir = temp_dir("missing_mesh");
    let body = [
        massive_link("base", 5.0, 0.05),
        r#"<link name="arm">
    <inertial><origin xyz="0 0 -0.1"/><mass value="1.2"/>
      <inertia ixx="0.005" ixy="0" ixz="0" iyy="0.005" iyz="0" izz="0.001"/></inertial>
    <visual><geometry><mesh filename="package://ghost_pkg/meshes/arm.dae"/></geometry></visual>
    <collision><geometry><mesh filename="package://ghost_pkg/meshes/arm.STL"/></geometry></collision>
  </link>"#
            .to_owned(),
        revolute("shoulder", "base", "arm", "0 0 0.5", "0 1 0"),
    ]
    .join("\n");
    let path = write_urdf(&dir, &body);
    let loaded = RobotModel::load(&path, &[]).unwrap();
    assert!(
        loaded.warnings.iter().any(|w| matches!(w, LoadWarning::MeshFallback { link, uri, .. }
            if link == "arm" && uri == "package://ghost_pkg/meshes/arm.STL")),
        "{:?}",
        loaded.warnings
    );
    assert!(loaded.warnings.iter().any(|w| matches!(w, LoadWarning::VisualMeshMissing { .. })));
    // Each says what was tried and what to do next (issue 24).
    for w in &loaded.warnings {
        let text = w.to_string();
        if text.contains("ghost_pkg") {
            assert!(text.contains("tried") && text.contains("search_path` is empty"), "{text}");
            assert!(text.contains("add the folder that holds the package `ghost_pkg`"), "{text}");
        }
    }
    let searched = RobotModel::load(&path, &[dir.join("meshes-here")]).unwrap();
    let text = searched.warnings.iter().map(ToString::to_string).collect::<Vec<_>>().join("\n");
    assert!(text.contains("meshes-here"), "the search_path tried is named: {text}");
    let arm = &loaded.model.links()[loaded.model.link_index("arm").unwrap()];
    assert_eq!(arm.collision.len(), 1);
    assert_eq!(arm.collision[0].source, ShapeSource::Fallback);
    // The stand-in box sits at the centre of mass.
    assert!((arm.collision[0].link_from_shape.translation.vector - Vector3::new(0.0, 0.0, -0.1)).norm() < 1e-12);

    // Both modes can simulate it, and ray casts see the stand-in.
    for mode in [RobotMode::Kinematic, RobotMode::Dynamic] {
        let mut world = world();
        let options = SimRobotOptions { mode, ..SimRobotOptions::default() };
        let mut robot = SimRobot::new(loaded.model.clone(), &mut world, &options).unwrap();
        run(&mut robot, &mut world, 0.5);
        let hit = world
            .cast_ray(&Point3::new(1.0, 0.0, 0.4), &-Vector3::x(), 2.0, &HitFilter::default())
            .expect("the stand-in box is in the way");
        assert_eq!(robot.collider_link(hit.collider), Some("arm"), "{mode:?}");
    }
}

#[test]
fn meshes_resolve_through_package_and_relative_uris() {
    let dir = temp_dir("real_mesh");
    let pkg = dir.join("my_robot");
    std::fs::create_dir_all(pkg.join("urdf")).unwrap();
    std::fs::create_dir_all(pkg.join("meshes")).unwrap();
    // A closed tetrahedron, in ASCII STL.
    let stl = "solid t
facet normal 0 0 -1
outer loop
vertex 0 0 0
vertex 0 0.2 0
vertex 0.2 0 0
endloop
endfacet
facet normal 0 -1 0
outer loop
vertex 0 0 0
vertex 0.2 0 0
vertex 0 0 0.2
endloop
endfacet
facet normal -1 0 0
outer loop
vertex 0 0 0
vertex 0 0 0.2
vertex 0 0.2 0
endloop
endfacet
facet normal 1 1 1
outer loop
vertex 0.2 0 0
vertex 0 0.2 0
vertex 0 0 0.2
endloop
endfacet
endsolid t
";
    std::fs::write(pkg.join("meshes").join("tetra.STL"), stl).unwrap();
    let mesh_link = |name: &str, uri: &str| {
        format!(
            r#"<link name="{name}">
    <inertial><mass value="0.5"/><inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
    <collision><geometry><mesh filename="{uri}" scale="1 1 1"/></geometry></collision>
  </link>"#
        )
    };
    let body = [
        massive_link("base", 5.0, 0.05),
        mesh_link("by_package", "package://my_robot/meshes/tetra.STL"),
        mesh_link("by_three_slashes", "package:///meshes/tetra.STL"),
        mesh_link("by_relative", "../meshes/tetra.STL"),
        fixed("j1", "base", "by_package", "1 0 0", "0 0 0"),
        fixed("j2", "base", "by_three_slashes", "0 1 0", "0 0 0"),
        fixed("j3", "base", "by_relative", "0 -1 0", "0 0 0"),
    ]
    .join("\n");
    let path = write_urdf(&pkg.join("urdf"), &body);
    let loaded = RobotModel::load(&path, &[]).unwrap();
    assert!(loaded.warnings.is_empty(), "{:?}", loaded.warnings);
    let mesh_path = pkg.join("meshes").join("tetra.STL");
    for link in ["by_package", "by_three_slashes", "by_relative"] {
        let info = &loaded.model.links()[loaded.model.link_index(link).unwrap()];
        let ShapeSource::Mesh(found) = &info.collision[0].source else {
            panic!("{link}: {:?}", info.collision);
        };
        assert_eq!(found.canonicalize().unwrap(), mesh_path.canonicalize().unwrap(), "{link}");
    }
    // The mesh is really there for queries: a ray down the z axis at (1.05, 0.05) meets the
    // tetrahedron's slanted face at z = 0.2 - 0.05 - 0.05.
    let mut world = world();
    let robot = SimRobot::new(loaded.model, &mut world, &SimRobotOptions::default()).unwrap();
    let hit = world.cast_ray(&Point3::new(1.05, 0.05, 1.0), &-Vector3::z(), 2.0, &HitFilter::default()).unwrap();
    assert_eq!(robot.collider_link(hit.collider), Some("by_package"));
    assert!((hit.distance_m - 0.9).abs() < 1e-4, "{}", hit.distance_m);
}

#[test]
fn texture_without_filename_is_stripped() {
    let dir = temp_dir("texture");
    let body = [
        r#"<material name="skin"><color rgba="1 1 1 1"/><texture/></material>"#.to_owned(),
        r#"<link name="base">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
    <visual><geometry><sphere radius="0.1"/></geometry><material name="skin"><texture/></material></visual>
    <collision><geometry></geometry></collision>
  </link>"#
            .to_owned(),
    ]
    .join("\n");
    let path = write_urdf(&dir, &body);
    let loaded = RobotModel::load(&path, &[]).unwrap();
    assert!(loaded.warnings.contains(&LoadWarning::TexturesStripped { count: 2 }), "{:?}", loaded.warnings);
    assert!(loaded.warnings.contains(&LoadWarning::EmptyGeometry { count: 1 }), "{:?}", loaded.warnings);
    assert!(loaded.model.links()[0].collision.is_empty(), "an empty geometry makes no collider");
}

#[test]
fn zero_mass_and_inertia_are_clamped_with_warnings() {
    let dir = temp_dir("zero_inertia");
    let body = [
        massive_link("base", 5.0, 0.05),
        massive_link("no_inertia", 1.0, 0.0),
        massive_link("no_mass", 0.0, 0.0),
        revolute("j1", "base", "no_inertia", "0 0 0.3", "0 1 0"),
        revolute("j2", "no_inertia", "no_mass", "0 0 0.3", "1 0 0"),
    ]
    .join("\n");
    let path = write_urdf(&dir, &body);
    let loaded = RobotModel::load(&path, &[]).unwrap();
    let clamped_axes = |link: &str| {
        loaded.warnings.iter().filter(|w| matches!(w, LoadWarning::InertiaClamped { link: l, .. } if l == link)).count()
    };
    assert_eq!(clamped_axes("no_inertia"), 3, "{:?}", loaded.warnings);
    assert_eq!(clamped_axes("no_mass"), 3, "{:?}", loaded.warnings);
    assert!(loaded.warnings.iter().any(|w| matches!(w, LoadWarning::MassClamped { link, .. } if link == "no_mass")));
    assert!(
        !loaded.warnings.iter().any(|w| matches!(w, LoadWarning::MassClamped { link, .. } if link == "no_inertia"))
    );
    let inertia = &loaded.model.urdf().links[1].inertial.inertia;
    assert!(inertia.ixx >= 1e-6 && inertia.iyy >= 1e-6 && inertia.izz >= 1e-6);
    for warning in &loaded.warnings {
        assert!(!warning.to_string().is_empty());
    }

    // Clamped, the chain simulates without going NaN.
    let mut world = world();
    let options = SimRobotOptions { mode: RobotMode::Dynamic, ..SimRobotOptions::default() };
    let mut robot = SimRobot::new(loaded.model, &mut world, &options).unwrap();
    robot.set_joint_target("j1", 0.5).unwrap();
    robot.set_joint_target("j2", -0.5).unwrap();
    run(&mut robot, &mut world, 1.0);
    assert!(robot.joint_positions().iter().all(|q| q.is_finite()), "{:?}", robot.joint_positions());
    assert!(is_finite(&robot.frame_pose("no_mass", &Isometry3::identity()).unwrap()));
}

#[test]
fn an_inertia_beyond_the_triangle_inequality_is_lowered_and_simulates() {
    // Found by `hostile_inputs.rs::mutated_urdfs_load_or_name_the_file`: ISAC with one
    // wrist link's `ixx` mistyped as 1e20 loaded (positive definite) and made the multibody
    // solver go NaN and panic within five steps.
    let path = robot_path("isac");
    let text = std::fs::read_to_string(&path).unwrap();
    let link = text.find(r#"<link name="l_wrist_yaw_link">"#).unwrap();
    let ixx = link + text[link..].find(r#"ixx=""#).unwrap() + 5;
    let end = ixx + text[ixx..].find('"').unwrap();
    let mutated = format!("{}99999999999999999999{}", &text[..ixx], &text[end..]);
    let loaded = RobotModel::from_urdf_str(&mutated, &path, &[]).unwrap();
    assert!(
        loaded
            .warnings
            .iter()
            .any(|w| matches!(w, LoadWarning::InertiaLowered { link, axis: "ixx", lowered_kg_m2, .. }
            if link == "l_wrist_yaw_link" && *lowered_kg_m2 < 1e-3)),
        "{:?}",
        loaded.warnings
    );
    // The robot's own inertias are physical: nothing is lowered.
    assert!(!load("isac").warnings.iter().any(|w| matches!(w, LoadWarning::InertiaLowered { .. })));
    for mode in [RobotMode::Kinematic, RobotMode::Dynamic] {
        let mut world = world();
        let options = SimRobotOptions { mode, ..SimRobotOptions::default() };
        let mut robot = SimRobot::new(loaded.model.clone(), &mut world, &options).unwrap();
        run(&mut robot, &mut world, 0.5);
        assert!(robot.joint_positions().iter().all(|q| q.is_finite()), "{mode:?}");
    }
}

#[test]
fn colliders_map_back_to_links() {
    for mode in [RobotMode::Kinematic, RobotMode::Dynamic] {
        let (world, robot) = spawn("isac", mode);
        assert!(!robot.colliders().is_empty());
        for &collider in robot.colliders() {
            let link = robot.collider_link(collider).expect("every robot collider has a link");
            assert!(robot.link_colliders(link).unwrap().contains(&collider));
            let Some(ColliderTag::RobotLink { robot: id, link: index }) = world.collider_tag(collider) else {
                panic!("robot colliders are tagged");
            };
            assert_eq!(id, robot.id());
            assert_eq!(robot.model().links()[index as usize].name, link);
        }
        assert!(robot.link_colliders("l_camera_link").unwrap().is_empty());
        let housing = robot.rigidly_attached_colliders("l_camera_link").unwrap();
        assert_eq!(housing, robot.link_colliders("l_tilt_link").unwrap(), "{mode:?}");
        let hand = robot.rigidly_attached_colliders("l_palm_touch_link").unwrap();
        assert!(hand.iter().all(|c| matches!(robot.collider_link(*c), Some("l_palm_link" | "l_wrist_yaw_link"))));
        assert!(hand.len() >= 2, "palm and wrist: {hand:?}");
        assert!(matches!(robot.link_colliders("nope"), Err(RobotError::UnknownLink { .. })));
    }
}

#[test]
fn camera_rays_see_the_world_and_the_robots_own_hand() {
    let (mut world, mut robot) = spawn("isac", RobotMode::Kinematic);
    let ball = world
        .add_object(&Shape::Sphere { radius: 0.1 }, &Isometry3::translation(1.5, 0.7, 0.11), ObjectMotion::Static, 42)
        .unwrap();
    // Look at the ball: it is at azimuth atan2(0.7 - 0.14, 1.5 - 0.05) from the left head.
    let az = (0.7_f64 - 0.14).atan2(1.5 - 0.05);
    robot.set_joint_target("l_pan", az).unwrap();
    // Raise the left arm forward, in front of the torso, so the camera can see the hand.
    robot.set_joint_target("l_shoulder_pitch", -1.2).unwrap();
    run(&mut robot, &mut world, 1.5);
    let camera = robot.frame_pose_in_world("l_camera_link", &Isometry3::identity()).unwrap();
    let housing = robot.rigidly_attached_colliders("l_camera_link").unwrap();
    let filter = HitFilter::excluding(&housing);
    let origin = Point3::from(camera.translation.vector);
    let forward = camera.rotation * Vector3::x();
    let hit = world.cast_ray(&origin, &forward, 10.0, &filter).expect("the ball is in view");
    assert_eq!(hit.collider, ball.collider);
    assert_eq!(hit.tag, Some(ColliderTag::Object(42)));

    // A ray from the camera toward the left palm hits the robot's own arm.
    let palm = robot.frame_pose_in_world("l_palm_link", &Isometry3::translation(0.0, 0.0, -0.045)).unwrap();
    let hit = world.cast_ray(&origin, &(palm.translation.vector - origin.coords), 10.0, &filter).unwrap();
    let link = robot.collider_link(hit.collider).expect("a robot link");
    assert!(["l_palm_link", "l_finger_link", "l_wrist_yaw_link", "l_wrist_pitch_link"].contains(&link), "hit {link}");
    // Excluding the whole robot, the ray passes through to nothing.
    let filter = HitFilter { exclude_robot: Some(robot.id()), ..HitFilter::default() };
    assert!(world.cast_ray(&origin, &(palm.translation.vector - origin.coords), 10.0, &filter).is_none());
}

#[test]
fn hand_proximity_and_touch_see_objects() {
    let (mut world, mut robot) = spawn("isac", RobotMode::Kinematic);
    let touch = robot.frame_pose_in_world("l_palm_touch_link", &Isometry3::identity()).unwrap();
    // A block pressing 1 mm into the palm plate, and a second one 5 cm in front of the
    // proximity sensor of the other hand.
    let block_pose = touch * Translation3::new(0.008, 0.0, 0.0);
    let block = world
        .add_object(&Shape::Box { half_extents: [0.01, 0.02, 0.02] }, &block_pose, ObjectMotion::Static, 7)
        .unwrap();
    let r_sensor = robot.frame_pose_in_world("r_palm_proximity_link", &Isometry3::identity()).unwrap();
    let far_block = world
        .add_object(
            &Shape::Box { half_extents: [0.01, 0.02, 0.02] },
            &(r_sensor * Translation3::new(0.06, 0.0, 0.0)),
            ObjectMotion::Kinematic,
            8,
        )
        .unwrap();
    run(&mut robot, &mut world, 0.1);

    let palm = robot.link_colliders("l_palm_link").unwrap()[0];
    let contacts = world.contacts_with(palm);
    let contact = contacts.iter().find(|c| c.other == block.collider).expect("the palm touches the block");
    assert_eq!(contact.other_tag, Some(ColliderTag::Object(7)));
    assert!(contact.gap_m < 0.0, "gap {}", contact.gap_m);
    assert!(contact.normal.x > 0.9, "normal {:?}", contact.normal);
    let r_palm = robot.link_colliders("r_palm_link").unwrap()[0];
    assert!(world.contacts_with(r_palm).iter().all(|c| c.gap_m > 0.0 || c.other != far_block.collider));

    let not_me = HitFilter { exclude_robot: Some(robot.id()), ..HitFilter::default() };
    let origin = Point3::from(r_sensor.translation.vector);
    let near = world.closest_to_point(&origin, 0.2, &not_me).unwrap();
    assert_eq!(near.collider, far_block.collider);
    assert!((near.distance_m - 0.05).abs() < 1e-4, "{}", near.distance_m);
    let ray = world.cast_ray(&origin, &(r_sensor.rotation * Vector3::x()), 0.2, &not_me).unwrap();
    assert!((ray.distance_m - 0.05).abs() < 1e-4, "{}", ray.distance_m);
    let palm_volume = Shape::Sphere { radius: 0.02 };
    let near = world.closest_to_shape(&palm_volume, &r_sensor, 0.2, &not_me).unwrap().unwrap();
    assert!((near.distance_m - 0.03).abs() < 1e-3, "{}", near.distance_m);
}

#[test]
fn joint_kinds_and_limits_come_from_the_urdf() {
    let model = load("isac").model;
    let pan = &model.joints()[model.joint_index("l_pan").unwrap()];
    assert_eq!(pan.kind, JointKind::Revolute);
    assert!((pan.lower + 2.7).abs() < 1e-12 && (pan.upper - 2.7).abs() < 1e-12);
    assert!((pan.velocity_limit - 2.0).abs() < 1e-12 && (pan.effort_limit - 3.0).abs() < 1e-12);
    let camera = &model.joints()[model.joint_index("l_camera_joint").unwrap()];
    assert_eq!(camera.kind, JointKind::Fixed);
}

/// Not a check: prints what one step costs, for the README and for picking a mode.
#[test]
fn step_cost_report() {
    for name in ["isac", "robonaut"] {
        for mode in [RobotMode::Kinematic, RobotMode::Dynamic] {
            let (mut world, mut robot) = spawn(name, mode);
            robot.set_joint_target("l_shoulder_pitch", -1.0).unwrap();
            run(&mut robot, &mut world, 0.25);
            let steps = 480_u32;
            let start = std::time::Instant::now();
            for _ in 0..steps {
                robot.step(&mut world, 1.0 / RATE_HZ);
            }
            let per_step = start.elapsed() / steps;
            println!("{name} {mode:?}: {per_step:?} per {RATE_HZ} Hz step (robot + world)");
        }
    }
}

#[test]
fn dynamic_runs_are_deterministic() {
    let digest = || {
        let (mut world, mut robot) = spawn("robonaut", RobotMode::Dynamic);
        robot.set_joint_target("l_shoulder_pitch", -1.3).unwrap();
        robot.set_joint_target("neck_pan", 0.4).unwrap();
        run(&mut robot, &mut world, 0.5);
        robot.joint_positions().iter().map(|q| q.to_bits()).collect::<Vec<u64>>()
    };
    assert_eq!(digest(), digest());
}

#[test]
fn an_empty_world_root_is_handled_in_both_modes() {
    // Many real URDFs start with a massless `world` link fixed to the base, which
    // rapier3d-urdf removes (and fixes the base instead).
    let dir = temp_dir("world_root");
    let body = [
        r#"<link name="world"/>"#.to_owned(),
        massive_link("base", 5.0, 0.05),
        massive_link("arm", 1.0, 0.01),
        r#"<link name="tip"/>"#.to_owned(),
        fixed("world_joint", "world", "base", "0 0 1", "0 0 0"),
        revolute("shoulder", "base", "arm", "0 0 0.1", "0 0 1"),
        fixed("tip_joint", "arm", "tip", "0.3 0 0", "0 0 0"),
    ]
    .join("\n");
    let path = write_urdf(&dir, &body);
    let model = RobotModel::load(&path, &[]).unwrap().model;
    assert_eq!(model.root_link().name, "world");
    for mode in [RobotMode::Kinematic, RobotMode::Dynamic] {
        let mut world = world();
        let options = SimRobotOptions { mode, ..SimRobotOptions::default() };
        let mut robot = SimRobot::new(model.clone(), &mut world, &options).unwrap();
        robot.set_joint_target("shoulder", 0.5).unwrap();
        run(&mut robot, &mut world, 1.5);
        let tip = robot.frame_pose("tip", &Isometry3::identity()).unwrap();
        let expected = Vector3::new(0.3 * 0.5_f64.cos(), 0.3 * 0.5_f64.sin(), 1.1);
        assert!((tip.translation.vector - expected).norm() < 5e-3, "{mode:?}: {:?}", tip.translation.vector);
        let base = robot.frame_pose("base", &Isometry3::identity()).unwrap();
        assert!((base.translation.vector - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-6, "{mode:?}: the base stays");
    }
}

#[test]
fn parse_errors_say_what_is_wrong() {
    let dir = temp_dir("parse_message");
    let path = dir.join("no_velocity.urdf");
    std::fs::write(
        &path,
        r#"<robot name="r"><link name="a"/><link name="b"/>
  <joint name="j" type="revolute"><parent link="a"/><child link="b"/><limit lower="0" upper="1"/></joint></robot>"#,
    )
    .unwrap();
    let err = RobotModel::load(&path, &[]).unwrap_err();
    println!("{err}");
    assert!(err.to_string().contains("no_velocity.urdf"), "{err}");
}

#[test]
fn placing_the_base_in_the_world_moves_world_poses_only() {
    // A rotation about z leaves gravity's direction in the base frame unchanged, so base-frame
    // poses must match those of a robot at the origin.
    let world_from_base = Isometry3::new(Vector3::new(1.0, 2.0, 0.5), Vector3::z() * 0.7);
    for mode in [RobotMode::Kinematic, RobotMode::Dynamic] {
        let mut poses = Vec::new();
        for placement in [Isometry3::identity(), world_from_base] {
            let mut world = world();
            let options = SimRobotOptions { mode, world_from_base: placement, ..SimRobotOptions::default() };
            let mut robot = SimRobot::new(load("robonaut").model, &mut world, &options).unwrap();
            robot.set_joint_target("l_shoulder_pitch", -0.9).unwrap();
            run(&mut robot, &mut world, 1.0);
            let in_base = robot.frame_pose("l_palm_proximity_link", &Isometry3::identity()).unwrap();
            let in_world = robot.frame_pose_in_world("l_palm_proximity_link", &Isometry3::identity()).unwrap();
            assert!(((placement * in_base).translation.vector - in_world.translation.vector).norm() < 1e-9);
            // The world sees the hand where the robot says it is.
            let body = robot.link_body("l_palm_link").unwrap().expect("the palm is a body");
            let palm_in_world = robot.frame_pose_in_world("l_palm_link", &Isometry3::identity()).unwrap();
            let body_pose = world.rapier().bodies[body].position().translation;
            let body_in_world = Vector3::new(f64::from(body_pose.x), f64::from(body_pose.y), f64::from(body_pose.z));
            assert!((palm_in_world.translation.vector - body_in_world).norm() < 1e-4, "{mode:?}");
            poses.push(in_base);
        }
        let drift = (poses[0].translation.vector - poses[1].translation.vector).norm();
        assert!(drift < 1e-3, "{mode:?}: {drift}");
    }
}
