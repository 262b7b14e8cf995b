//! `run --simulate` and `eval`: grasp.json's `forces`, `grip` and `simulation` blocks, eval's
//! rows and totals, and shards merged into what one run writes.

mod common;
use common::{corpus_list, fails, pvgrasp, read_json, s, temp};
use serde_json::Value;
use std::path::Path;

/// The forces of grasp.json hold the object's weight: they sum to m g upward and have no
/// torque about c_m; each lies inside its friction cone; the simulation block names a phase;
/// scene.glb reads back with every item.
#[test]
fn run_simulate_writes_balanced_grip_forces_and_the_outcome() {
    let dir = temp("simulate");
    let out = dir.join("out");
    let (code, _, err) = pvgrasp(&[
        "run",
        "builtin:bottle",
        "--out",
        s(&out),
        "--size",
        "400x300",
        "--fingers",
        "4",
        "--simulate",
    ]);
    assert_eq!(code, 0, "{err}");
    let g = read_json(&out.join("grasp.json"));
    assert_eq!(g["grip"]["holds"], Value::Bool(true), "{}", g["grip"]);
    let mass = g["grip"]["mass_kg"].as_f64().unwrap();
    let mu = g["grip"]["mu"].as_f64().unwrap();
    let c: Vec<f64> = serde_json::from_value(g["object"]["center_of_mass"].clone()).unwrap();
    let (mut force, mut torque) = ([0.0f64; 3], [0.0f64; 3]);
    for (f, contact) in g["forces"]
        .as_array()
        .unwrap()
        .iter()
        .zip(g["contacts"].as_array().unwrap())
    {
        let f: Vec<f64> = serde_json::from_value(f.clone()).unwrap();
        let p: Vec<f64> = serde_json::from_value(contact["position"].clone()).unwrap();
        let n: Vec<f64> = serde_json::from_value(contact["normal"].clone()).unwrap();
        let r: Vec<f64> = (0..3).map(|k| p[k] - c[k]).collect();
        for k in 0..3 {
            force[k] += f[k];
        }
        torque[0] += r[1] * f[2] - r[2] * f[1];
        torque[1] += r[2] * f[0] - r[0] * f[2];
        torque[2] += r[0] * f[1] - r[1] * f[0];
        let normal = -(f[0] * n[0] + f[1] * n[1] + f[2] * n[2]);
        let t: f64 = (0..3)
            .map(|k| (f[k] + n[k] * normal).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(
            normal > 0.0 && t <= mu * normal + 1e-6,
            "{f:?} outside its cone"
        );
    }
    assert!(
        (force[2] - mass * 9.81).abs() < 1e-5 && force[0].abs() < 1e-5 && force[1].abs() < 1e-5,
        "{force:?}"
    );
    assert!(torque.iter().all(|t| t.abs() < 1e-6), "{torque:?}");
    let sim = &g["simulation"];
    assert_eq!(sim["engine"], "rapier3d");
    let phase = sim["phase"].as_str().unwrap();
    assert!(
        ["held", "closing", "lift", "shake"].contains(&phase),
        "{phase}"
    );
    assert_eq!(sim["success"], Value::Bool(phase == "held"));
    assert!(sim["drift_m"].as_f64().unwrap().is_finite());
    // the model's settings are recorded; a contact frequency that is not positive is refused
    assert_eq!(sim["contact_frequency_hz"].as_f64(), Some(240.0));
    assert_eq!(sim["fingertip_stiffness_n_per_m"].as_f64(), Some(1000.0));
    let bad = dir.join("bad");
    let args = [
        "run",
        "builtin:bottle",
        "--out",
        s(&bad),
        "--simulate",
        "--contact-frequency",
        "0",
    ];
    fails(&args, &bad, "contact-frequency");
    // scene.glb: the surface, and per finger its contact, normal, path and finger, under one
    // root node; the surface with every membrane point
    let glb = gltf::Gltf::open(out.join("scene.glb")).unwrap();
    let fingers = g["contacts"].as_array().unwrap().len();
    assert_eq!(glb.meshes().count(), 1 + 4 * fingers);
    assert_eq!(glb.nodes().count(), 2 + 4 * fingers);
    let surface = glb.meshes().next().unwrap();
    assert_eq!(surface.name(), Some("surface"));
    let positions = surface
        .primitives()
        .next()
        .unwrap()
        .get(&gltf::Semantic::Positions)
        .unwrap();
    assert_eq!(
        positions.count() as u64,
        g["reconstruction"]["points"].as_u64().unwrap()
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// eval.json without the measured times (which differ from run to run).
fn untimed(mut v: Value) -> Value {
    for r in v["objects"].as_array_mut().unwrap() {
        r.as_object_mut().unwrap().remove("timing_ms");
    }
    v["summary"]
        .as_object_mut()
        .unwrap()
        .remove("median_total_ms");
    for s in v["summary"]["by_fingers"]
        .as_object_mut()
        .unwrap()
        .values_mut()
    {
        s.as_object_mut().unwrap().remove("median_total_ms");
    }
    v["summary"]["genus0"]
        .as_object_mut()
        .unwrap()
        .remove("median_total_ms");
    v
}

/// Two meshes in a folder, three and four fingers: four rows in corpus order, each with its
/// folder and measures; two shards merged give the same eval.json (times aside) and the same
/// rows of eval.md; a bad corpus is one error line.
#[test]
fn eval_runs_a_folder_and_its_shards_merge_into_the_same_result() {
    let dir = temp("eval");
    let corpus = dir.join("corpus");
    std::fs::create_dir_all(&corpus).unwrap();
    for name in ["box", "cylinder"] {
        let mesh = pvgrasp::mesh::builtin::by_name(name).unwrap();
        pvgrasp::mesh::write_ply(&mesh, &corpus.join(format!("{name}.ply"))).unwrap();
    }
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["eval", s(&corpus), "--out", s(out), "--size", "320x240"];
        args.extend_from_slice(extra);
        let (code, _, err) = pvgrasp(&args);
        assert_eq!(code, 0, "{err}");
        read_json(&out.join("eval.json"))
    };
    let whole = run(&dir.join("whole"), &[]);
    let rows = whole["objects"].as_array().unwrap();
    let order: Vec<(String, u64)> = rows
        .iter()
        .map(|r| {
            (
                r["name"].as_str().unwrap().to_string(),
                r["fingers"].as_u64().unwrap(),
            )
        })
        .collect();
    assert_eq!(
        order,
        [("box", 3), ("box", 4), ("cylinder", 3), ("cylinder", 4)].map(|(n, f)| (n.to_string(), f))
    );
    for r in rows {
        assert_eq!(r["status"], "ok", "{r}");
        let grasp = dir.join("whole").join(r["grasp"].as_str().unwrap());
        assert!(grasp.exists(), "{}", grasp.display());
        assert!(!grasp.parent().unwrap().join("views").exists());
        let mean = r["reconstruction"]["mean_mm"].as_f64().unwrap();
        assert!(mean > 0.0 && mean < 10.0, "{mean}");
        assert!(r["simulation"]["phase"].is_string());
        // a lost grasp says why, a held one has nothing to explain
        let held = r["simulation"]["success"] == Value::Bool(true);
        let cause = r["simulation"]["cause"].as_str();
        assert_eq!(cause.is_none(), held, "{r}");
        assert!(cause.is_none_or(|c| !c.is_empty()), "{r}");
    }
    let held = rows
        .iter()
        .filter(|r| r["simulation"]["success"] == Value::Bool(true))
        .count();
    assert_eq!(whole["summary"]["held"].as_u64().unwrap() as usize, held);
    let phases = &whole["summary"]["phases"];
    let lost: u64 = ["closing", "lift", "shake"]
        .iter()
        .map(|p| phases[p].as_u64().unwrap())
        .sum();
    assert_eq!(phases["held"].as_u64().unwrap() as usize, held);
    assert_eq!(lost as usize + held, rows.len());
    // each cause counts lost grasps showing it: at most all of them
    for cause in ["misjudged_normal", "pivot", "lost_contact", "sliding"] {
        let n = whole["summary"]["causes"][cause].as_u64().unwrap();
        assert!(n <= lost, "{cause}: {n} of {lost} lost");
    }
    assert_eq!(whole["summary"]["by_fingers"]["3"]["objects"], 2);
    let md = std::fs::read_to_string(dir.join("whole/eval.md")).unwrap();
    // a row per case in the main table (status ok), and one per lost grasp after it
    let cases = |l: &&str| l.starts_with("| box") || l.starts_with("| cylinder");
    assert_eq!(
        md.lines()
            .filter(cases)
            .filter(|l| l.contains("| ok |"))
            .count(),
        4
    );
    assert_eq!(md.lines().filter(cases).count(), 4 + lost as usize, "{md}");

    let a = run(&dir.join("a"), &["--shard", "1/2"]);
    let b = run(&dir.join("b"), &["--shard", "2/2"]);
    assert_eq!(a["objects"].as_array().unwrap().len(), 2);
    assert_eq!(b["objects"].as_array().unwrap().len(), 2);
    let merged_dir = dir.join("merged");
    let (code, _, err) = pvgrasp(&[
        "eval",
        "--merge",
        s(&dir.join("a")),
        s(&dir.join("b")),
        "--out",
        s(&merged_dir),
    ]);
    assert_eq!(code, 0, "{err}");
    let merged = read_json(&merged_dir.join("eval.json"));
    assert_eq!(untimed(merged), untimed(whole.clone()));
    for r in rows {
        assert!(merged_dir.join(r["grasp"].as_str().unwrap()).exists());
    }

    let bad = dir.join("bad.json");
    std::fs::write(&bad, "{\"objects\": [{\"name\": 3}]}").unwrap();
    fails(
        &["eval", s(&bad), "--out", s(&dir.join("x"))],
        &dir.join("x"),
        "objects[0].name",
    );
    fails(
        &[
            "eval",
            s(&corpus),
            "--shard",
            "3/2",
            "--out",
            s(&dir.join("y")),
        ],
        &dir.join("y"),
        "shard",
    );
    std::fs::remove_dir_all(&dir).ok();
}

/// Issue 8's bar, as the issue states it: `eval` of the object corpus at the default image size
/// completes, and over the genus-0 objects at least 90% of the planned grasps hold through the
/// lift and the shake, with three fingers and with four (45 and 45 of 50 when written; the
/// outcomes are deterministic, so this fails only when a change moves them).
#[test]
fn eval_of_the_corpus_holds_nine_in_ten_genus_0_grasps_with_three_and_with_four_fingers() {
    let Some(list) = corpus_list() else {
        return;
    };
    let dir = temp("eval-corpus");
    let out = dir.join("eval");
    let (code, _, err) = pvgrasp(&["eval", s(&list), "--out", s(&out)]);
    assert_eq!(code, 0, "{err}");
    let eval = read_json(&out.join("eval.json"));
    for fingers in [3, 4] {
        let rows: Vec<&Value> = eval["objects"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|r| r["genus0"] == true && r["fingers"] == fingers)
            .collect();
        let held = rows
            .iter()
            .filter(|r| r["simulation"]["success"] == true)
            .count();
        eprintln!("genus 0, {fingers} fingers: {held} of {} held", rows.len());
        assert_eq!(rows.len(), 50, "genus-0 cases with {fingers} fingers");
        assert!(
            held * 10 >= rows.len() * 9,
            "{fingers} fingers: {held} of {} genus-0 grasps held",
            rows.len()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}
