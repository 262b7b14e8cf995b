//! `--config FILE.toml`: every parameter of the pipeline, with the paper's values as defaults
//! (§VII-A) and the ones pvgrasp adds; `plan --print-config` prints the effective one.
//!
//! Tables: `[membrane]` (k = stiffness, b = damping, F_a = repulsion, ε = decay, n_m =
//! meridians, n_p = parallels, ...), `[reconstruction]`, `[preshape]` (the hand preshape),
//! `[planner]` (δ_f = safety_distance, ...), `[gains]` (k_Π = k_plane, k_e = k_equilateral,
//! k_a = k_area, k_cm, k_orientation, ε_f = epsilon_f), `[barrier]`, `[trajectory]`,
//! `[quality]` (μ = mu and m = cone_edges of Q3), `[grip]` (the object's mass, μ, the
//! smallest normal force and `[grip.disturbance]`, the margin of the grip forces); top-level
//! `mode`, `fingers` and `stations` (the n_img layout of `run`). An unknown key or a value out
//! of its range is an error that names it.

use anyhow::{anyhow, bail, Context, Result};
use pvgrasp::grasp::Mode;
use pvgrasp::grip::GripOptions;
use pvgrasp::hand::{BarrierGains, PreshapeOptions};
use pvgrasp::membrane::MembraneParams;
use pvgrasp::planner::{Gains, PlannerParams};
use pvgrasp::quality::QualityOptions;
use pvgrasp::reconstruction::ReconstructionOptions;
use pvgrasp::trajectory::TrajectoryParams;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The whole configuration.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Config {
    pub mode: Mode,
    /// The grasping fingers by name or index (default: the hand's first `--fingers`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub fingers: Option<Vec<String>>,
    /// The camera stations of `run` (`paper13`, or a layout such as `top+ring:8@45`).
    pub stations: String,
    pub membrane: MembraneParams,
    pub reconstruction: ReconstructionOptions,
    pub preshape: PreshapeOptions,
    pub planner: PlannerParams,
    pub gains: Gains,
    pub barrier: BarrierGains,
    pub trajectory: TrajectoryParams,
    pub quality: QualityOptions,
    pub grip: GripOptions,
}

impl Default for Config {
    fn default() -> Self {
        Self {
            mode: Mode::Parallel,
            fingers: None,
            stations: "paper13".into(),
            membrane: MembraneParams::default(),
            reconstruction: ReconstructionOptions::default(),
            preshape: PreshapeOptions::default(),
            planner: PlannerParams::default(),
            gains: Gains::default(),
            barrier: BarrierGains::default(),
            trajectory: TrajectoryParams::default(),
            quality: QualityOptions::default(),
            grip: GripOptions::default(),
        }
    }
}

/// A value's allowed range.
#[derive(Clone, Copy)]
enum Range {
    /// > 0.
    Positive,
    /// In (0, 1].
    Fraction,
    /// > 0 and < the bound.
    Below(f64),
    /// ≥ the bound.
    AtLeast(f64),
}

/// The keys with a range narrower than finite and ≥ 0 (which every number must be).
const RANGES: &[(&str, Range)] = &[
    ("membrane.meridians", Range::AtLeast(3.0)),
    ("membrane.parallels", Range::AtLeast(3.0)),
    ("membrane.stiffness", Range::Positive),
    ("membrane.damping", Range::Positive),
    ("membrane.decay", Range::Fraction),
    ("membrane.dt", Range::Positive),
    ("membrane.rest_speed", Range::Positive),
    ("membrane.max_steps", Range::AtLeast(1.0)),
    ("membrane.over_relaxation", Range::Below(2.0)),
    ("membrane.contact_tolerance", Range::Positive),
    ("membrane.max_stride", Range::Positive),
    ("preshape.rolls", Range::AtLeast(1.0)),
    ("preshape.standoff_step", Range::Positive),
    ("preshape.plane_step", Range::Positive),
    ("preshape.max_plane_shift", Range::Fraction),
    ("planner.max_iterations", Range::AtLeast(1.0)),
    ("planner.reach_tolerance", Range::Positive),
    ("planner.refine_rate", Range::Positive),
    ("planner.refine_max_step", Range::Positive),
    ("gains.epsilon_f", Range::Positive),
    ("trajectory.step_time", Range::Positive),
    ("trajectory.smoothing", Range::Fraction),
    ("trajectory.samples_per_step", Range::AtLeast(1.0)),
    ("trajectory.closing_time", Range::Positive),
    ("trajectory.closing_samples", Range::AtLeast(1.0)),
    ("trajectory.max_fingertip_speed", Range::Positive),
    ("quality.cone_edges", Range::AtLeast(3.0)),
    ("grip.mass", Range::Positive),
    ("grip.friction_safety", Range::AtLeast(1.0)),
];

impl Config {
    /// Reads `path` over the defaults.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("{}: cannot read", path.display()))?;
        let config: Config = toml::from_str(&text).map_err(|e| {
            let line = e
                .span()
                .map(|s| format!("line {}: ", text[..s.start].lines().count().max(1)))
                .unwrap_or_default();
            anyhow!(
                "{}: {line}{}",
                path.display(),
                e.message().replace('\n', " ")
            )
        })?;
        config
            .check()
            .map_err(|e| anyhow!("{}: {e}", path.display()))?;
        Ok(config)
    }

    /// Every number finite and ≥ 0, and within its key's range (see `RANGES`).
    pub fn check(&self) -> Result<()> {
        let value = toml::Value::try_from(self).expect("the configuration serialises");
        let mut leaves = Vec::new();
        numbers(&value, String::new(), &mut leaves);
        for (key, v) in leaves {
            if !(v.is_finite() && v >= 0.0) {
                bail!("{key} = {v} must be a finite number ≥ 0");
            }
            let Some((_, range)) = RANGES.iter().find(|(k, _)| *k == key) else {
                continue;
            };
            let ok = match range {
                Range::Positive => v > 0.0,
                Range::Fraction => v > 0.0 && v <= 1.0,
                Range::Below(b) => v > 0.0 && v < *b,
                Range::AtLeast(b) => v >= *b,
            };
            if !ok {
                let want = match range {
                    Range::Positive => "> 0".to_string(),
                    Range::Fraction => "in (0, 1]".to_string(),
                    Range::Below(b) => format!("in (0, {b})"),
                    Range::AtLeast(b) => format!("≥ {b}"),
                };
                bail!("{key} = {v} must be {want}");
            }
        }
        Ok(())
    }

    /// The configuration as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string(self).expect("the configuration serialises")
    }
}

/// Every number in `value` with its dotted key.
fn numbers(value: &toml::Value, key: String, out: &mut Vec<(String, f64)>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let path = if key.is_empty() {
                    k.clone()
                } else {
                    format!("{key}.{k}")
                };
                numbers(v, path, out);
            }
        }
        toml::Value::Float(f) => out.push((key, *f)),
        toml::Value::Integer(i) => out.push((key, *i as f64)),
        _ => {}
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    #[test]
    fn the_defaults_pass_their_own_check_and_read_back() {
        let c = Config::default();
        c.check().unwrap();
        let back: Config = toml::from_str(&c.to_toml()).unwrap();
        assert_eq!(back.to_toml(), c.to_toml());
        // the paper's values (§VII-A)
        assert_eq!(back.membrane.stiffness, 1.0);
        assert_eq!(back.membrane.repulsion, 0.1);
        assert_eq!(back.membrane.decay, 0.9);
        assert_eq!(back.gains.epsilon_f, 0.002);
        assert_eq!(back.planner.safety_distance, 0.02);
    }

    /// Every key of the defaults, as (table, key) pairs.
    fn keys() -> Vec<(String, String)> {
        let value = toml::Value::try_from(Config::default()).unwrap();
        let mut out = Vec::new();
        for (table, v) in value.as_table().unwrap() {
            match v.as_table() {
                Some(t) => out.extend(t.keys().map(|k| (table.clone(), k.clone()))),
                None => out.push((String::new(), table.clone())),
            }
        }
        out
    }

    proptest::proptest! {
        /// Any value for any key, or any text at all: a configuration or an error, never a
        /// panic; an accepted one passes its own check and prints as TOML that reads back.
        #[test]
        fn any_value_or_text_is_read_or_refused(
            pick in 0usize..1000,
            value in proptest::prop_oneof![
                proptest::num::f64::ANY.prop_map(|v| format!("{v:?}")),
                (-5i64..100_000).prop_map(|v| v.to_string()),
                "[a-z\"\\[\\] =.0-9]{0,12}",
                proptest::bool::ANY.prop_map(|b| b.to_string()),
            ],
            junk in "\\PC{0,40}",
        ) {
            let keys = keys();
            let (table, key) = &keys[pick % keys.len()];
            let text = if table.is_empty() {
                format!("{key} = {value}\n")
            } else {
                format!("[{table}]\n{key} = {value}\n")
            };
            for text in [text, junk.to_string()] {
                if let Ok(c) = toml::from_str::<Config>(&text) {
                    if c.check().is_ok() {
                        let back: Config = toml::from_str(&c.to_toml()).unwrap();
                        prop_assert_eq!(back.to_toml(), c.to_toml());
                    }
                }
            }
        }
    }

    #[test]
    fn a_value_out_of_range_is_named() {
        let mut c = Config::default();
        c.membrane.decay = 1.5;
        let e = c.check().unwrap_err().to_string();
        assert!(e.contains("membrane.decay"), "{e}");
        let mut c = Config::default();
        c.gains.k_cm = -1.0;
        assert!(c.check().unwrap_err().to_string().contains("gains.k_cm"));
        let mut c = Config::default();
        c.trajectory.step_time = f64::NAN;
        assert!(c
            .check()
            .unwrap_err()
            .to_string()
            .contains("trajectory.step_time"));
    }
}
