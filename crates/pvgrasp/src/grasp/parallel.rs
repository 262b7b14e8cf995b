//! The parallel mode (see the grasp module): the membrane on the calling thread, the planner
//! and the trajectory generator on two scoped threads, joined by bounded crossbeam channels.
//! Closing a channel is the end-of-stream signal: the membrane's when it is at rest, the
//! planner's when it has ended. A stage that fails or sees the cancel flag drops its channels,
//! and the others stop at their next send or receive; no thread waits for ever and none polls.

use super::{
    finish_plan, generator, GraspError, GraspOptions, GraspPlan, Mode, Planned, StageTimes,
};
use crate::camera::Camera;
use crate::hand::{preshape_hand, Hand, HandPreshape};
use crate::membrane::{Membrane, Snapshot};
use crate::planner::{Grasp, Planner, SurfaceQuery};
use crate::preshape::{Ellipsoid, Preshape};
use crate::reconstruction::{reconstruct_observed, Observer};
use crate::silhouette::Silhouette;
use crate::trajectory::Trajectory;
use crossbeam_channel::{bounded, Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// What the membrane's thread publishes.
enum Published {
    /// The preshape ellipsoid (for the hand preshape) and the membrane's first state.
    Start(Ellipsoid, Snapshot),
    /// The membrane after a step.
    Step(Snapshot),
    /// The queries on the membrane at rest (its last step's), built on the membrane's thread
    /// (`Planner::rest_on`).
    Rest(Arc<SurfaceQuery>),
}

/// What the planner's thread passes on to the trajectory's.
enum Via {
    Begin(HandPreshape),
    /// The surface at rest, once the planner has it (before the grasps planned on it).
    Rest(Arc<SurfaceQuery>),
    /// The planner's grasps since the last (one a step while the surface forms; a climb's
    /// via points all at once when the climbs end).
    Grasps(Vec<Grasp>),
}

/// The membrane's side: publishes every state, and stops the membrane when the planner has
/// gone or the run is cancelled. (A snapshot's normals are made where they are asked
/// ([`Snapshot::normal`]): the planner's steps while the surface forms ask a few points'.)
struct Publisher<'a> {
    tx: Option<Sender<Published>>,
    opts: &'a GraspOptions,
    /// Time spent waiting for room in the buffer.
    waiting: Duration,
}

impl Publisher<'_> {
    fn send(&mut self, message: Published) {
        let Some(tx) = &self.tx else { return };
        let t = Instant::now();
        if tx.send(message).is_err() {
            self.tx = None;
        }
        self.waiting += t.elapsed();
    }
}

impl Observer for Publisher<'_> {
    fn start(&mut self, preshape: &Preshape, membrane: &Membrane) {
        self.send(Published::Start(preshape.ellipsoid, membrane.snapshot()));
    }

    fn step(&mut self, membrane: &Membrane) -> bool {
        self.send(Published::Step(membrane.snapshot()));
        self.tx.is_some() && !self.opts.cancelled()
    }
}

/// The planner's thread's result: the plan, the hand preshape, and the time of the hand
/// preshape and of the planner's own work.
type PlannerOutput = (Planned, HandPreshape, Duration, Duration, Vec<Snapshot>);

/// The planner's side: the hand preshape on the ellipsoid, one step per published snapshot,
/// then steps on the last one (the surface at rest) until the planner ends; every new grasp
/// goes on to the trajectory generator.
fn run_planner(
    rx: Receiver<Published>,
    tx: Sender<Via>,
    hand: &Hand,
    table: Option<[f64; 4]>,
    opts: &GraspOptions,
) -> Result<PlannerOutput, GraspError> {
    let Ok(Published::Start(ellipsoid, first)) = rx.recv() else {
        return Err(GraspError::Cancelled);
    };
    let t = Instant::now();
    let hp = preshape_hand(hand, &ellipsoid, &opts.fingers, table, &opts.preshape)?;
    let hand_time = t.elapsed();
    let _ = tx.send(Via::Begin(hp.clone()));
    let mut planner = Planner::new(hand, &hp, &first, table, opts.planner_params());
    let mut work = Duration::ZERO;
    let mut sent = 0;
    let mut rest_sent = false;
    let mut forward = |planner: &Planner| {
        if !rest_sent {
            if let Some(q) = planner.surface_at_rest() {
                let _ = tx.send(Via::Rest(q));
                rest_sent = true;
            }
        }
        let new = &planner.history()[sent..];
        if !new.is_empty() {
            let _ = tx.send(Via::Grasps(new.to_vec()));
        }
        sent = planner.history().len();
    };
    let mut kept = Vec::new();
    if opts.keeps(0) {
        kept.push(first.clone());
    }
    let mut last = first;
    for message in rx.iter() {
        if opts.cancelled() {
            return Err(GraspError::Cancelled);
        }
        match message {
            Published::Step(snap) => {
                let t = Instant::now();
                planner.step(&snap, false);
                work += t.elapsed();
                forward(&planner);
                if opts.keeps(snap.step) {
                    kept.push(snap.clone());
                }
                last = snap;
            }
            // after the last step: the planner has stepped on every snapshot before rest
            Published::Rest(query) => planner.rest_on(query),
            Published::Start(..) => {}
        }
    }
    if opts.keep_snapshots > 0 && kept.last().is_none_or(|k| k.step != last.step) {
        kept.push(last.clone());
    }
    let termination = loop {
        if opts.cancelled() {
            return Err(GraspError::Cancelled);
        }
        let t = Instant::now();
        let end = planner.step(&last, true);
        work += t.elapsed();
        forward(&planner);
        if let Some(end) = end {
            break end;
        }
    };
    Ok((
        Planned::of(&planner, termination),
        hp,
        hand_time,
        work,
        kept,
    ))
}

/// The trajectory's side: a segment per grasp, one grasp behind; the closing after the last.
fn run_trajectory(
    rx: Receiver<Via>,
    hand: &Hand,
    opts: &GraspOptions,
) -> Option<(Trajectory, Duration)> {
    let Ok(Via::Begin(hp)) = rx.recv() else {
        return None;
    };
    let mut gen = generator(hand, &hp, opts);
    let mut work = Duration::ZERO;
    let mut last = None;
    for message in rx.iter() {
        let t = Instant::now();
        match message {
            Via::Grasps(grasps) => {
                gen.push_all(&grasps);
                last = grasps.last().cloned();
            }
            Via::Rest(q) => gen.hold_on(q),
            Via::Begin(_) => {}
        }
        work += t.elapsed();
    }
    let t = Instant::now();
    let trajectory = gen.finish(&last?);
    Some((trajectory, work + t.elapsed()))
}

/// The thread's result; its panic goes on.
fn join<T>(handle: std::thread::ScopedJoinHandle<'_, T>) -> T {
    handle
        .join()
        .unwrap_or_else(|e| std::panic::resume_unwind(e))
}

/// The parallel mode's plan (see the grasp module documentation).
pub(super) fn plan(
    views: &[(Camera, Silhouette)],
    table: Option<[f64; 4]>,
    hand: &Hand,
    opts: &GraspOptions,
) -> Result<GraspPlan, GraspError> {
    let t0 = Instant::now();
    let (snap_tx, snap_rx) = bounded(opts.buffer_size());
    let (via_tx, via_rx) = bounded(opts.buffer_size());
    let (reconstructed, planned, generated) = std::thread::scope(|scope| {
        let planner = scope.spawn(move || run_planner(snap_rx, via_tx, hand, table, opts));
        let trajectory = scope.spawn(move || run_trajectory(via_rx, hand, opts));
        let mut publisher = Publisher {
            tx: Some(snap_tx),
            opts,
            waiting: Duration::ZERO,
        };
        let reconstructed =
            reconstruct_observed(views, table, &opts.reconstruction, &mut publisher)
                .map(|r| (r, publisher.waiting));
        // the membrane is at rest: its queries made here, where the planner would wait for
        // them at its first step at rest, then closing the buffer tells the planner
        if let (Ok((r, _)), Some(_), false) = (&reconstructed, &publisher.tx, opts.cancelled()) {
            let params = opts.planner_params();
            if let Some(q) = SurfaceQuery::at_rest(&r.membrane.snapshot(), &params) {
                publisher.send(Published::Rest(Arc::new(q)));
            }
        }
        drop(publisher);
        let planned = join(planner);
        (reconstructed, planned, join(trajectory))
    });
    let (reconstruction, waiting) = reconstructed?;
    let (planned, hp, hand_time, planning, snapshots) = planned?;
    if opts.cancelled() {
        return Err(GraspError::Cancelled);
    }
    let (trajectory, trajectory_time) = generated.ok_or(GraspError::Cancelled)?;
    let [preshape, hull, membrane] = reconstruction.timing_ms;
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let times = StageTimes {
        preshape,
        hull,
        membrane: (membrane - ms(waiting)).max(0.0),
        hand_preshape: ms(hand_time),
        planning: ms(planning),
        trajectory: ms(trajectory_time),
        wall: ms(t0.elapsed()),
    };
    Ok(finish_plan(
        Mode::Parallel,
        reconstruction,
        hp,
        planned,
        (trajectory, times, snapshots),
    ))
}
