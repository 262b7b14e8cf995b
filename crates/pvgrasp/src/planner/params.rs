//! The planner's parameters (§V-B, §VII-A), the unit its distances are measured in, and the
//! parameters of the ascent beyond the paper (`ascent.rs`).

use super::Gains;
use crate::hand::BarrierGains;
use crate::quality::{Measure, QualityOptions};

/// The unit of the distances in f_Π and f_cm.
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LengthUnit {
    /// Metres, the formulas of §V-B as written: the area force (k_a = 1 N on a unit vector)
    /// then outweighs the plane and centre-of-mass forces about sixty-fold on a hand-sized
    /// object.
    Metre,
    /// The object's size ρ, the largest distance from c_m to the surface (default): every
    /// contribution is of order k, the paper's "same weight for all the contributions" (§VII-A).
    ObjectSize,
}

/// The planner's parameters. (As a configuration table, without `gains` and `barrier`: those
/// are tables of their own.)
#[derive(Clone, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    #[serde(skip)]
    pub gains: Gains,
    #[serde(skip)]
    pub barrier: BarrierGains,
    /// δ_f, the fingertips' distance from the surface while planning (m; §VII-A: 0.02).
    pub safety_distance: f64,
    /// Step cap.
    pub max_iterations: usize,
    /// The unit of the distances in f_Π and f_cm.
    pub length_unit: LengthUnit,
    /// A contact may only move where its finger reaches the target this well (m), or better
    /// than it reaches the present one.
    pub reach_tolerance: f64,
    /// k_reach (N per unit length), part of f_b: pulls a contact whose fingertip target the
    /// finger cannot reach toward the point it does reach. Off by default: at 5 it cut the
    /// out-of-reach corpus cases from 22 to 17 of 94 but left the teddy's grasp 4.7° off
    /// equilateral.
    pub k_reach: f64,
    /// Beyond the paper: after the grid search, slide the contacts off the grid points to the
    /// forces' balance (see `refine`); false keeps the paper's grid-bound result.
    pub refine: bool,
    /// η (m/N), the largest step (m) and the step cap of the refinement.
    pub refine_rate: f64,
    pub refine_max_step: f64,
    pub refine_steps: usize,
    /// How far the palm may move from the preshape's place relative to the contacts (m) so
    /// that the fingers reach (0: the palm keeps the preshape's offset).
    pub max_palm_shift: f64,
    /// Beyond the paper: the hill climb of a quality measure from the final grasp (see
    /// `ascent`); `measure = None` keeps the paper's result.
    pub ascent: Ascent,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            gains: Gains::default(),
            barrier: BarrierGains::default(),
            safety_distance: 0.02,
            max_iterations: 5000,
            length_unit: LengthUnit::ObjectSize,
            k_reach: 0.0,
            reach_tolerance: 1e-3,
            refine: true,
            refine_rate: 0.002,
            refine_max_step: 5e-4,
            refine_steps: 3000,
            max_palm_shift: 0.03,
            ascent: Ascent::default(),
        }
    }
}

/// The ascent's parameters (as a configuration table: `[planner.ascent]`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct Ascent {
    /// The measure climbed; `None` keeps the paper's result (`measure = "none"` in a table).
    #[serde(with = "measure_or_none")]
    pub measure: Option<Measure>,
    /// The most moves (one contact, one grid step each).
    pub max_moves: usize,
    /// With k_cm > 0: how far the grasp plane may pass from c_m (m), or as far as it did at
    /// the start if that was farther.
    pub plane_tolerance: f64,
    /// How far the grasp plane may turn from the hand preshape's, the plane the fingers close
    /// in (rad), or as far as it had at the start if that was farther: the global search's
    /// `max_plane_tilt`, so that both methods search the same grasps.
    pub max_plane_tilt: f64,
    /// How many rings out a contact may move when no move one ring out improves the grasp
    /// (1: the paper's neighbourhood of Fig. 7 only).
    pub max_ring: usize,
    /// Pair moves: when no move of one contact `r` rings out (`r` up to this) is taken, two
    /// contacts move at once, each within `r` rings, before the contacts look farther out (0,
    /// the default: one contact at a time only; `compare` climbs with 1, see
    /// `global::compare::LOCAL_PAIR_RING`). Under the plane limits (with k_cm > 0 within
    /// `plane_tolerance` of c_m, and within `max_plane_tilt`) one contact can hardly move
    /// without another.
    pub pair_ring: usize,
    /// Of a stage's pair moves that could improve the measure, how many (the best by value, or
    /// by the bound of Q3) are measured exactly and tried for the hand.
    pub pair_candidates: usize,
    /// How many starts the climb is made from: the paper's grasp and that grasp turned about
    /// the approach axis by fractions of a finger slot (`starts.rs`); the highest climb is
    /// taken (1: the paper's grasp only).
    pub starts: usize,
    /// More starts: the paper's grasp tilted by this angle (rad) each way about two axes in
    /// the preshape's grasp plane through c_m (0: none).
    pub start_tilt: f64,
    /// More starts where k_cm = 0 (no c_m constraint): the paper's grasp moved along the
    /// normal of the preshape's grasp plane each way by this share of ρ (0: none).
    pub start_shift: f64,
    /// More starts with four fingers or more: the paper's grasp bent into a saddle, each
    /// contact moved along the normal of the preshape's grasp plane by this share of ρ times
    /// cos 2θ (θ its angle about that normal from the first contact's), each way (0:
    /// none). No rigid motion gives such a grasp, and three contacts always lie in a plane.
    pub start_saddle: f64,
    /// A start the hand cannot follow the whole way (a finger out of reach at a via point, a
    /// contact that would jump or leave the table or the room to hover, the plane past its
    /// limits) is climbed from the last via point the hand held when that is at least this
    /// share of the way; 1: only starts slid the whole way, as before. For Q1 and Q2; Q3 has
    /// `start_least_way_q3`. (`pvgrasp compare`, 1 → 0.25: the bunny's k_cm = 1 Q1 84% → 90%
    /// of the global optimum, its k_cm = 0 Q2 82% → 87%, the duck's k_cm = 0 Q1 84% → 97%; on
    /// the bunny 4 of 10 starts had been kept.)
    pub start_least_way: f64,
    /// `start_least_way` for Q3 (1 by default: Q3 trials cost a hull each, and partial starts
    /// raised no Q3 row of Table I by more than 2%, while they more than doubled the bunny's
    /// k_cm = 0 Q3 plan, 49 → 128 ms).
    pub start_least_way_q3: f64,
    /// IK restarts (besides the warm start) for the hand at a climb's trial; the planner's
    /// other IKs make 2. (1 against 2: the same values on all 30 rows of Table I over the teddy,
    /// the bottle and three corpus objects; most trials the hand refuses are out of its reach,
    /// where every restart is spent. 0 halved the climbs' IK time, the bunny's k_cm = 0 Q1
    /// plan 103 → 81 ms, but refused moves a restart finds the hand for: the teddy's k_cm = 0
    /// Q2 1.622 → 1.444, 82% of the global optimum, and its k_cm = 1 Q2 0.941 → 0.892.)
    pub trial_restarts: usize,
    /// The crease (`Snapshot::crease_angle`, rad) above which a contact's normal is not
    /// trusted, and the measure's penalty per radian of crease above it at each contact
    /// (0: none).
    pub crease_threshold: f64,
    pub crease_penalty: f64,
    /// The friction model of Q3 (the grasp options' `quality`, set by the pipeline).
    #[serde(skip)]
    pub quality: QualityOptions,
}

impl Default for Ascent {
    fn default() -> Self {
        Self {
            measure: Some(Measure::Q3),
            max_moves: 60,
            plane_tolerance: 2e-3,
            max_plane_tilt: 30f64.to_radians(),
            max_ring: 6,
            pair_ring: 0,
            pair_candidates: 16,
            starts: 4,
            start_tilt: 15f64.to_radians(),
            start_shift: 0.4,
            start_saddle: 0.2,
            start_least_way: 0.25,
            start_least_way_q3: 1.0,
            trial_restarts: 1,
            crease_threshold: 60f64.to_radians(),
            crease_penalty: 0.3,
            quality: QualityOptions::default(),
        }
    }
}

/// `Option<Measure>` as `"q1"`, `"q2"`, `"q3"` or `"none"` (TOML has no null).
mod measure_or_none {
    use crate::quality::Measure;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(m: &Option<Measure>, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(m.map_or("none", |m| m.name()))
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<Measure>, D::Error> {
        let name = String::deserialize(d)?;
        match name.as_str() {
            "none" => Ok(None),
            _ => Measure::ALL
                .into_iter()
                .find(|m| m.name() == name)
                .map(Some)
                .ok_or_else(|| {
                    serde::de::Error::custom(format!(
                        "unknown measure `{name}`: expected q1, q2, q3 or none"
                    ))
                }),
        }
    }
}
