//! The paper's Table I (§VII-C): for each quality measure, its value at the local parallel
//! result and at the global serial optimum, the largest distance d_M from a local contact to
//! the nearest global contact, and the wall times of both methods.
//!
//! Where d_M is large the local climbs end on another local optimum, not near the global one:
//! the search finds its optimum by refining 64 seeds (`GlobalOptions::refine`), where the
//! local plan climbs from 8–10 starts. Measured on the teddy (searches of each row's measure
//! with K candidates, no random grasps): the exhaustive stage's best subset alone reached
//! 24–89% of the optimum, 16–48 mm from it, at K = 24 to 40; with the refinement, K = 20 came
//! within 0–17 mm at k_cm = 0 (97–100%) but took 26, 52 and 640 ms for Q1, Q2 and Q3, as long
//! as the whole local plan or longer, and at k_cm = 1 reached 77–93% (few of its subsets keep
//! the plane through c_m).
//!
//! Each row also climbs the local ascent of its measure from the global optimum, with the hand
//! the search fitted there (`OptimumClimb`, `Planner::climb_from`): where it makes no move, the
//! optimum is an optimum of the local climb too, and a large d_M is the local climbs' start in
//! another basin. When the search fitted every grasp's hand from the hand preshape, 10 of the 30
//! rows' climbs moved (the teddy, the bottle, the duck, the bunny, the cylinder), 8 of them
//! above the search's optimum by 0.3–4.1% (the teddy's k_cm = 1 Q1 0.6641 → 0.6764, the
//! bottle's k_cm = 1 Q2 0.1081 → 0.1125, the bunny's k_cm = 0 Q1 1.1652 → 1.1876): the
//! preshape's joints reach some grasps next to the optimum only into a local minimum of the IK,
//! where the climb's IK, from the grasp before, reaches them. Since the refinement fits each
//! trial's hand from the grasp it refines (`FitFrom::at`, the preshape's where that fails), no
//! climb from an optimum ends above it (3 rows move, to grasps lower in the measure and less
//! creased). The optima rose on 15 rows, most on the bottle's k_cm = 1 Q1 and Q2 (0.2155 →
//! 0.2658, 0.1081 → 0.1525, where the local grasp reaches 81% and 70% of them), and fell on
//! one, the bottle's k_cm = 0 Q2 (0.6112 → 0.6071: with more trials fitting, the refinement
//! climbed another way). The same check showed the planner's hand not holding the optimum on
//! three of the bunny's rows (IK residuals of 1.3–2.4 mm): the search held each fingertip δ_f
//! off its contact, where at a crease the planner (and the serial trajectory) holds it at the
//! standoff that clears the faces beside it (30.6 mm there against δ_f = 20 mm); the search's
//! hand fit now takes the planner's standoffs (`SearchInput::standoffs`), and the planner's
//! hand holds every optimum of the 30 rows. Their values stayed but for the duck's k_cm = 0
//! Q1, which rose (1.1310 → 1.1397) and whose climb, which had moved to a lower grasp, now
//! stays: 2 rows' climbs move.

use super::{global_search, GlobalOptions, GlobalResult, Measure, SearchInput};
use crate::camera::Camera;
use crate::grasp::{plan_grasp, GraspError, GraspOptions, Mode};
use crate::hand::{preshape_hand, Hand, HandPreshape};
use crate::membrane::Snapshot;
use crate::planner::{Planner, PlannerParams, SurfaceQuery};
use crate::reconstruction::reconstruct;
use crate::silhouette::Silhouette;
use crate::trajectory::{Pose, Trajectory};
use crate::Vec3;
use std::sync::Arc;
use std::time::Instant;

/// The pair moves of Table I's local climbs (`Ascent::pair_ring`), which `compare` and `demo`
/// set: a climb of one measure under the plane limits is stuck after a few one-contact moves
/// (on the bottle with 4 fingers at k_cm = 1, Q2 ended at 26% of the global optimum). `plan`
/// climbs Q3 without them (0): over the corpus in simulation they raised the grasps' Q3 but
/// held fewer (`Ascent::pair_ring`).
pub const LOCAL_PAIR_RING: usize = 1;

/// One row: a (k_cm, measure) pair.
#[derive(Clone, Debug, serde::Serialize)]
pub struct TableRow {
    pub k_cm: f64,
    pub measure: Measure,
    /// The measure at the local parallel grasp and at the global optimum.
    pub local: f64,
    pub global: f64,
    /// d_M: the largest distance from a local contact to the nearest global contact (m).
    pub d_m: f64,
    /// Whether the optimum stands alone: how many other sets of contacts the global search's
    /// refinement reached within `global::NEAR_OPTIMUM` of its value
    /// (`GlobalResult::near_optima`), the largest d_M from one of them to the optimum (m; 0
    /// when none), and the least d_M from the local grasp to the optimum or one of them (m;
    /// `d_m` when none is nearer). A large d_M with a large spread
    /// is the local grasp on another member of the optimum's family; with none, the local
    /// climbs ended on another local optimum.
    pub near_optima: usize,
    pub optimum_spread: f64,
    pub d_m_near: f64,
    /// Wall times (ms; each the median of `Table::timing_runs` runs): the local parallel plan
    /// (reconstruction, planning and trajectory together), and the serial global method (the
    /// reconstruction to rest and the hand preshape, then this measure's search, then the
    /// trajectory to its grasp: Fig. 1's serial algorithm), with the search's and the
    /// trajectory's own parts of it.
    pub local_ms: f64,
    pub global_ms: f64,
    pub global_search_ms: f64,
    pub global_trajectory_ms: f64,
    /// The local grasp's contacts and the global optimum's (m), and the search's candidate set
    /// and method.
    pub local_contacts: Vec<Vec3>,
    pub global_contacts: Vec<Vec3>,
    /// Whether the local grasp keeps the global search's plane constraints (its tilt and, with
    /// k_cm > 0, its distance from c_m): the local climb may keep a paper's grasp that was
    /// farther, and then may end above the global optimum.
    pub local_within_limits: bool,
    pub search: String,
    /// The local climb of this row's measure started at the global optimum, with the hand the
    /// search fitted there (`Planner::climb_from`; `None` with the ascent off or no optimum).
    pub optimum_climb: Option<OptimumClimb>,
}

/// Where the local climb from the global optimum ended: no move means the optimum is an
/// optimum of the local climb too (its moves, limits and hand), so that where d_M is large the
/// local plan's climbs started in another basin.
#[derive(Clone, Debug, serde::Serialize)]
pub struct OptimumClimb {
    /// Whether the planner's hand held the optimum (every finger within `reach_tolerance`).
    pub held: bool,
    pub moves: usize,
    /// The row's measure where the climb ended, and d_M from there to the optimum (m).
    pub value: f64,
    pub d_m: f64,
}

/// The local climb of `params.ascent.measure` from the global optimum `found` on the search's
/// surface at rest (`at_rest`, its queries), with `hand` and its `preshape`; the measure where
/// it ended taken with `quality`.
fn climb_from_optimum(
    input: &SearchInput,
    at_rest: Arc<SurfaceQuery>,
    params: PlannerParams,
    found: &GlobalResult,
    quality: &crate::quality::QualityOptions,
) -> Option<OptimumClimb> {
    let measure = params.ascent.measure?;
    let planner = Planner::on_surface_at_rest(
        input.hand,
        input.preshape,
        input.surface,
        at_rest,
        input.table,
        params,
    );
    let end = planner.climb_from(
        input.surface,
        &found.points,
        &found.hand.palm,
        &found.hand.joints,
    );
    let value = measure
        .evaluate(
            &end.contacts,
            &end.normals,
            &input.center_of_mass,
            input.max_radius,
            quality,
        )
        .unwrap_or(0.0);
    Some(OptimumClimb {
        held: end.held,
        moves: end.moves,
        value,
        d_m: largest_nearest_distance(&end.contacts, &found.contacts),
    })
}

/// The whole table.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Table {
    pub rows: Vec<TableRow>,
    /// The local method, in words (with the ascent on, each row's plan climbs its measure).
    pub local_method: String,
    /// How many times each wall time was measured: the rows' times are the medians
    /// (`table_one`'s `runs`).
    pub timing_runs: usize,
}

impl Table {
    /// The mean wall times (ms) of the local parallel method and of the serial global one.
    pub fn mean_times(&self) -> (f64, f64) {
        let n = self.rows.len().max(1) as f64;
        (
            self.rows.iter().map(|r| r.local_ms).sum::<f64>() / n,
            self.rows.iter().map(|r| r.global_ms).sum::<f64>() / n,
        )
    }
}

/// The serial method's last stage (Fig. 1): the fingers' trajectory from the hand preshape to
/// the global grasp `found` on `surface`, held δ_f round it, then the closing (as the parallel
/// plan's, with no via points between).
fn serial_trajectory(
    hand: &Hand,
    preshape: &HandPreshape,
    surface: &Snapshot,
    found: &GlobalResult,
    opts: &GraspOptions,
) -> Trajectory {
    let mut generator = crate::grasp::generator(hand, preshape, opts);
    let delta = opts.planner.safety_distance;
    let query = SurfaceQuery::new(surface).map(Arc::new);
    let standoffs: Vec<f64> = found
        .contacts
        .iter()
        .zip(&found.normals)
        .map(|(p, v)| query.as_ref().map_or(delta, |q| q.standoff(p, v, delta)))
        .collect();
    if let Some(q) = query {
        generator.hold_on(q);
    }
    generator.finish_at(&Pose {
        contacts: &found.contacts,
        normals: &found.normals,
        palm: &found.hand.palm,
        standoffs: &standoffs,
    })
}

/// `work` run `runs` times (once if 0): the first run's result, and the median of the runs'
/// wall times (ms; of an even number, the mean of the middle two). The plans and the searches
/// are deterministic, so the runs differ in their times only; one run's time on a busy machine
/// scatters widely (the teddy's ratio of mean times, global over local, 8.1–11.9× over 12
/// single runs of `compare builtin:teddy` on 2 cores).
fn timed<T>(runs: usize, mut work: impl FnMut() -> T) -> (T, f64) {
    let mut times = Vec::with_capacity(runs.max(1));
    let mut first = None;
    for _ in 0..runs.max(1) {
        let t = Instant::now();
        let out = work();
        times.push(t.elapsed().as_secs_f64() * 1e3);
        first.get_or_insert(out);
    }
    (first.expect("one run at least"), median(&mut times))
}

/// The median of `values` (not empty): of an even number, the mean of the middle two.
fn median(values: &mut [f64]) -> f64 {
    values.sort_by(f64::total_cmp);
    let n = values.len();
    if n % 2 == 1 {
        values[n / 2]
    } else {
        0.5 * (values[n / 2 - 1] + values[n / 2])
    }
}

/// d_M (m): the largest distance from a point of `local` to the nearest point of `global`.
pub fn largest_nearest_distance(local: &[Vec3], global: &[Vec3]) -> f64 {
    local
        .iter()
        .map(|p| {
            global
                .iter()
                .map(|q| (p - q).norm())
                .fold(f64::INFINITY, f64::min)
        })
        .fold(0.0, f64::max)
}

/// Table I for the object seen in `views`: for each of `k_cms`, the local plan in parallel mode
/// with `opts` (its k_cm set), and for each measure the global search on the same final surface
/// with the same hand preshape (the c_m constraint when k_cm > 0, with the plane limits of the
/// local ascent, `opts.planner.ascent`, and pair moves in its refinement no fewer than the
/// ascent's; `global`'s other settings).
/// With the planner's ascent on (`PlannerParams::ascent`), each measure's local plan climbs that
/// measure (§V-B: "any quality index for the grasp can be used"), so a row compares the local
/// and the global optimum of one measure; with it off (the paper), one local plan serves all
/// three rows. Every wall time is the median of `runs` runs (`timed`; 1: one run each).
pub fn table_one(
    views: &[(Camera, Silhouette)],
    table: Option<[f64; 4]>,
    hand: &Hand,
    opts: &GraspOptions,
    k_cms: &[f64],
    global: &GlobalOptions,
    runs: usize,
) -> Result<Table, GraspError> {
    // the serial method's reconstruction, to rest, and its hand preshape, timed on their own
    let (serial, reconstruction_ms) = timed(runs, || -> Result<(), GraspError> {
        let serial = reconstruct(views, table, &opts.reconstruction, |_| {})
            .map_err(GraspError::Preshape)?;
        std::hint::black_box(preshape_hand(
            hand,
            &serial.preshape.ellipsoid,
            &opts.fingers,
            table,
            &opts.preshape,
        )?);
        Ok(())
    });
    serial?;
    let climbing = opts.planner.ascent.measure.is_some();
    let mut rows = Vec::new();
    for &k_cm in k_cms {
        let mut local_opts = opts.clone();
        local_opts.mode = Mode::Parallel;
        local_opts.planner.gains.k_cm = k_cm;
        // with the ascent on, one local plan per measure, climbing it; with it off, the paper's
        // one plan for all three
        let climbs: Vec<Option<Measure>> = if climbing {
            Measure::ALL.map(Some).to_vec()
        } else {
            vec![None]
        };
        let mut plans = Vec::new();
        for climb in climbs {
            if climb.is_some() {
                local_opts.planner.ascent.measure = climb;
            }
            let (plan, local_ms) = timed(runs, || plan_grasp(views, table, hand, &local_opts));
            plans.push((plan?, local_ms));
        }
        // the ascent comes after the reconstruction and the hand preshape: every plan has the
        // same surface and preshape, which the global search starts from
        let first = &plans[0].0;
        let surface = first.reconstruction.membrane.snapshot();
        let input = SearchInput::new(
            &surface,
            first.reconstruction.center_of_mass,
            first.reconstruction.max_radius,
            hand,
            &first.hand_preshape,
            table,
        );
        // the queries on the surface at rest for the climbs from the optima (one per k_cm)
        let at_rest = climbing
            .then(|| SurfaceQuery::at_rest(&surface, &local_opts.planner_params()))
            .flatten()
            .map(Arc::new);
        for (m, measure) in Measure::ALL.into_iter().enumerate() {
            let (plan, local_ms) = &plans[if climbing { m } else { 0 }];
            let quality = plan.quality(&opts.quality).ok();
            let search_opts = GlobalOptions {
                measure,
                through_center_of_mass: k_cm > 0.0,
                // the limits the local climb keeps, so that both search the same grasps
                plane_tolerance: opts.planner.ascent.plane_tolerance,
                max_plane_tilt: opts.planner.ascent.max_plane_tilt,
                // never a weaker search than the local climb's
                refine_pair_ring: global.refine_pair_ring.max(opts.planner.ascent.pair_ring),
                safety_distance: opts.planner.safety_distance,
                reach_tolerance: opts.planner.reach_tolerance,
                quality: opts.quality,
                ..global.clone()
            };
            let (found, search_ms) = timed(runs, || global_search(&input, &search_opts));
            let ((), trajectory_ms) = timed(runs, || {
                if let Some(g) = &found {
                    std::hint::black_box(serial_trajectory(
                        hand,
                        &first.hand_preshape,
                        &surface,
                        g,
                        opts,
                    ));
                }
            });
            let optimum_climb = found.as_ref().zip(at_rest.as_ref()).and_then(|(g, q)| {
                let mut params = local_opts.planner_params();
                params.ascent.measure = Some(measure);
                climb_from_optimum(&input, q.clone(), params, g, &opts.quality)
            });
            let (value, contacts, near, search) = match found {
                Some(g) => (g.value, g.contacts, g.near_optima, g.search),
                None => (
                    0.0,
                    Vec::new(),
                    Vec::new(),
                    "no feasible grasp among the candidates".into(),
                ),
            };
            let d_m = largest_nearest_distance(&plan.grasp.contacts, &contacts);
            rows.push(TableRow {
                k_cm,
                measure,
                local: quality.map_or(0.0, |q| measure.of(&q)),
                global: value,
                d_m,
                near_optima: near.len(),
                optimum_spread: near
                    .iter()
                    .map(|c| largest_nearest_distance(c, &contacts))
                    .fold(0.0, f64::max),
                d_m_near: near
                    .iter()
                    .map(|c| largest_nearest_distance(&plan.grasp.contacts, c))
                    .fold(d_m, f64::min),
                local_ms: *local_ms,
                global_ms: reconstruction_ms + search_ms + trajectory_ms,
                global_search_ms: search_ms,
                global_trajectory_ms: trajectory_ms,
                local_contacts: plan.grasp.contacts.clone(),
                local_within_limits: input
                    .plane_constraints_hold(&plan.grasp.contacts, &search_opts),
                global_contacts: contacts,
                search,
                optimum_climb,
            });
        }
    }
    let ascent = &opts.planner.ascent;
    let pairs = match ascent.pair_ring {
        0 => "one contact at a time".to_string(),
        1 => "one contact at a time, or two at once within a ring where one is stuck".into(),
        r => format!("one contact at a time, or two at once within {r} rings where one is stuck"),
    };
    let starts = |k: f64| ascent.other_starts(k, opts.fingers.len());
    let others = if starts(1.0) == starts(0.0) {
        starts(1.0).to_string()
    } else {
        format!("{} (with k_cm = 0: {})", starts(1.0), starts(0.0))
    };
    let kinds = if ascent.saddles(opts.fingers.len()) {
        "turns, tilts, shifts and saddles"
    } else {
        "turns, tilts and shifts"
    };
    let local_method = if climbing {
        format!(
            "the parallel local plan (§V's forces, the sub-grid refinement), then a hill climb \
             of the row's measure over the membrane's grid ({pairs}) from that grasp and \
             {others} other starts ({kinds} of it), the highest kept \
             (planner.ascent), one plan per measure"
        )
    } else {
        "the paper's parallel local plan (§V's forces, the sub-grid refinement): one grasp \
         for all three measures"
            .to_string()
    };
    Ok(Table {
        rows,
        local_method,
        timing_runs: runs.max(1),
    })
}

#[cfg(test)]
mod tests {
    use super::{median, timed};

    /// The median of an odd number is the middle value, of an even number the mean of the
    /// middle two, whatever the order.
    #[test]
    fn the_median_is_the_middle_value_or_the_mean_of_the_middle_two() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
        assert_eq!(median(&mut [7.0]), 7.0);
        assert_eq!(median(&mut [9.0, 1.0, 100.0, 2.0, 3.0]), 3.0);
    }

    /// `timed` runs the work as many times as asked (once for 0) and keeps the first result.
    #[test]
    fn timed_runs_the_work_as_often_as_asked_and_keeps_the_first_result() {
        for (runs, want) in [(0, 1), (1, 1), (4, 4)] {
            let mut calls = 0;
            let (first, ms) = timed(runs, || {
                calls += 1;
                calls
            });
            assert_eq!((calls, first), (want, 1));
            assert!(ms >= 0.0 && ms.is_finite());
        }
    }
}
