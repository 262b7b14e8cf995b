//! The reconstruction issue's measures (paper13 at 1280x960, exact masks unless perturbed):
//! wrapping (no membrane point deeper than 0.5 mm in V), convergence, and for convex objects a
//! mean distance to the true surface within 0.5 mm of the exact hull's own, the hull carved
//! independently at 0.5 mm. Built-in objects always; the corpus's convex objects when
//! `../shared/objects` is present. `-- --nocapture` prints the figures.

mod common;

use common::{corpus, corpus_meshes};
use pvgrasp::capture::CaptureOptions;
use pvgrasp::fidelity::{evaluate, Evaluation};
use pvgrasp::mesh::{builtin, Mesh};
use pvgrasp::reconstruction::ReconstructionOptions;
use rayon::prelude::*;

const VOXEL: f64 = 0.0005;

fn measured(name: &str, mesh: &Mesh, capture: &CaptureOptions) -> Evaluation {
    let e = evaluate(mesh, capture, &ReconstructionOptions::default(), VOXEL)
        .unwrap_or_else(|err| panic!("{name}: {err}"));
    let s = &e.surface;
    eprintln!(
        "{name:>12}: {} sweeps, deepest in V {:.3} mm, to V median {:.3} p95 {:.3} mm, \
         surface to object mean {:.3} mm (carved hull {:.3}), volume / hull {:.3}",
        e.outcome.steps,
        s.deepest_in_hull * 1e3,
        s.to_hull.median * 1e3,
        s.to_hull.p95 * 1e3,
        s.surface_to_object.mean * 1e3,
        e.hull_to_object.mean * 1e3,
        s.volume / e.hull_volume,
    );
    e
}

/// Converged, no point deeper than 0.5 mm in V, none inside by the hull's own test.
fn assert_wraps(name: &str, e: &Evaluation) {
    assert!(e.outcome.converged, "{name}: {:?}", e.outcome);
    assert!(
        e.surface.deepest_in_hull < 0.0005,
        "{name}: a point lies {} m inside V",
        e.surface.deepest_in_hull
    );
    assert_eq!(e.points_in_hull, 0, "{name}: points inside V");
}

/// The convex-object bound: mean distance to the true surface within 0.5 mm of the hull's.
fn assert_near_hull_limit(name: &str, e: &Evaluation) {
    let (membrane, hull) = (e.surface.surface_to_object.mean, e.hull_to_object.mean);
    assert!(
        membrane <= hull + 0.0005,
        "{name}: membrane {membrane} m from the surface on average, exact hull {hull} m"
    );
}

#[test]
fn convex_builtins_reach_the_exact_hulls_accuracy() {
    let capture = CaptureOptions::default();
    let results: Vec<_> = ["sphere", "box", "cylinder"]
        .par_iter()
        .map(|n| (n, measured(n, &builtin::by_name(n).unwrap(), &capture)))
        .collect();
    for (n, e) in &results {
        assert_wraps(n, e);
        assert_near_hull_limit(n, e);
    }
}

#[test]
fn convex_corpus_objects_reach_the_exact_hulls_accuracy() {
    let Some(dir) = corpus() else { return };
    let capture = CaptureOptions::default();
    let convex = ["sphere", "soccerball", "cylinder", "cube", "prism"];
    let results: Vec<_> = corpus_meshes(&dir, |name, _| convex.contains(&name))
        .into_par_iter()
        .map(|(name, mesh)| {
            let e = measured(&name, &mesh, &capture);
            (name, e)
        })
        .collect();
    assert_eq!(results.len(), convex.len());
    for (n, e) in &results {
        assert_wraps(n, e);
        assert_near_hull_limit(n, e);
    }
}

#[test]
fn concave_and_holed_corpus_objects_are_wrapped() {
    let Some(dir) = corpus() else { return };
    let capture = CaptureOptions::default();
    // the teddy and duck have concavities the membrane bridges, the torus and mug holes it
    // cannot follow; random_022 is where the paper's explicit Euler leaves a point 2.5 mm in V
    let names = ["teddy", "duck", "torus", "mug", "random_022"];
    corpus_meshes(&dir, |name, _| names.contains(&name))
        .into_par_iter()
        .for_each(|(name, mesh)| {
            let e = measured(&name, &mesh, &capture);
            assert_wraps(&name, &e);
        });
}

#[test]
fn perturbed_captures_degrade_gracefully() {
    let noisy = CaptureOptions {
        silhouette_noise: 0.02,
        ..CaptureOptions::default()
    };
    let tilted = CaptureOptions {
        pose_noise_deg: 0.5,
        ..CaptureOptions::default()
    };
    let cases: Vec<(&str, &CaptureOptions)> = vec![
        ("teddy", &noisy),
        ("bottle", &noisy),
        ("teddy", &tilted),
        ("bottle", &tilted),
    ];
    cases.par_iter().for_each(|(n, capture)| {
        let e = measured(n, &builtin::by_name(n).unwrap(), capture);
        assert_wraps(n, &e);
        // still a reconstruction of the object, not of the noise: within a few mm of it
        assert!(
            e.surface.surface_to_object.mean < 0.005,
            "{n}: {:?}",
            e.surface.surface_to_object
        );
    });
}
