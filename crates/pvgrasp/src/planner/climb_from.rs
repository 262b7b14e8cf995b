//! The local climb (`ascent.rs`) started at a grasp given by its grid points and hand: Table
//! I's check (`global::compare`) that the global search's optimum is an optimum of the local
//! climb as well. Where the climb from the optimum makes no move, the two searches agree on
//! what a better grasp is, so a large d_M means the local climbs started in another basin; a
//! move would show a better grasp next to the optimum that the search refused (its hand fit
//! starts every grasp afresh, the climb's IK from the grasp before) or missed.

use super::{Planner, PlannerParams, SurfaceQuery};
use crate::hand::{Hand, HandPreshape};
use crate::membrane::Snapshot;
use crate::quality::EpsilonMemo;
use crate::Vec3;
use nalgebra::{DVector, Isometry3};
use std::sync::Arc;

/// Where a climb from a given grasp ended ([`Planner::climb_from`]).
#[derive(Clone, Debug, PartialEq)]
pub struct ClimbFrom {
    /// Whether the hand held the grasp climbed from: every grasping finger within
    /// `reach_tolerance` of its fingertip target and no two fingers colliding.
    pub held: bool,
    /// The moves the climb made.
    pub moves: usize,
    /// The grid points, contacts (m) and outward normals where it ended, in the fingers' order
    /// (the start's when it made no move).
    pub points: Vec<usize>,
    pub contacts: Vec<Vec3>,
    pub normals: Vec<Vec3>,
}

impl<'h> Planner<'h> {
    /// A planner on `snap`, the surface at rest, with the queries on it `at_rest`
    /// (`SurfaceQuery::at_rest` of `snap` with `params`), for climbs from grasps of its own
    /// choosing ([`Planner::climb_from`]): the hand preshape `preshape`, the table plane `table`
    /// (unit upward normal, m), `params` (the ascent's `measure` is the one climbed).
    pub fn on_surface_at_rest(
        hand: &'h Hand,
        preshape: &HandPreshape,
        snap: &Snapshot,
        at_rest: Arc<SurfaceQuery>,
        table: Option<[f64; 4]>,
        params: PlannerParams,
    ) -> Self {
        let mut planner = Self::new(hand, preshape, snap, table, params);
        planner.rest_on(at_rest);
        snap.normals();
        planner
    }

    /// The ascent of the planner's measure (`PlannerParams::ascent`) from the grasp on grid
    /// points `points` of `snap` (the surface at rest; the fingers' order), the hand first at
    /// `palm` (palm → world) with `joints` (rad, one vector per finger of the hand), its IK
    /// from there: the climb a start of the local plan makes, with the same moves, limits
    /// (each no farther than at this start) and crease penalty. Leaves `self` as it is.
    pub fn climb_from(
        &self,
        snap: &Snapshot,
        points: &[usize],
        palm: &Isometry3<f64>,
        joints: &[DVector<f64>],
    ) -> ClimbFrom {
        let mut planner = self.clone();
        let contacts: Vec<Vec3> = points.iter().map(|&k| snap.positions[k]).collect();
        let normals: Vec<Vec3> = points.iter().map(|&k| snap.normal(k)).collect();
        let centroid = contacts.iter().sum::<Vec3>() / contacts.len().max(1) as f64;
        planner.points = points.to_vec();
        planner.off_grid = vec![None; points.len()];
        planner.palm_offset = palm.translation.vector - centroid;
        planner.rotation = palm.rotation;
        planner.joints = joints.to_vec();
        let reached = planner.reach_at(snap, contacts, normals);
        let held = planner.hand_holds(
            &planner.joints,
            reached.ik_residual,
            planner.params.reach_tolerance,
        );
        let start = planner.grasp_of(snap, reached);
        planner.history.push(start);
        let climb = planner.ascend(snap, &EpsilonMemo::default());
        let end = planner
            .history
            .last()
            .expect("the grasp climbed from is in the history");
        ClimbFrom {
            held,
            moves: climb.moves,
            points: end.points.clone(),
            contacts: end.contacts.clone(),
            normals: end.normals.clone(),
        }
    }
}
