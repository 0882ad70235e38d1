//! Failures the randomized robustness suite found (issue 6), each kept as the smallest input
//! that showed it, named for what broke.

#![allow(clippy::unwrap_used)] // a test fails loudly on purpose

use ses_core::{AgeRule, BindingOptions, Decay, EventInput, Ses, SesOptions, TemporalBinder};

/// Generated seed 257: with exponential decay and an age rule, the focus of a scan was not
/// the most salient node of the map read after the scan. Not a fault of the focus: the age
/// rule lengthens the bound face event's age limit after the focus is chosen, which raises
/// its incidence (exp(-Age) with a longer limit). The focus is the most salient node of the
/// map it was chosen from; the robustness checker now skips that comparison when binding
/// can change the map (age rules, habit_boost, inhibition of return).
#[test]
fn seed_257_focus_is_the_most_salient_node_before_binding_effects() {
    let mut options = SesOptions {
        frequency: ses_core::Frequency::try_from(8).unwrap(),
        max_edges: 3,
        edge_factor: false,
        a_i: 255.53791851985216,
        decay: Decay::Exponential,
        scan_hz: 20.0,
        ..SesOptions::default()
    };
    options.habituation.on = false;
    let binding = BindingOptions {
        age_rules: vec![AgeRule { when: vec!["face".into()], factor: 1.5716414695352234 }],
        temporal: TemporalBinder::Dissertation,
        t_b: 3.1710488569697413,
        ..BindingOptions::default()
    };
    let mut ses = Ses::new(options, binding).unwrap();
    let mut changed_after_focus = false;
    let face = EventInput::new("face_detection", "visual", 29.73175279061733, Some(-5.927573814099355))
        .with_latency(1.2987291416363682)
        .with_age_limit(60.0)
        .with_confidence(1.0)
        .with_tags(["face"]);
    let ir = EventInput::new("ir_motion", "ir", 31.902383723624126, Some(-19.475873014737985))
        .with_latency(0.5375572689188868)
        .with_age_limit(1.0)
        .with_confidence(0.6108894624447607);
    let mut k = 0;
    let mut t = 0.0;
    let mut posted = [false; 2];
    while t < 3.0 {
        t = f64::from(k) / 20.0;
        if !posted[0] && t >= 1.5744420947633204 {
            ses.post(face.clone(), 1.5744420947633204).unwrap();
            posted[0] = true;
        }
        if !posted[1] && t >= 1.7443315658622454 {
            ses.post(ir.clone(), 1.7443315658622454).unwrap();
            ses.post(ir.clone(), 1.7443315658622454).unwrap();
            posted[1] = true;
        }
        let focus = {
            ses.advance(t).unwrap();
            ses.focus()
        };
        let salience = ses.salience();
        let scratch = ses_core::reference::salience(&ses);
        let best = scratch.iter().copied().fold(0.0_f64, f64::max);
        let scan = ses.scan(t).unwrap();
        assert_eq!(scan.focus, focus, "the scan's focus is the focus at the same time");
        changed_after_focus |= ses.salience() != salience;
        match focus {
            Some(f) => {
                assert!(
                    scratch[f.node.get() as usize] >= best * (1.0 - 1e-12),
                    "t = {t}: focus {:?} has {} (incremental {}), the best node has {best}",
                    f.node,
                    scratch[f.node.get() as usize],
                    salience[f.node.get() as usize]
                );
            }
            None => assert_eq!(best, 0.0, "t = {t}: no focus, the best node has {best}"),
        }
        k += 1;
    }
    assert!(changed_after_focus, "the age rule changed the map after a focus (what the checker saw)");
}
