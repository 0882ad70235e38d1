//! `noise` of a synthetic SPM: the angular error model, in the vocabulary of SDFormat's
//! `<noise type="gaussian">` (Gazebo's sensors): a Gaussian drawn anew at every reading
//! (`stddev`), a bias drawn once per source for the run (`bias_mean`, `bias_stddev`), and an
//! optional slowly drifting bias (`dynamic_bias_stddev`, `dynamic_bias_correlation_time`).
//!
//! Why a bias per source: the seed's measured errors (IR 6.658 ± 3.996 deg, sound 7.894 ±
//! 4.63 deg) are errors across trials, one reading of a source against where it was. A sensor
//! whose every reading draws that error afresh makes a still source hop between the dome's
//! nodes, and every hop resets the pre-filter's habituation (spec 5); the seed's sensors
//! mislocated a source by much the same angle reading after reading.

use std::fmt;

use serde::de::{self, Deserializer, MapAccess, Visitor};
use serde::{Deserialize, Serialize};

/// The angular error model of an SPM, applied to every angle it reports (the azimuth, and
/// the elevation where it reports one), before quantisation to its resolution. Unset fields
/// take the defaults of the module's kind ([`super::Detects::noise_defaults`]).
///
/// In a scenario file either a table, `noise = { stddev = 1.0, bias_stddev = 6.7 }`, or a
/// number, `noise = 6.8`: the number keeps its meaning in the first releases, a per-reading
/// standard deviation with no bias, so older files give the same events as before.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, schemars::JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct NoiseSpec {
    /// Standard deviation of the Gaussian drawn anew at every reading, degrees (SDFormat
    /// `stddev`; default: by kind).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stddev: Option<f64>,
    /// Mean of the bias, degrees (SDFormat `bias_mean`; default: 0). Unlike Gazebo we do not
    /// flip its sign at random: a non-zero mean is a systematic offset, as a mis-mounted
    /// sensor has.
    #[serde(default)]
    pub bias_mean: f64,
    /// Standard deviation of the bias, degrees (SDFormat `bias_stddev`; default: by kind):
    /// drawn once per source the SPM reports and per run, so one source is mislocated by the
    /// same angle at every reading and the error varies from trial to trial.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bias_stddev: Option<f64>,
    /// Stationary standard deviation of a drifting bias, degrees (SDFormat
    /// `dynamic_bias_stddev`; default: 0, none): a first-order Gauss-Markov process per
    /// source, added to the bias.
    #[serde(default)]
    pub dynamic_bias_stddev: f64,
    /// Correlation time of the drifting bias, seconds (SDFormat
    /// `dynamic_bias_correlation_time`; default: 0, none). Must be positive when
    /// `dynamic_bias_stddev` is.
    #[serde(default)]
    pub dynamic_bias_correlation_time: f64,
}

impl NoiseSpec {
    /// The first releases' `noise = x`: a per-reading standard deviation and no bias.
    #[must_use]
    pub fn per_reading(stddev_deg: f64) -> Self {
        Self { stddev: Some(stddev_deg), bias_stddev: Some(0.0), ..Self::default() }
    }

    /// The field that is out of range, with its value, if any: standard deviations and the
    /// correlation time must be finite and >= 0, the mean finite, and a drifting bias needs a
    /// correlation time.
    #[must_use]
    pub fn invalid(&self) -> Option<(&'static str, f64)> {
        let non_negative = |x: f64| x.is_finite() && x >= 0.0;
        let checks = [
            ("stddev", self.stddev.unwrap_or(0.0), non_negative(self.stddev.unwrap_or(0.0))),
            ("bias_mean", self.bias_mean, self.bias_mean.is_finite()),
            ("bias_stddev", self.bias_stddev.unwrap_or(0.0), non_negative(self.bias_stddev.unwrap_or(0.0))),
            ("dynamic_bias_stddev", self.dynamic_bias_stddev, non_negative(self.dynamic_bias_stddev)),
            (
                "dynamic_bias_correlation_time",
                self.dynamic_bias_correlation_time,
                non_negative(self.dynamic_bias_correlation_time)
                    && (self.dynamic_bias_stddev == 0.0 || self.dynamic_bias_correlation_time > 0.0),
            ),
        ];
        checks.into_iter().find(|c| !c.2).map(|(name, value, _)| (name, value))
    }
}

/// What the schema says `noise` is: a number or the table.
#[derive(schemars::JsonSchema)]
#[serde(untagged)]
#[allow(dead_code)]
pub(crate) enum NoiseSchema {
    /// Per-reading standard deviation, degrees, and no bias (the first releases' `noise`).
    Stddev(f64),
    /// The SDFormat-style fields.
    Model(NoiseSpec),
}

/// The table form, with serde's own field checks (unknown fields named, with the valid ones).
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct NoiseTable {
    stddev: Option<f64>,
    #[serde(default)]
    bias_mean: f64,
    bias_stddev: Option<f64>,
    #[serde(default)]
    dynamic_bias_stddev: f64,
    #[serde(default)]
    dynamic_bias_correlation_time: f64,
}

impl<'de> Deserialize<'de> for NoiseSpec {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        struct NoiseVisitor;
        impl<'de> Visitor<'de> for NoiseVisitor {
            type Value = NoiseSpec;

            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str(
                    "a standard deviation in degrees, or a table of stddev, bias_mean, bias_stddev, \
                     dynamic_bias_stddev, dynamic_bias_correlation_time",
                )
            }

            fn visit_f64<E: de::Error>(self, v: f64) -> Result<NoiseSpec, E> {
                Ok(NoiseSpec::per_reading(v))
            }

            #[allow(clippy::cast_precision_loss)]
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<NoiseSpec, E> {
                Ok(NoiseSpec::per_reading(v as f64))
            }

            #[allow(clippy::cast_precision_loss)]
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<NoiseSpec, E> {
                Ok(NoiseSpec::per_reading(v as f64))
            }

            fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<NoiseSpec, A::Error> {
                let t = NoiseTable::deserialize(de::value::MapAccessDeserializer::new(map))?;
                Ok(NoiseSpec {
                    stddev: t.stddev,
                    bias_mean: t.bias_mean,
                    bias_stddev: t.bias_stddev,
                    dynamic_bias_stddev: t.dynamic_bias_stddev,
                    dynamic_bias_correlation_time: t.dynamic_bias_correlation_time,
                })
            }
        }
        deserializer.deserialize_any(NoiseVisitor)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct Holder {
        noise: NoiseSpec,
    }

    fn parse(text: &str) -> Result<NoiseSpec, String> {
        toml::from_str::<Holder>(text).map(|h| h.noise).map_err(|e| e.to_string())
    }

    #[test]
    fn a_number_is_the_old_per_reading_noise_and_a_table_the_sdformat_fields() {
        assert_eq!(parse("noise = 6.8").unwrap(), NoiseSpec::per_reading(6.8));
        assert_eq!(parse("noise = 2").unwrap(), NoiseSpec::per_reading(2.0));
        let n = parse("noise = { stddev = 1.0, bias_stddev = 6.7, dynamic_bias_stddev = 0.5, dynamic_bias_correlation_time = 10 }")
            .unwrap();
        assert_eq!(n.stddev, Some(1.0));
        assert_eq!(n.bias_stddev, Some(6.7));
        assert_eq!(n.bias_mean, 0.0);
        assert_eq!(n.dynamic_bias_correlation_time, 10.0);
        assert_eq!(parse("noise = {}").unwrap(), NoiseSpec::default(), "every field left to the kind's default");
    }

    #[test]
    fn a_misspelt_field_or_a_wrong_type_is_named() {
        let e = parse("noise = { bias_stdev = 1.0 }").unwrap_err();
        assert!(e.contains("bias_stdev") && e.contains("bias_stddev"), "{e}");
        let e = parse("noise = \"loud\"").unwrap_err();
        assert!(e.contains("a standard deviation in degrees"), "{e}");
    }

    #[test]
    fn out_of_range_fields_are_found() {
        assert_eq!(NoiseSpec::per_reading(-1.0).invalid(), Some(("stddev", -1.0)));
        let drift = NoiseSpec { dynamic_bias_stddev: 1.0, ..NoiseSpec::default() };
        assert_eq!(drift.invalid().map(|f| f.0), Some("dynamic_bias_correlation_time"));
        let ok = NoiseSpec { dynamic_bias_correlation_time: 5.0, ..drift };
        assert_eq!(ok.invalid(), None);
        assert_eq!(NoiseSpec { bias_mean: f64::NAN, ..ok }.invalid().map(|f| f.0), Some("bias_mean"));
    }
}
