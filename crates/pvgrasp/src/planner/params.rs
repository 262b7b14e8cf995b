//! The planner's parameters (§V-B, §VII-A) and the unit its distances are measured in.

use super::{Ascent, Gains};
use crate::hand::BarrierGains;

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
