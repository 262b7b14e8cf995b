//! End to end: `pvgrasp plan` on 13 PNG views of 1280x960 of the built-in teddy bear, from
//! reading transforms.json to writing grasp.json, surface.ply and trajectory.csv (the process
//! itself, as a user runs it), segmenting the images and with `--use-masks`. The share of the
//! time spent reading and decoding the images is printed from grasp.json's `timing_ms.load`.

use criterion::{criterion_group, criterion_main, Criterion};
use std::path::Path;
use std::process::Command;

fn plan(views: &Path, out: &Path, masks: bool) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_pvgrasp"));
    cmd.args([
        "plan",
        views.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    if masks {
        cmd.arg("--use-masks");
    }
    let status = cmd.status().unwrap();
    assert!(status.success());
}

fn benches(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("pvgrasp-bench-{}", std::process::id()));
    let views = dir.join("views");
    let status = Command::new(env!("CARGO_BIN_EXE_pvgrasp"))
        .args(["render", "builtin:teddy", "--out", views.to_str().unwrap()])
        .status()
        .unwrap();
    assert!(status.success());
    let mut g = c.benchmark_group("end to end");
    g.sample_size(10);
    for (name, masks) in [
        ("plan (segmenting 13 PNG images)", false),
        ("plan --use-masks", true),
    ] {
        let out = dir.join(if masks { "masks" } else { "images" });
        g.bench_function(name, |b| b.iter(|| plan(&views, &out, masks)));
        let grasp: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("grasp.json")).unwrap())
                .unwrap();
        let t = &grasp["timing_ms"];
        let (load, total) = (t["load"].as_f64().unwrap(), t["total"].as_f64().unwrap());
        eprintln!(
            "{name}: reading and decoding {load:.0} ms of {total:.0} ms in the process ({:.0}%)",
            100.0 * load / total
        );
    }
    g.finish();
    std::fs::remove_dir_all(&dir).ok();
}

criterion_group!(end_to_end, benches);
criterion_main!(end_to_end);
