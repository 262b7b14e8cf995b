//! `pvgrasp eval CORPUS --out DIR [--shard K/N]`: for every object of a corpus (objects.json,
//! or a folder of OBJ/STL/PLY meshes), render its views, plan, execute the grasp in rapier3d
//! (as `run --simulate`) and measure the reconstruction against the true mesh; with three and
//! with four fingers unless `--fingers` or `--finger-set` names one hand. Writes, per object,
//! NAME-FINGERS/ (grasp.json, surface.ply, trajectory.csv; the rendered views are not kept),
//! and `eval.json` (INTERFACE.md) and `eval.md`. Objects run in parallel on every core; an
//! object that fails is reported (`status: failed`, `error`) and the others go on.
//!
//! `--shard K/N` evaluates only the cases (object, fingers) whose index in the corpus's order
//! is K − 1 modulo N; `pvgrasp eval --merge DIR... --out DIR` combines shards' outputs into
//! the eval.json and eval.md an unsharded run writes (the same rows in the same order and the
//! same summary; only measured times differ from run to run).

use super::plan::{PipelineArgs, Planned};
use super::run::{ObjectArgs, ObjectRun, SimArgs};
use super::write_json;
use crate::output::Staged;
use anyhow::{anyhow, bail, Context, Result};
use pvgrasp::capture::{capture, Capture, CaptureOptions};
use pvgrasp::fidelity::{distances_to_surface, Stats};
use pvgrasp::mesh::{load_mesh, Mesh, Solid};
use rayon::prelude::*;
use serde_json::{json, Value};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(clap::Args)]
pub struct Args {
    /// objects.json (name, file, genus0 per object) or a folder of meshes.
    #[arg(required_unless_present_any = ["merge", "print_config"], conflicts_with = "merge")]
    pub corpus: Option<PathBuf>,
    /// Evaluate only the K-th of N deterministic slices of the cases (1 ≤ K ≤ N).
    #[arg(long, value_parser = parse_shard)]
    pub shard: Option<(usize, usize)>,
    /// Combine these shards' output folders into --out instead of evaluating.
    #[arg(long, num_args = 1..)]
    pub merge: Vec<PathBuf>,
    #[command(flatten)]
    pub object: ObjectArgs,
}

/// Parses `K/N`.
fn parse_shard(s: &str) -> Result<(usize, usize), String> {
    let (k, n) = s.split_once('/').ok_or("expected K/N, e.g. 2/8")?;
    let (k, n): (usize, usize) = (
        k.parse()
            .map_err(|_| format!("{k:?} is not a shard number"))?,
        n.parse()
            .map_err(|_| format!("{n:?} is not a shard count"))?,
    );
    if n == 0 || k == 0 || k > n {
        return Err(format!("shard {k}/{n}: need 1 ≤ K ≤ N"));
    }
    Ok((k, n))
}

/// A corpus entry: its name, mesh file and whether it is genus 0 (unknown for a folder).
struct Entry {
    name: String,
    file: PathBuf,
    genus0: Option<bool>,
}

/// The corpus's objects, in order.
fn corpus(path: &Path) -> Result<Vec<Entry>> {
    if path.is_dir() {
        let mut files: Vec<PathBuf> = std::fs::read_dir(path)
            .with_context(|| format!("{}: cannot read the folder", path.display()))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| {
                let ext = p.extension().map(|e| e.to_string_lossy().to_lowercase());
                matches!(ext.as_deref(), Some("obj" | "stl" | "ply"))
            })
            .collect();
        files.sort();
        if files.is_empty() {
            bail!(
                "{}: no OBJ, STL or PLY meshes in the folder",
                path.display()
            );
        }
        return Ok(files
            .into_iter()
            .map(|f| Entry {
                name: f
                    .file_stem()
                    .unwrap_or_default()
                    .to_string_lossy()
                    .into_owned(),
                file: f,
                genus0: None,
            })
            .collect());
    }
    let v = read_json(path)?;
    let list = objects_of(&v, path)?;
    let base = path.parent().unwrap_or(Path::new("."));
    list.iter()
        .enumerate()
        .map(|(k, o)| {
            let field = |f: &str| {
                o[f].as_str().ok_or_else(|| {
                    anyhow!("{}: objects[{k}].{f}: expected a string", path.display())
                })
            };
            Ok(Entry {
                name: field("name")?.to_string(),
                file: base.join(field("file")?),
                genus0: o["genus0"].as_bool(),
            })
        })
        .collect()
}

pub fn run(args: Args) -> Result<()> {
    let Some((config, capture)) = args.object.config()? else {
        return Ok(());
    };
    let ObjectArgs {
        simulation,
        pipeline: p,
        ..
    } = &args.object;
    let out = p.outputs.out.as_ref().expect("clap requires --out");
    if !args.merge.is_empty() {
        return merge(&args.merge, out);
    }
    let corpus_path = args.corpus.as_ref().expect("clap requires CORPUS");
    let entries = corpus(corpus_path)?;
    let counts: Vec<u8> = if p.planning.fingers.is_some() || p.planning.finger_set.is_some() {
        vec![0]
    } else {
        vec![3, 4]
    };
    let hand = p.hand.load()?;
    let cases: Vec<(usize, &Entry, u8)> = entries
        .iter()
        .flat_map(|e| counts.iter().map(move |&n| (e, n)))
        .enumerate()
        .filter(|(i, _)| args.shard.is_none_or(|(k, n)| i % n == k - 1))
        .map(|(i, (e, n))| (i, e, n))
        .collect();
    let staged = Staged::new(out)?;
    let bar = crate::output::progress(cases.len() as u64, "eval");
    let sim = SimArgs {
        simulate: true,
        ..simulation.clone()
    };
    // the cases in objects: each object is loaded and rendered once for all its cases
    let mut groups: Vec<(&Entry, Vec<(usize, u8)>)> = Vec::new();
    for &(index, entry, n) in &cases {
        match groups.last_mut() {
            Some((e, list)) if std::ptr::eq(*e, entry) => list.push((index, n)),
            _ => groups.push((entry, vec![(index, n)])),
        }
    }
    let ctx = Cases {
        config: &config,
        pipeline: p,
        hand: &hand,
        capture: &capture,
        sim: &sim,
        root: staged.path(),
    };
    let rows: Vec<Value> = groups
        .par_iter()
        .flat_map_iter(|(entry, list)| evaluate_object(entry, list, &ctx, &|| bar.inc(1)))
        .collect();
    bar.finish_and_clear();
    let eval = eval_json(rows, args.shard);
    write_json(&staged.path().join("eval.json"), &eval)?;
    std::fs::write(staged.path().join("eval.md"), markdown(&eval))
        .with_context(|| format!("{}: cannot write eval.md", out.display()))?;
    staged.commit()?;
    crate::output::status(format_args!(
        "{}\nwrote eval.json and eval.md into {}",
        summary_line(&eval["summary"]),
        out.display()
    ));
    Ok(())
}

/// What every case of an eval shares.
struct Cases<'a> {
    config: &'a super::config::Config,
    pipeline: &'a PipelineArgs,
    hand: &'a pvgrasp::hand::Hand,
    capture: &'a CaptureOptions,
    sim: &'a SimArgs,
    /// The output folder: each case writes into `root`/NAME-FINGERS.
    root: &'a Path,
}

/// An object loaded, measured and rendered once for all its cases.
struct Prepared {
    mesh: Mesh,
    solid: Solid,
    capture: Capture,
}

/// The rows of `entry`'s cases (index in the corpus's order, finger count), calling `done`
/// after each.
fn evaluate_object(
    entry: &Entry,
    cases: &[(usize, u8)],
    ctx: &Cases,
    done: &(dyn Fn() + Sync),
) -> Vec<Value> {
    let t0 = Instant::now();
    let prepared = (|| -> Result<Prepared> {
        let mesh = load_mesh(&entry.file)?;
        let solid = Solid::new(&mesh).map_err(|e| anyhow!("{}: {e}", entry.file.display()))?;
        let capture = capture(&mesh, ctx.capture).context("acquisition failed")?;
        Ok(Prepared {
            mesh,
            solid,
            capture,
        })
    })();
    let shared_ms = t0.elapsed().as_secs_f64() * 1e3;
    cases
        .iter()
        .map(|&(index, fingers)| {
            let row = evaluate(entry, index, fingers, prepared.as_ref(), shared_ms, ctx);
            done();
            row
        })
        .collect()
}

/// One case's row (INTERFACE.md's eval.json), its outputs in `root`/NAME-FINGERS; the object
/// was prepared (or failed to be) in `shared_ms`, which its total includes.
fn evaluate(
    entry: &Entry,
    index: usize,
    fingers: u8,
    prepared: Result<&Prepared, &anyhow::Error>,
    shared_ms: f64,
    ctx: &Cases,
) -> Value {
    let mut config = ctx.config.clone();
    if fingers > 0 {
        config.fingers = Some((0..fingers).map(|k| k.to_string()).collect());
    }
    let t0 = Instant::now();
    let folder = if fingers > 0 {
        format!("{}-{fingers}", entry.name)
    } else {
        entry.name.clone()
    };
    let dir = ctx.root.join(&folder);
    let mut reconstruction = json!(null);
    let result = (|| -> Result<Value> {
        let object = prepared.map_err(|e| anyhow!("{e:#}"))?;
        std::fs::create_dir_all(&dir)
            .with_context(|| format!("{}: cannot create", dir.display()))?;
        let run = ObjectRun {
            mesh: &object.mesh,
            capture: ctx.capture,
            use_masks: false,
            planned: Planned {
                name: folder.clone(),
                hand: ctx.hand,
                planning: &ctx.pipeline.planning,
                config: &config,
                outputs: &ctx.pipeline.outputs,
                warn: false,
            },
            simulation: Some(ctx.sim),
        };
        let (_, grasp) = run.run_on(&object.capture, &dir, &mut |plan, _| {
            let d = distances_to_surface(&object.solid, &plan.reconstruction.surface.vertices);
            let s = Stats::of(d);
            reconstruction = json!({"mean_mm": s.mean * 1e3, "p95_mm": s.p95 * 1e3});
        })?;
        std::fs::remove_dir_all(dir.join("views")).ok();
        Ok(grasp)
    })();
    let total_ms = shared_ms + t0.elapsed().as_secs_f64() * 1e3;
    let n = if fingers > 0 {
        json!(fingers)
    } else {
        json!(null)
    };
    match result {
        Ok(g) => {
            let s = &g["simulation"];
            json!({
                "name": entry.name, "fingers": g["planner"]["fingers"].clone(), "case": index,
                "genus0": entry.genus0, "status": "ok", "error": null,
                "reconstruction": reconstruction,
                "quality": {"q1": g["quality"]["q1"], "q2": g["quality"]["q2"], "q3": g["quality"]["q3"]},
                "grip": {"holds": g["grip"]["holds"], "max_normal_n": g["grip"]["max_normal_n"]},
                "simulation": {"success": s["success"], "phase": s["phase"], "drift_m": s["drift_m"],
                               "rotation_deg": s["rotation_deg"], "peak_force_n": s["peak_force_n"],
                               "cause": s["failure"]["cause"],
                               "lost_contact": s["failure"]["lost_contact"], "sliding": s["failure"]["sliding"],
                               "pivot": s["failure"]["pivot"], "misjudged_normals": s["failure"]["misjudged_normals"]},
                "timing_ms": {"total": total_ms, "plan": g["timing_ms"]["total"]},
                "grasp": format!("{folder}/grasp.json"),
            })
        }
        Err(e) => {
            std::fs::remove_dir_all(&dir).ok();
            json!({
                "name": entry.name, "fingers": n, "case": index, "genus0": entry.genus0,
                "status": "failed", "error": format!("{e:#}"), "reconstruction": null,
                "quality": null, "simulation": null, "timing_ms": {"total": total_ms},
                "grasp": null,
            })
        }
    }
}

/// eval.json from its rows: sorted by case, with the summary.
fn eval_json(mut rows: Vec<Value>, shard: Option<(usize, usize)>) -> Value {
    rows.sort_by_key(|r| r["case"].as_u64().unwrap_or(u64::MAX));
    let summary = summary(&rows);
    let mut v = json!({"objects": rows, "summary": summary});
    if let Some((k, n)) = shard {
        v["shard"] = json!(format!("{k}/{n}"));
    }
    v
}

/// The totals of `rows`, over all and per finger count and over the genus-0 objects.
fn summary(rows: &[Value]) -> Value {
    let tally = |keep: &dyn Fn(&Value) -> bool| {
        let rows: Vec<&Value> = rows.iter().filter(|r| keep(r)).collect();
        let planned: Vec<&&Value> = rows.iter().filter(|r| r["status"] == "ok").collect();
        let held = planned
            .iter()
            .filter(|r| r["simulation"]["success"] == json!(true))
            .count();
        let median = |f: &dyn Fn(&Value) -> Option<f64>| {
            let v: Vec<f64> = planned.iter().filter_map(|r| f(r)).collect();
            Stats::of(v).median
        };
        // where the others were lost, and how many of those the grip-force program could not
        // hold at all
        let mut phases = serde_json::Map::new();
        for phase in ["held", "closing", "lift", "shake"] {
            let n = planned
                .iter()
                .filter(|r| r["simulation"]["phase"] == phase)
                .count();
            phases.insert(phase.into(), json!(n));
        }
        let cannot = planned
            .iter()
            .filter(|r| r["grip"]["holds"] == json!(false))
            .count();
        // what the lost grasps showed (`pvgrasp_sim::failure`; one grasp may show several)
        let showing = |key: &str| {
            planned
                .iter()
                .filter(|r| {
                    let v = &r["simulation"][key];
                    v.as_array().is_some_and(|a| !a.is_empty())
                })
                .count()
        };
        let causes = json!({
            "misjudged_normal": showing("misjudged_normals"), "pivot": showing("pivot"),
            "lost_contact": showing("lost_contact"), "sliding": showing("sliding"),
        });
        json!({
            "objects": rows.len(), "planned": planned.len(), "held": held,
            "phases": phases, "grip_cannot_hold": cannot, "causes": causes,
            "success_rate": if planned.is_empty() { 0.0 } else { held as f64 / planned.len() as f64 },
            "median_reconstruction_mm": median(&|r| r["reconstruction"]["mean_mm"].as_f64()),
            "median_drift_mm": median(&|r| r["simulation"]["drift_m"].as_f64().map(|d| d * 1e3)),
            "median_total_ms": median(&|r| r["timing_ms"]["total"].as_f64()),
        })
    };
    let mut s = tally(&|_| true);
    let mut counts: Vec<u64> = rows.iter().filter_map(|r| r["fingers"].as_u64()).collect();
    counts.sort();
    counts.dedup();
    let mut by = serde_json::Map::new();
    for n in counts {
        by.insert(n.to_string(), tally(&|r| r["fingers"].as_u64() == Some(n)));
    }
    s["by_fingers"] = Value::Object(by);
    s["genus0"] = tally(&|r| r["genus0"] == json!(true));
    s
}

fn summary_line(s: &Value) -> String {
    let p = &s["phases"];
    format!(
        "{} of {} planned grasps held ({:.0}%), {} of {} cases planned; lost on closing {}, \
         in the lift {}, in the shake {}; the grip-force program found no forces for {}",
        s["held"],
        s["planned"],
        100.0 * s["success_rate"].as_f64().unwrap_or(0.0),
        s["planned"],
        s["objects"],
        p["closing"],
        p["lift"],
        p["shake"],
        s["grip_cannot_hold"]
    )
}

/// eval.md: a row per case, then the totals.
fn markdown(eval: &Value) -> String {
    let f = |v: &Value, digits: usize| match v.as_f64() {
        Some(x) => format!("{x:.digits$}"),
        None => "-".into(),
    };
    let mut out = String::from(
        "| object | fingers | status | rec. mean (mm) | rec. p95 (mm) | Q1 | Q2 | Q3 | simulation | drift (mm) | turn (°) | plan (ms) | total (ms) |\n\
         |---|---:|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|\n",
    );
    for r in eval["objects"].as_array().into_iter().flatten() {
        let status = match r["error"].as_str() {
            Some(e) => format!("failed: {}", e.replace('|', "/")),
            None => "ok".into(),
        };
        out.push_str(&format!(
            "| {} | {} | {status} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            r["name"].as_str().unwrap_or("?"),
            r["fingers"],
            f(&r["reconstruction"]["mean_mm"], 2),
            f(&r["reconstruction"]["p95_mm"], 2),
            f(&r["quality"]["q1"], 3),
            f(&r["quality"]["q2"], 3),
            f(&r["quality"]["q3"], 3),
            r["simulation"]["phase"].as_str().unwrap_or("-"),
            f(
                &json!(r["simulation"]["drift_m"].as_f64().map(|d| d * 1e3)),
                1
            ),
            f(&r["simulation"]["rotation_deg"], 1),
            f(&r["timing_ms"]["plan"], 0),
            f(&r["timing_ms"]["total"], 0),
        ));
    }
    let lost: Vec<&Value> = eval["objects"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|r| r["simulation"]["cause"].is_string())
        .collect();
    if !lost.is_empty() {
        out.push_str(
            "\n| lost | fingers | phase | why (`pvgrasp_sim::failure`) |\n|---|---:|---|---|\n",
        );
        for r in lost {
            out.push_str(&format!(
                "| {} | {} | {} | {} |\n",
                r["name"].as_str().unwrap_or("?"),
                r["fingers"],
                r["simulation"]["phase"].as_str().unwrap_or("-"),
                r["simulation"]["cause"]
                    .as_str()
                    .unwrap_or("-")
                    .replace('|', "/"),
            ));
        }
    }
    let s = &eval["summary"];
    out.push_str(&format!("\nAll: {}\n", summary_line(s)));
    for (n, t) in s["by_fingers"].as_object().into_iter().flatten() {
        out.push_str(&format!("{n} fingers: {}\n", summary_line(t)));
    }
    out.push_str(&format!("Genus 0: {}\n", summary_line(&s["genus0"])));
    let c = &s["causes"];
    out.push_str(&format!(
        "Of the lost grasps: {} met a true surface normal outside the friction cone about the \
         planned one, {} pivoted about the line through two contacts, {} had fingers that had lost \
         contact, {} had sliding contacts\n",
        c["misjudged_normal"], c["pivot"], c["lost_contact"], c["sliding"]
    ));
    out
}

/// `--merge`: the shards' rows and object folders into `out`.
fn merge(dirs: &[PathBuf], out: &Path) -> Result<()> {
    let staged = Staged::new(out)?;
    let mut rows = Vec::new();
    for dir in dirs {
        let path = dir.join("eval.json");
        let v = read_json(&path)?;
        for r in objects_of(&v, &path)? {
            if r["case"].as_u64().is_none() {
                bail!("{}: a row without its \"case\" index", path.display());
            }
            if let Some(g) = r["grasp"].as_str() {
                let folder = Path::new(g).parent().unwrap_or(Path::new(""));
                copy_folder(&dir.join(folder), &staged.path().join(folder))?;
            }
            rows.push(r.clone());
        }
    }
    let mut seen: Vec<u64> = rows.iter().filter_map(|r| r["case"].as_u64()).collect();
    seen.sort();
    if seen.windows(2).any(|w| w[0] == w[1]) {
        bail!("--merge: a case appears in more than one shard");
    }
    let eval = eval_json(rows, None);
    write_json(&staged.path().join("eval.json"), &eval)?;
    std::fs::write(staged.path().join("eval.md"), markdown(&eval))
        .with_context(|| format!("{}: cannot write eval.md", out.display()))?;
    staged.commit()?;
    crate::output::status(format_args!("{}", summary_line(&eval["summary"])));
    Ok(())
}

/// The JSON of the file at `path`.
fn read_json(path: &Path) -> Result<Value> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("{}: cannot read", path.display()))?;
    serde_json::from_str(&text).with_context(|| format!("{}: not JSON", path.display()))
}

/// The `objects` array of `v`, read from `path`.
fn objects_of<'v>(v: &'v Value, path: &Path) -> Result<&'v Vec<Value>> {
    v["objects"]
        .as_array()
        .ok_or_else(|| anyhow!("{}: no \"objects\" array", path.display()))
}

/// Copies the files of folder `from` into `to` (created).
fn copy_folder(from: &Path, to: &Path) -> Result<()> {
    std::fs::create_dir_all(to).with_context(|| format!("{}: cannot create", to.display()))?;
    for e in std::fs::read_dir(from).with_context(|| format!("{}: cannot read", from.display()))? {
        let e = e?;
        if e.file_type()?.is_file() {
            std::fs::copy(e.path(), to.join(e.file_name()))
                .with_context(|| format!("{}: cannot copy", e.path().display()))?;
        }
    }
    Ok(())
}
