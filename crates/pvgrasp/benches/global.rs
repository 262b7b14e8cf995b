//! Speed of the global serial search of §VII-C (`global::global_search`) on the final surface
//! of the built-in teddy bear (13 masks of 1280x960, n_s = 1,523), three fingers, for each
//! measure with the paper's k_cm = 1 constraint and without it, on every core (rayon): the
//! serial side of Table I, beside the reconstruction's time.

mod common;

use criterion::{criterion_group, criterion_main, Criterion};
use pvgrasp::global::{global_search, GlobalOptions, Measure, SearchInput};
use pvgrasp::hand::{preshape_hand, PreshapeOptions};
use std::hint::black_box;

fn benches(c: &mut Criterion) {
    let (rec, hand) = common::teddy_at_rest();
    let table = common::TABLE;
    let pre = preshape_hand(
        &hand,
        &rec.preshape.ellipsoid,
        &[0, 1, 2],
        table,
        &PreshapeOptions::default(),
    )
    .unwrap();
    let surface = rec.membrane.snapshot();
    let input = SearchInput::new(
        &surface,
        rec.center_of_mass,
        rec.max_radius,
        &hand,
        &pre,
        table,
    );
    let mut g = c.benchmark_group("global");
    g.sample_size(10);
    for through_center_of_mass in [true, false] {
        for measure in Measure::ALL {
            let opts = GlobalOptions {
                measure,
                through_center_of_mass,
                ..GlobalOptions::default()
            };
            let k_cm = u8::from(through_center_of_mass);
            let name = format!(
                "search {} (teddy, 3 fingers, k_cm = {k_cm})",
                measure.name()
            );
            g.bench_function(name, |b| b.iter(|| black_box(global_search(&input, &opts))));
        }
    }
    g.finish();
}

criterion_group!(global, benches);
criterion_main!(global);
