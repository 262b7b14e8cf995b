//! `pvgrasp quality GRASP.json... [--mu 0.5] [--cone-edges 8]`: Q1, Q2, Q3 (INTERFACE.md,
//! "Grasp quality, exactly") of grasps written by `plan` or by any other planner in the same
//! format, one `{"q1":..,"q2":..,"q3":..}` line per file on stdout, in the order given.
//!
//! Every file is read and checked before anything is printed, so a bad file gives one
//! `error:` line naming it and the field, exit status 2, and no output at all. Files are
//! measured in parallel (rayon), so large batches use every core.

use anyhow::{anyhow, Context, Result};
use pvgrasp::quality::{grasp_quality, QualityOptions};
use pvgrasp::Vec3;
use rayon::prelude::*;
use serde_json::Value;
use std::path::PathBuf;

/// μ and m of Q3.
#[derive(clap::Args, Clone, Debug)]
pub struct QualityArgs {
    /// μ, the friction coefficient of Q3's cones [default: 0.5, or --config's].
    #[arg(long, value_parser = super::options::non_negative)]
    pub mu: Option<f64>,
    /// m, the edges of each linearised friction cone (≥ 3) [default: 8, or --config's].
    #[arg(long, value_parser = clap::value_parser!(u32).range(3..))]
    pub cone_edges: Option<u32>,
}

impl QualityArgs {
    /// The flags over `base`.
    pub fn over(&self, base: QualityOptions) -> QualityOptions {
        QualityOptions {
            mu: self.mu.unwrap_or(base.mu),
            cone_edges: self.cone_edges.map_or(base.cone_edges, |m| m as usize),
        }
    }
}

#[derive(clap::Args)]
pub struct Args {
    /// grasp.json files (INTERFACE.md): `contacts` (position, normal) and `object`
    /// (center_of_mass, max_radius) are read.
    #[arg(required = true)]
    pub grasps: Vec<PathBuf>,
    #[command(flatten)]
    pub quality: QualityArgs,
}

/// What Q1–Q3 need of a grasp.json: contact positions (m), outward normals, the centre of mass
/// (m) and the largest radius ρ (m).
#[derive(Debug, PartialEq)]
pub struct GraspInput {
    pub positions: Vec<Vec3>,
    pub normals: Vec<Vec3>,
    pub center: Vec3,
    pub radius: f64,
}

/// A JSON array of three finite numbers at `field`.
fn vector(v: &Value, field: &str) -> Result<Vec3, String> {
    let bad = || format!("{field}: expected [x, y, z], three finite numbers");
    let a = v.as_array().filter(|a| a.len() == 3).ok_or_else(bad)?;
    let mut out = [0.0; 3];
    for (o, x) in out.iter_mut().zip(a) {
        *o = x.as_f64().filter(|x| x.is_finite()).ok_or_else(bad)?;
    }
    Ok(Vec3::from(out))
}

/// Reads the fields Q1–Q3 need from grasp.json `text`; the error names the field.
pub fn parse_grasp(text: &str) -> Result<GraspInput, String> {
    let root: Value = serde_json::from_str(text).map_err(|e| format!("not JSON: {e}"))?;
    let object = root.get("object").ok_or("object: missing")?;
    let center = vector(
        object.get("center_of_mass").unwrap_or(&Value::Null),
        "object.center_of_mass",
    )?;
    let radius = object
        .get("max_radius")
        .and_then(Value::as_f64)
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or("object.max_radius: expected a number > 0")?;
    let contacts = root
        .get("contacts")
        .and_then(Value::as_array)
        .filter(|c| !c.is_empty())
        .ok_or("contacts: expected a non-empty array")?;
    let mut positions = Vec::with_capacity(contacts.len());
    let mut normals = Vec::with_capacity(contacts.len());
    for (i, c) in contacts.iter().enumerate() {
        let field = |name: &str| format!("contacts[{i}].{name}");
        positions.push(vector(
            c.get("position").unwrap_or(&Value::Null),
            &field("position"),
        )?);
        let n = vector(c.get("normal").unwrap_or(&Value::Null), &field("normal"))?;
        if n.norm() < 1e-12 {
            return Err(format!("{}: the normal has zero length", field("normal")));
        }
        normals.push(n);
    }
    Ok(GraspInput {
        positions,
        normals,
        center,
        radius,
    })
}

pub fn run(args: Args) -> Result<()> {
    let opts = args.quality.over(QualityOptions::default());
    let lines: Vec<String> = args
        .grasps
        .par_iter()
        .map(|path| {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("{}: cannot read", path.display()))?;
            let g = parse_grasp(&text).map_err(|e| anyhow!("{}: {e}", path.display()))?;
            let q = grasp_quality(&g.positions, &g.normals, &g.center, g.radius, &opts)
                .map_err(|e| anyhow!("{}: {e}", path.display()))?;
            Ok(serde_json::json!({"q1": q.q1, "q2": q.q2, "q3": q.q3}).to_string())
        })
        .collect::<Result<_>>()?;
    for line in lines {
        println!("{line}");
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    const GOOD: &str = r#"{"object": {"center_of_mass": [0, 0, 0.05], "max_radius": 0.04},
        "contacts": [{"position": [0.04, 0, 0.05], "normal": [1, 0, 0]},
                     {"position": [-0.04, 0, 0.05], "normal": [-1, 0, 0]}]}"#;

    #[test]
    fn a_grasp_reads_and_a_bad_field_is_named() {
        let g = parse_grasp(GOOD).unwrap();
        assert_eq!(g.positions.len(), 2);
        assert_eq!(g.radius, 0.04);
        let cases = [
            (
                GOOD.replace("\"max_radius\": 0.04", "\"max_radius\": 0"),
                "object.max_radius",
            ),
            (
                GOOD.replace("[-1, 0, 0]", "[0, 0, 0]"),
                "contacts[1].normal",
            ),
            (
                GOOD.replace("[0.04, 0, 0.05]", "[0.04, 0]"),
                "contacts[0].position",
            ),
            (
                GOOD.replace("\"center_of_mass\"", "\"centre\""),
                "object.center_of_mass",
            ),
            ("[]".to_string(), "object"),
            ("{".to_string(), "not JSON"),
        ];
        for (text, field) in cases {
            let e = parse_grasp(&text).unwrap_err();
            assert!(e.starts_with(field), "{e}");
        }
    }

    proptest! {
        /// Any text, and any JSON value in any field: a grasp or an error, never a panic.
        #[test]
        fn any_text_is_read_or_refused(text in ".{0,200}") {
            let _ = parse_grasp(&text);
        }

        #[test]
        fn any_value_in_a_field_is_read_or_refused(
            field in prop::sample::select(vec!["[0.04, 0, 0.05]", "[1, 0, 0]", "0.04", "[0, 0, 0.05]"]),
            value in prop_oneof![
                Just("null".to_string()), Just("[]".to_string()), Just("\"x\"".to_string()),
                any::<f64>().prop_map(|v| format!("[{v}, 0, 0]")),
                any::<i64>().prop_map(|v| v.to_string()),
                Just("[1e400, 0, 0]".to_string()),
            ],
        ) {
            let text = GOOD.replacen(field, &value, 1);
            if let Ok(g) = parse_grasp(&text) {
                prop_assert!(g.radius > 0.0 && g.center.iter().all(|v| v.is_finite()));
                let q = grasp_quality(&g.positions, &g.normals, &g.center, g.radius, &QualityOptions::default());
                if let Ok(q) = q {
                    prop_assert!(q.q1.is_finite() && q.q2.is_finite() && q.q3.is_finite());
                }
            }
        }
    }
}
