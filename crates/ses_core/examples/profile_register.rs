//! Registration and focus at a steady state of about 10,000 live events, for profilers
//! (`valgrind --tool=callgrind target/release/examples/profile_register`).

use rand::rngs::StdRng;
use rand::{RngExt, SeedableRng};
use ses_core::{BindingOptions, EventInput, Ses, SesOptions};

fn main() {
    let frequency = std::env::args().nth(1).and_then(|a| a.parse().ok()).unwrap_or(14);
    let mut rng = StdRng::seed_from_u64(2);
    let mut ses = Ses::new(
        SesOptions { frequency: frequency.try_into().expect("a frequency"), ..SesOptions::default() },
        BindingOptions::default(),
    )
    .expect("valid options");
    let mut t = 0.0;
    let mut focus_nodes = 0_u64;
    for i in 0..60_000 {
        t += 1e-3;
        let spm = ["ir_motion", "sound_localization", "face_detection", "colour_segmentation"][i % 4];
        let input =
            EventInput::new(spm, "visual", rng.random_range(-180.0..180.0), Some(rng.random_range(-60.0..60.0)))
                .with_latency(0.2)
                .with_age_limit(10.0)
                .with_tags(["person"]);
        ses.post(input, t).expect("valid event");
        if i % 100 == 0
            && let Some(f) = {
                ses.advance(t).expect("time moves forward");
                ses.focus()
            }
        {
            focus_nodes += u64::from(f.node.get());
        }
    }
    println!("live {} focus checksum {focus_nodes}", ses.live_count());
}
