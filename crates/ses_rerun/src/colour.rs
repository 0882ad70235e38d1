//! Colours: a ramp for the dome's per-node values and a fixed palette for sensor modalities.

use rerun::Color;

/// The ramp's stops, dark to bright (close to matplotlib's "inferno", with a lifted floor so
/// an idle dome stays visible against a dark background).
const RAMP: [(f64, [u8; 3]); 5] =
    [(0.0, [40, 44, 62]), (0.25, [86, 30, 128]), (0.5, [188, 55, 84]), (0.75, [249, 142, 9]), (1.0, [252, 255, 164])];

/// The ramp's colour at `x`, clamped to [0, 1]; NaN gives the floor.
#[must_use]
pub fn ramp(x: f64) -> Color {
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    for pair in RAMP.windows(2) {
        let (x0, c0) = pair[0];
        let (x1, c1) = pair[1];
        if x <= x1 {
            let f = (x - x0) / (x1 - x0);
            let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
            return Color::from_rgb(mix(c0[0], c1[0]), mix(c0[1], c1[1]), mix(c0[2], c1[2]));
        }
    }
    let [r, g, b] = RAMP[RAMP.len() - 1].1;
    Color::from_rgb(r, g, b)
}

/// [`ramp`] through a 1024-entry table: the per-scan colouring of every dome node in four
/// layers is the recorder's hottest loop, and the colours are bytes anyway.
#[must_use]
pub fn ramp_table(x: f64) -> Color {
    static TABLE: std::sync::OnceLock<Vec<Color>> = std::sync::OnceLock::new();
    const STEPS: usize = 1023;
    let table = TABLE.get_or_init(|| (0..=STEPS).map(|i| ramp(i as f64 / STEPS as f64)).collect());
    let x = if x.is_nan() { 0.0 } else { x.clamp(0.0, 1.0) };
    // Truncating x * STEPS + 0.5 rounds to the nearest entry without calling `round`.
    table[(x * STEPS as f64 + 0.5) as usize]
}

/// Maps a non-negative unbounded value to [0, 1): `x / (x + half)`, so `half` lands in the
/// ramp's middle. A fixed mapping (not per-scan normalisation) keeps colours comparable
/// across time: a dome that holds one faint event does not light up like a busy one.
#[must_use]
pub fn saturate(x: f64, half: f64) -> f64 {
    if x.is_nan() || x <= 0.0 { 0.0 } else { x / (x + half) }
}

/// Colours of the modalities the spec names (section 8), and of their device names.
const KNOWN_MODALITIES: [(&str, [u8; 3]); 11] = [
    ("ir", [230, 75, 60]),
    ("infrared", [230, 75, 60]),
    ("sound", [60, 150, 240]),
    ("microphones", [60, 150, 240]),
    ("visual", [80, 200, 90]),
    ("cameras", [80, 200, 90]),
    ("camera", [80, 200, 90]),
    ("hand", [245, 170, 40]),
    ("arm", [170, 100, 220]),
    ("force", [240, 220, 70]),
    ("torque", [240, 220, 70]),
];

/// Colours for other modalities, handed out in order of first appearance.
const SPARE: [[u8; 3]; 8] = [
    [0, 190, 190],
    [220, 110, 170],
    [150, 150, 150],
    [140, 100, 60],
    [120, 210, 255],
    [190, 230, 90],
    [255, 120, 80],
    [110, 110, 230],
];

/// Assigns each modality a colour: fixed for known ones, then the spare palette in order of
/// first appearance (so the same run gives the same colours).
#[derive(Debug, Default)]
pub struct ModalityPalette {
    assigned: Vec<(String, [u8; 3])>,
    spare_used: usize,
}

impl ModalityPalette {
    /// The colour of `modality` as RGB bytes.
    pub fn rgb(&mut self, modality: &str) -> [u8; 3] {
        if let Some((_, rgb)) = KNOWN_MODALITIES.iter().find(|(m, _)| m.eq_ignore_ascii_case(modality)) {
            return *rgb;
        }
        if let Some((_, rgb)) = self.assigned.iter().find(|(m, _)| m == modality) {
            return *rgb;
        }
        let rgb = SPARE[self.spare_used % SPARE.len()];
        self.spare_used += 1;
        self.assigned.push((modality.to_owned(), rgb));
        rgb
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ramp_ends_at_its_stops() {
        assert_eq!(ramp(0.0), Color::from_rgb(40, 44, 62));
        assert_eq!(ramp(1.0), Color::from_rgb(252, 255, 164));
        assert_eq!(ramp(-3.0), ramp(0.0));
        assert_eq!(ramp(7.0), ramp(1.0));
        assert_eq!(ramp(f64::NAN), ramp(0.0));
    }

    #[test]
    fn the_table_matches_the_ramp_within_a_step() {
        assert_eq!(ramp_table(0.0), ramp(0.0));
        assert_eq!(ramp_table(1.0), ramp(1.0));
        assert_eq!(ramp_table(f64::NAN), ramp(0.0));
        for i in 0..=1000 {
            let x = f64::from(i) / 1000.0;
            let (a, b) = (ramp_table(x).to_array(), ramp(x).to_array());
            for c in 0..3 {
                assert!(a[c].abs_diff(b[c]) <= 1, "{x}: {a:?} vs {b:?}");
            }
        }
    }

    #[test]
    fn saturate_is_half_at_half() {
        assert!((saturate(2.0, 2.0) - 0.5).abs() < 1e-12);
        assert_eq!(saturate(-1.0, 1.0), 0.0);
        assert!(saturate(1e9, 1.0) < 1.0);
    }

    #[test]
    fn palette_is_stable_and_known_names_are_fixed() {
        let mut palette = ModalityPalette::default();
        assert_eq!(palette.rgb("ir"), [230, 75, 60]);
        let a = palette.rgb("lidar");
        let b = palette.rgb("radar");
        assert_ne!(a, b);
        assert_eq!(palette.rgb("lidar"), a);
    }
}
