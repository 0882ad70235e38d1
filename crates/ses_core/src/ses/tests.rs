//! Unit tests of the facade that read its parts' private state.

use super::Ses;
use crate::salience::NodeSums;
use crate::{BindingOptions, EventInput, SesOptions, SpmAttention, reference};

/// Posts come in frames, many at one time stamp, and a post at the time of the last
/// advance skips the purge. Whatever the mix of stamps, age limits (some shorter than the
/// step between stamps, some shortened after the post) and frame sizes, nothing live is
/// ever of age 1 or more, and the sums left are those of a recomputation.
#[test]
fn posts_at_one_time_stamp_leave_nothing_expired_live() {
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).expect("valid options");
    let mut state = 0x2545_f491_4f6c_dd1d_u64;
    let mut next = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let (mut t, mut last_post) = (0.0, f64::NEG_INFINITY);
    let mut ids = Vec::new();
    for frame in 0..2_000 {
        t += if next() < 0.2 { 0.0 } else { 0.05 * next() };
        for _ in 0..(next() * 6.0) as usize {
            let age_limit = if next() < 0.5 { 0.01 + 0.1 * next() } else { 0.5 + 2.0 * next() };
            let input = EventInput::new("ir_motion", "ir", 360.0 * next() - 180.0, Some(120.0 * next() - 60.0))
                .with_latency(0.01 * next())
                .with_age_limit(age_limit);
            if let Ok(id) = ses.post(input, t) {
                ids.push(id);
                last_post = t;
            }
        }
        if frame % 7 == 0
            && let Some(&id) = ids.get((next() * ids.len() as f64) as usize)
        {
            let _ = ses.set_age_limit(id, 0.005 + 0.05 * next());
        }
        assert_eq!(ses.now(), last_post, "frame {frame}");
        assert!(ses.events().all(|e| e.age(last_post) < 1.0), "frame {frame}: an expired event is live");
        assert_eq!(ses.events().count(), ses.live_count(), "frame {frame}");
    }
    let (incremental, scratch) = (ses.salience(), reference::salience(&ses));
    for (k, (a, b)) in incremental.iter().zip(&scratch).enumerate() {
        assert!((a - b).abs() <= 1e-9 * b.abs().max(1e-12), "node {k}: {a} vs {b}");
    }
}

/// The kernel tables of the SES-wide width and of each SPM's own are there before the
/// first post (which would otherwise build them, a table of the whole dome each); a post
/// of a configured width adds none, an azimuth-only one (half the width) adds its own.
#[test]
fn the_configured_kernels_are_built_with_the_ses() {
    let mut options = SesOptions::default();
    options.spm.insert("face_detection".into(), SpmAttention { a_i: Some(50.0), ..SpmAttention::default() });
    options.spm.insert("ir_motion".into(), SpmAttention { a_i: Some(options.a_i), ..SpmAttention::default() });
    let mut ses = Ses::new(options, BindingOptions::default()).unwrap();
    let tables = |ses: &Ses| ses.spreads.kernel_tables();
    assert_eq!(tables(&ses), 2);
    ses.post(EventInput::new("face_detection", "visual", 10.0, Some(0.0)), 1.0).unwrap();
    ses.post(EventInput::new("colour_segmentation", "visual", 10.0, Some(0.0)), 1.0).unwrap();
    assert_eq!(tables(&ses), 2);
    ses.post(EventInput::new("sound_localization", "sound", 10.0, None), 1.0).unwrap();
    assert_eq!(tables(&ses), 3);
}

fn sums_bits(ses: &Ses) -> Vec<[u64; 8]> {
    let bits = |n: &NodeSums| {
        [n.pq_hi[0], n.pq_hi[1], n.pq_lo[0], n.pq_lo[1], n.c.hi, n.c.lo, f64::from(n.reach), n.epoch].map(f64::to_bits)
    };
    ses.field.sums.iter().map(bits).collect()
}

/// The linear-decay epoch moves per node, when an event is added there: a step of the
/// clock, however long, rewrites no node (a sweep of the dome would cost milliseconds at
/// N = 128), and salience stays exact across it.
#[test]
fn a_clock_step_rewrites_no_node_and_a_late_post_moves_only_its_nodes_epochs() {
    let mut ses = Ses::new(SesOptions::default(), BindingOptions::default()).unwrap();
    let landmark = EventInput::new("ir_motion", "ir", 30.0, Some(10.0)).with_age_limit(1e6);
    ses.post(landmark, 1.0).unwrap();
    let before = sums_bits(&ses);
    ses.advance(5_000.0).unwrap();
    assert_eq!(sums_bits(&ses), before);
    // A post beside the landmark, long after the epochs of the landmark's nodes: the nodes
    // it reaches, the landmark's among them, move their epochs to now's multiple of
    // 1024 s (4096 s); the others are left alone.
    ses.post(EventInput::new("ir_motion", "ir", 32.0, Some(10.0)).with_age_limit(1e6), 5_000.0).unwrap();
    let mut overlap = 0;
    for (b, a) in before.iter().zip(&sums_bits(&ses)) {
        let reach = |bits: &[u64; 8]| f64::from_bits(bits[6]);
        if reach(a) > reach(b) {
            assert_eq!(f64::from_bits(a[7]), 4_096.0);
            overlap += usize::from(reach(b) > 0.0);
        } else {
            assert_eq!(a, b);
        }
    }
    assert!(overlap > 0, "the two spreads overlap");
    let scratch = reference::salience(&ses);
    for (a, b) in ses.salience().iter().zip(&scratch) {
        assert!((a - b).abs() <= 1e-12 * b.abs().max(1e-300), "{a} vs {b}");
    }
}
