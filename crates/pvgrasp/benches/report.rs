//! Speed of the report (`pvgrasp::report`): the teddy bear planned with three fingers on 13
//! views of 1280x960 (snapshots every 5 membrane steps), then its report.html — 13 views, the
//! preshape, 6 membrane steps, 3 grasp views and 2 plots, rendered, encoded and embedded.

use criterion::{criterion_group, criterion_main, Criterion};
use pvgrasp::capture::{capture, CaptureOptions};
use pvgrasp::grasp::{plan_grasp, GraspOptions};
use pvgrasp::hand::Hand;
use pvgrasp::picture::figures::{grasp, viewpoints};
use pvgrasp::report::{report, ReportInput};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let mesh = pvgrasp::mesh::builtin::teddy();
    let cap = capture(&mesh, &CaptureOptions::default()).unwrap();
    let views = cap.silhouettes().unwrap();
    let hand = Hand::builtin();
    let opts = GraspOptions {
        keep_snapshots: 5,
        ..GraspOptions::with_fingers(3)
    };
    let plan = plan_grasp(&views, Some([0.0, 0.0, 1.0, 0.0]), &hand, &opts).unwrap();
    let images: Vec<_> = cap
        .acquisition
        .shots
        .iter()
        .map(|v| v.image.clone())
        .collect();
    let input = ReportInput {
        title: "teddy".into(),
        plan: &plan,
        hand: &hand,
        options: &opts,
        views: images
            .iter()
            .map(Some)
            .zip(views.iter().map(|(_, s)| s))
            .collect(),
        quality: plan.quality(&opts.quality).ok(),
        grip: None,
        timings: Vec::new(),
        warnings: Vec::new(),
    };
    let mut g = c.benchmark_group("report");
    g.sample_size(10);
    g.bench_function("one Fig. 11 picture (teddy, 420x360)", |b| {
        b.iter(|| black_box(grasp(&plan, &hand, viewpoints()[0], true)))
    });
    g.bench_function("report.html (teddy, 3 fingers, 13 views)", |b| {
        b.iter(|| black_box(report(&input).html.len()))
    });
    g.finish();
}

criterion_group!(report_bench, benches);
criterion_main!(report_bench);
