//! Experiment 7, against Deniz et al. (seed Fig. 16): a person and an object, both seen by
//! the simulated ISAC; then the person speaks, and the sound must move the focus of attention
//! to the person. Variants place the two at random (20-35 deg apart, both in view).

use std::sync::Arc;

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use ses_core::Dome;
use ses_sim::scenario::{GazePoint, Scenario};

use super::attention::Timeline;
use super::position_m;
use crate::run_log::{RunLog, log_run};
use crate::score::{self, BindingScore};
use crate::stats::{Rate, mean};
use crate::{ReportError, ReportOptions, load_scenario, par_map, trial_seed};

/// Two edges of the N = 14 dome, degrees: how far a sound reading can be from the face and
/// still reach its node at max_edges 2.
pub const NEAR_DEG: f64 = 9.0;

/// One run, as scored.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Outcome {
    /// The source the focus was on just before the sound started.
    pub before: Option<String>,
    /// Seconds from the sound's first detection to a focus on the person with the person's
    /// face among its contributors (`None`: never).
    pub to_person_secs: Option<f64>,
    /// Seconds from the sound's first detection to a focus whose largest share is the
    /// person's (face or sound), `None`: never.
    pub to_person_any_secs: Option<f64>,
    /// Whether the focus was on the person (with the face) at the end of the run.
    pub on_person_at_end: bool,
    /// Azimuth of the first sound event minus that of the person's first face event, degrees.
    pub sound_error_deg: f64,
    /// Share of the object's colour events that came in fresh (H = 1: the pre-filter's count
    /// reset: the reading left its place, or the module's turn with the cameras came after a
    /// pause longer than the habituation window).
    pub object_fresh_share: f64,
    /// The same for the person's face events.
    pub face_fresh_share: f64,
    /// Whether the focus was on the object at any scan before the sound.
    pub object_ever_before: bool,
}

impl Outcome {
    /// The seed's condition: before the sound the focus was on the object.
    #[must_use]
    pub fn object_before(&self) -> bool {
        self.before.as_deref().is_some_and(|b| b != "person")
    }

    /// The seed's claim on this run: the condition held and the sound moved the focus to the
    /// person's face.
    #[must_use]
    pub fn moved_by_sound(&self) -> bool {
        self.object_before() && self.to_person_secs.is_some()
    }
}

impl Outcome {
    fn of(rec: &RunLog) -> Self {
        let onset = rec.events.iter().find(|e| e.sensor == "sound").map_or(f64::INFINITY, |e| e.t_detect);
        let before = rec
            .scans
            .iter()
            .rfind(|s| s.t < onset)
            .and_then(|s| s.focus.as_ref())
            .and_then(|f| rec.focus_source(f))
            .map(str::to_owned);
        let on_person = |scan: &crate::run_log::ScanRecord| {
            scan.focus.as_ref().is_some_and(|f| {
                rec.focus_source(f) == Some("person")
                    && f.contributors.iter().any(|(id, _)| rec.event(*id).is_some_and(|e| e.spm == "face_detection"))
            })
        };
        let to_person_secs = rec.scans.iter().filter(|s| s.t >= onset).find(|s| on_person(s)).map(|s| s.t - onset);
        let to_person_any_secs = rec
            .scans
            .iter()
            .filter(|s| s.t >= onset)
            .find(|s| s.focus.as_ref().and_then(|f| rec.focus_source(f)) == Some("person"))
            .map(|s| s.t - onset);
        let on_person_at_end = rec.scans.last().is_some_and(on_person);
        let az = |spm: &str| rec.events.iter().find(|e| e.spm == spm).map_or(f64::NAN, |e| e.az_deg);
        let sound_error_deg = super::angle_diff_deg(az("sound_localization"), az("face_detection"));
        let fresh = |spm: &str| {
            let h: Vec<f64> = rec.events.iter().filter(|e| e.spm == spm).map(|e| e.habituation).collect();
            h.iter().filter(|&&h| h >= 0.999).count() as f64 / h.len().max(1) as f64
        };
        Self {
            before,
            to_person_secs,
            to_person_any_secs,
            on_person_at_end,
            sound_error_deg,
            object_fresh_share: fresh("colour_segmentation"),
            face_fresh_share: fresh("face_detection"),
            object_ever_before: rec.scans.iter().any(|s| {
                s.t < onset && s.focus.as_ref().and_then(|f| rec.focus_source(f)).is_some_and(|src| src != "person")
            }),
        }
    }
}

/// Experiment 7's result.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DenizResult {
    /// The file's run.
    pub network: Timeline,
    /// Its outcome.
    pub outcome: Outcome,
    /// Binding scores of the file's run.
    pub binding: BindingScore,
    /// Variants in which the focus was on the object before the sound.
    pub variants_object_before: Rate,
    /// Variants in which the focus reached the person after the sound.
    pub variants_reached_person: Rate,
    /// Of the variants with the focus on the object before the sound, those in which the
    /// sound moved it to the person.
    pub variants_moved_by_sound: Rate,
    /// Over all variants: the condition held and the sound moved the focus to the face.
    pub variants_moved_overall: Rate,
    /// Variants in which the focus was on the object at any time before the sound: the
    /// condition could have been met by timing the sound.
    pub variants_object_ever: Rate,
    /// The same, counting a focus on the sound alone (the person's, but away from the face).
    pub variants_moved_by_sound_any: Rate,
    /// Of the variants with the focus on the object before the sound and the sound read within
    /// two edges (9 deg) of the face, those in which the sound moved the focus to the face.
    pub variants_moved_when_near: Rate,
    /// The same with the sound read further than 9 deg from the face.
    pub variants_moved_when_far: Rate,
    /// Mean seconds from the sound to the person, where reached.
    pub mean_to_person_secs: f64,
    /// Mean share of the object's colour events that came in fresh, over the variants.
    pub mean_object_fresh_share: f64,
    /// Of the object-first variants, the sound moved the focus to the face in this many when
    /// at most a quarter of the object's events came in fresh.
    pub variants_moved_when_habituated: Rate,
    /// Every variant.
    pub variants: Vec<Outcome>,
    /// The same placements by the spec's same-node rule alone (`same_place_deg` removed):
    /// the condition held in this many.
    pub node_only_object_before: Rate,
    /// By the same-node rule: the condition held and the sound moved the focus to the face.
    pub node_only_moved_overall: Rate,
}

impl DenizResult {
    /// Whether the seed's claim is reproduced: the file's run shows it (the focus on the
    /// object, then on the person's face after the sound), the sound moved the focus in most
    /// placements where the condition held, and no less often when read near the face (when
    /// both groups have placements).
    #[must_use]
    pub fn reproduced(&self) -> bool {
        let (near, far) = (&self.variants_moved_when_near, &self.variants_moved_when_far);
        self.outcome.moved_by_sound()
            && self.variants_moved_by_sound.p > 0.5
            && (near.n == 0 || far.n == 0 || near.p >= far.p)
    }
}

/// The world of the variant with this seed: the person and the object placed at random.
#[must_use]
pub fn place(base: &Scenario, seed: u64) -> Scenario {
    let mut rng = StdRng::seed_from_u64(seed);
    let az_person = rng.random_range(-25.0..25.0);
    let sep = rng.random_range(20.0..35.0);
    let az_object = if rng.random_bool(0.5) { az_person + sep } else { az_person - sep };
    let el_person = rng.random_range(-3.0..3.0);
    let el_object = rng.random_range(-20.0..0.0);
    let mut s = base.clone();
    for source in &mut s.sources {
        source.position = if source.name == "person" {
            position_m(rng.random_range(1.3..2.0), az_person, el_person)
        } else {
            position_m(rng.random_range(0.9..1.5), az_object, el_object)
        };
    }
    if let Some(robot) = &mut s.robot {
        robot.head.script =
            vec![GazePoint { at: 0.0, az: (az_person + az_object) / 2.0, el: (el_person + el_object) / 2.0 }];
    }
    s
}

/// Runs experiment 7.
///
/// # Errors
/// A scenario or run failure.
pub fn run(options: &ReportOptions, dome: &Arc<Dome>) -> Result<DenizResult, ReportError> {
    let base = load_scenario("deniz.toml")?;
    let seed = trial_seed(options.seed, "deniz", 0);
    let rec = log_run(&base, seed, dome)?;
    let mut node_only = base.clone();
    for spm in node_only.ses.spm.values_mut() {
        spm.same_place_deg = None;
    }
    let pairs = par_map(options.trials.variants, options.jobs, |i| {
        let seed = trial_seed(options.seed, "deniz-variant", i);
        let with = Outcome::of(&log_run(&place(&base, seed), seed, dome)?);
        Ok((with, Outcome::of(&log_run(&place(&node_only, seed), seed, dome)?)))
    })?;
    let (variants, by_node): (Vec<Outcome>, Vec<Outcome>) = pairs.into_iter().unzip();
    let object_before = Outcome::object_before;
    let reached: Vec<f64> = variants.iter().filter_map(|o| o.to_person_secs).collect();
    Ok(DenizResult {
        network: Timeline::of(&rec),
        outcome: Outcome::of(&rec),
        binding: score::binding(&rec),
        variants_object_before: Rate::of(variants.iter().map(object_before)),
        variants_reached_person: Rate::of(variants.iter().map(|o| o.to_person_secs.is_some())),
        variants_moved_overall: Rate::of(variants.iter().map(Outcome::moved_by_sound)),
        variants_object_ever: Rate::of(variants.iter().map(|o| o.object_ever_before)),
        variants_moved_by_sound: Rate::of(
            variants.iter().filter(|o| object_before(o)).map(|o| o.to_person_secs.is_some()),
        ),
        variants_moved_by_sound_any: Rate::of(
            variants.iter().filter(|o| object_before(o)).map(|o| o.to_person_any_secs.is_some()),
        ),
        variants_moved_when_near: Rate::of(
            variants
                .iter()
                .filter(|o| object_before(o) && o.sound_error_deg.abs() <= NEAR_DEG)
                .map(|o| o.to_person_secs.is_some()),
        ),
        variants_moved_when_far: Rate::of(
            variants
                .iter()
                .filter(|o| object_before(o) && o.sound_error_deg.abs() > NEAR_DEG)
                .map(|o| o.to_person_secs.is_some()),
        ),
        mean_to_person_secs: mean(&reached),
        mean_object_fresh_share: mean(&variants.iter().map(|o| o.object_fresh_share).collect::<Vec<_>>()),
        variants_moved_when_habituated: Rate::of(
            variants
                .iter()
                .filter(|o| object_before(o) && o.object_fresh_share <= 0.25)
                .map(|o| o.to_person_secs.is_some()),
        ),
        variants,
        node_only_object_before: Rate::of(by_node.iter().map(Outcome::object_before)),
        node_only_moved_overall: Rate::of(by_node.iter().map(Outcome::moved_by_sound)),
    })
}
