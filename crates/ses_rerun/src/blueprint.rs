//! The default layout sent with a recording: the dome and its layers, the robot's world, the
//! plots and the text log, each 3D view with a camera that faces the robot.
//!
//! Written with the blueprint archetypes rather than `rerun::blueprint::Blueprint`, whose
//! views cannot yet carry an eye in the Rust SDK: without one the viewer puts the eye behind
//! the scene's declared forward (+x, the robot's), so an opaque ego-sphere showed its back
//! half and hid the events, focus and bindings in front of the robot.

use rerun::blueprint::components::{
    ActiveTab, ColumnShare, ContainerKind, IncludedContent, QueryExpression, RootContainer, RowShare, ViewClass,
};
use rerun::components::{Name, Position3D, Vector3D};
use rerun::external::re_log_types::BlueprintActivationCommand;
use rerun::external::re_sdk_types::blueprint::archetypes::{
    ContainerBlueprint, EyeControls3D, ViewBlueprint, ViewContents, ViewportBlueprint,
};
use rerun::{ApplicationId, RecordingStream, RecordingStreamBuilder, RecordingStreamResult};

use crate::paths;

/// Where the eye of the dome views sits: in front of the robot (+x) and above, looking at the
/// ego-centre, so the hemisphere the robot faces is in view (its left on the viewer's right).
pub const DOME_EYE: [f32; 3] = [3.2, 0.0, 1.3];
/// The world view's eye: in front of the robot, looking at its chest.
pub const WORLD_EYE: ([f32; 3], [f32; 3]) = ([3.2, -2.2, 2.2], [0.5, 0.0, 0.8]);

/// The default blueprint:
///
/// ```text
/// +---------------------------------+----------------------+
/// | tabs: SES salience | incidence  | world (robot,        |
/// |       | task relevance |        |   sensors, sources)  |
/// |       | habituation             +----------------------+
/// |                                 | plots                |
/// |                                 +----------------------+
/// |                                 | SES log              |
/// +---------------------------------+----------------------+
/// ```
///
/// Every 3D view has the root as its origin, so the root's `ViewCoordinates` (z up) apply;
/// the views differ by their contents queries. The layer meshes share the dome's geometry,
/// so each one has a view of its own instead of being drawn over the salience mesh. Ids are
/// fixed, so the same run writes the same blueprint.
///
/// # Errors
/// What rerun reports when the blueprint cannot be logged.
pub fn send_default_blueprint(stream: &RecordingStream, application_id: ApplicationId) -> RecordingStreamResult<()> {
    send_blueprint(stream, application_id, &WorldView::default())
}

/// How the default blueprint's world view looks at the scene: its eye and what it looks at,
/// and the entity subtrees it leaves out (the robot's collision layer).
#[derive(Debug, Clone, PartialEq)]
pub struct WorldView {
    /// The eye's position, in the SES frame.
    pub eye: [f32; 3],
    /// The point it looks at.
    pub target: [f32; 3],
    /// Entity paths whose subtrees the view leaves out (`robot/.../collision`).
    pub excluded: Vec<String>,
}

impl Default for WorldView {
    fn default() -> Self {
        Self { eye: WORLD_EYE.0, target: WORLD_EYE.1, excluded: Vec::new() }
    }
}

impl WorldView {
    /// A view of a scene that fits in the sphere at `centre` with `radius`, from in front of
    /// the robot, to its right and above (as [`WORLD_EYE`] is for ISAC).
    #[must_use]
    pub fn framing(centre: [f64; 3], radius: f64, excluded: Vec<String>) -> Self {
        let direction = nalgebra::Vector3::new(3.2, -2.2, 1.4).normalize();
        let distance = (2.8 * radius).clamp(1.5, 50.0);
        let eye = nalgebra::Vector3::from(centre) + direction * distance;
        let f = |x: f64| x as f32;
        Self { eye: [f(eye.x), f(eye.y), f(eye.z)], target: centre.map(f), excluded }
    }
}

/// [`send_default_blueprint`] with the world view given: sent again once the robot is known,
/// it replaces the first (same blueprint id).
///
/// # Errors
/// What rerun reports when the blueprint cannot be logged.
pub fn send_blueprint(
    stream: &RecordingStream,
    application_id: ApplicationId,
    world_view: &WorldView,
) -> RecordingStreamResult<()> {
    let (bp, storage) = RecordingStreamBuilder::new(application_id)
        .recording_id(format!("ses_testbed_blueprint_{}", uuid_text(0)))
        .blueprint()
        .memory()?;
    // Blueprint rows live on the viewer's "blueprint" timeline.
    bp.set_time_sequence("blueprint", 0);
    let mut ids = Ids::default();

    let focus_and_binding = [format!("+ /{}/**", paths::FOCUS), format!("+ /{}", paths::BINDING)];
    let dome_view = |ids: &mut Ids, name: &str, path: &str| -> RecordingStreamResult<String> {
        let mut contents = vec![format!("+ /{path}")];
        if path == paths::DOME {
            contents.push(format!("+ /{}", paths::EVENTS));
        }
        contents.extend(focus_and_binding.iter().cloned());
        let eye = EyeControls3D::new()
            .with_position(Position3D::from(DOME_EYE))
            .with_look_target(Position3D::from([0.0, 0.0, 0.0]))
            .with_eye_up(Vector3D::from([0.0, 0.0, 1.0]));
        view(&bp, ids, "3D", name, "/", &contents, Some(&eye))
    };
    let tabs = vec![
        dome_view(&mut ids, "SES salience", paths::DOME)?,
        dome_view(&mut ids, "incidence", paths::LAYER_INCIDENCE)?,
        dome_view(&mut ids, "task relevance", paths::LAYER_TASK_RELEVANCE)?,
        dome_view(&mut ids, "habituation", paths::LAYER_HABITUATION)?,
    ];
    let first_tab = tabs[0].clone();
    let dome_tabs = container(&bp, &mut ids, ContainerKind::Tabs, &tabs, None, Some(first_tab))?;

    let world_eye = EyeControls3D::new()
        .with_position(Position3D::from(world_view.eye))
        .with_look_target(Position3D::from(world_view.target))
        .with_eye_up(Vector3D::from([0.0, 0.0, 1.0]));
    // The robot (its visuals and sensors; not the collision layer), the world's sources, and
    // the focus arrow and bound group, so the world view shows where the robot attends.
    let mut world_contents = vec![format!("+ /{}/**", paths::ROBOT), "+ /world/**".to_owned()];
    world_contents.extend(focus_and_binding.iter().cloned());
    world_contents.extend(world_view.excluded.iter().map(|path| format!("- /{path}/**")));
    let world = view(&bp, &mut ids, "3D", "world", "/", &world_contents, Some(&world_eye))?;
    let plots = view(&bp, &mut ids, "TimeSeries", "plots", "/plots", &["+ $origin/**".to_owned()], None)?;
    let log_origin = format!("/{}", paths::LOG);
    let log = view(&bp, &mut ids, "TextLog", "SES log", &log_origin, &["+ $origin/**".to_owned()], None)?;
    let right = container(&bp, &mut ids, ContainerKind::Vertical, &[world, plots, log], Some(&[0.5, 0.3, 0.2]), None)?;

    let root_index = ids.next();
    let root = ContainerBlueprint::new(ContainerKind::Horizontal)
        .with_contents([IncludedContent::from(dome_tabs.as_str()), IncludedContent::from(right.as_str())])
        .with_col_shares([0.55, 0.45].map(ColumnShare::from));
    bp.log(format!("container/{}", uuid_text(root_index)), &root)?;
    bp.log("viewport", &ViewportBlueprint::new().with_root_container(RootContainer(uuid(root_index))))?;

    let blueprint_id = bp.store_info().map(|info| info.store_id);
    let msgs = storage.take();
    // The memory sink holds the storage, which holds the stream: without this the pair keeps
    // each other (and the stream's two threads) alive after the function returns.
    bp.disconnect();
    drop(storage);
    if let Some(blueprint_id) = blueprint_id {
        stream.send_blueprint(msgs, BlueprintActivationCommand { blueprint_id, make_active: true, make_default: true });
    }
    Ok(())
}

/// Fixed blueprint ids, handed out in order.
#[derive(Default)]
struct Ids(u8);

impl Ids {
    fn next(&mut self) -> u8 {
        self.0 += 1;
        self.0
    }
}

/// Id number `n` as UUID bytes (version 4 and variant bits set, so it reads as one).
fn uuid(n: u8) -> rerun::datatypes::Uuid {
    let mut bytes = *b"ses\x00testbed\x00\x00\x00\x00\x00";
    bytes[6] = 0x40 | (bytes[6] & 0x0f);
    bytes[8] = 0x80 | (bytes[8] & 0x3f);
    bytes[15] = n;
    rerun::datatypes::Uuid { bytes }
}

/// Id number `n` as the viewer spells it in blueprint paths (hyphenated lower-case hex).
fn uuid_text(n: u8) -> String {
    let hex: String = uuid(n).bytes.iter().map(|b| format!("{b:02x}")).collect();
    format!("{}-{}-{}-{}-{}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

/// Logs a view (with its contents and, for a 3D view, its eye) and returns its path.
fn view(
    bp: &RecordingStream,
    ids: &mut Ids,
    class: &str,
    name: &str,
    origin: &str,
    contents: &[String],
    eye: Option<&EyeControls3D>,
) -> RecordingStreamResult<String> {
    let path = format!("view/{}", uuid_text(ids.next()));
    bp.log(
        format!("{path}/ViewContents"),
        &ViewContents::new(contents.iter().map(|q| QueryExpression(q.as_str().into()))),
    )?;
    bp.log(
        path.as_str(),
        &ViewBlueprint::new(ViewClass(class.into())).with_display_name(Name::from(name)).with_space_origin(origin),
    )?;
    if let Some(eye) = eye {
        bp.log(format!("{path}/EyeControls3D"), eye)?;
    }
    Ok(path)
}

/// Logs a container of `children` (blueprint paths) and returns its path.
fn container(
    bp: &RecordingStream,
    ids: &mut Ids,
    kind: ContainerKind,
    children: &[String],
    row_shares: Option<&[f32]>,
    active_tab: Option<String>,
) -> RecordingStreamResult<String> {
    let path = format!("container/{}", uuid_text(ids.next()));
    let mut arch =
        ContainerBlueprint::new(kind).with_contents(children.iter().map(|c| IncludedContent::from(c.as_str())));
    if let Some(shares) = row_shares {
        arch = arch.with_row_shares(shares.iter().map(|&s| RowShare::from(s)));
    }
    if let Some(tab) = active_tab {
        arch = arch.with_active_tab(ActiveTab::from(tab.as_str()));
    }
    bp.log(path.as_str(), &arch)?;
    Ok(path)
}
