//! The hand as plain data for `pvgrasp hand` (INTERFACE.md): fingers, joints with limits, the
//! fingertip radius and each finger's sampled workspace.

use super::Hand;
use serde::Serialize;

/// An actuated joint: limits in rad (or m) and rad/s (or m/s); `None` where there is none (a
/// continuous joint's position, an unspecified speed).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct JointDescription {
    pub name: String,
    pub lower: Option<f64>,
    pub upper: Option<f64>,
    pub velocity: Option<f64>,
}

/// The axis-aligned box of sampled fingertip positions (m, palm frame).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Workspace {
    pub min: [f64; 3],
    pub max: [f64; 3],
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FingerDescription {
    pub name: String,
    pub tip_link: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub comment: Option<String>,
    pub joints: Vec<JointDescription>,
    pub workspace: Workspace,
}

#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct HandDescription {
    pub name: String,
    pub palm_link: String,
    pub fingertip_radius: f64,
    pub link_radius: f64,
    pub approach_axis: [f64; 3],
    pub fingers: Vec<FingerDescription>,
}

/// `hand` described, each workspace from `samples` fingertip positions over the joint ranges.
pub fn describe(hand: &Hand, samples: usize) -> HandDescription {
    let finite = |v: f64| v.is_finite().then_some(v);
    HandDescription {
        name: hand.name.clone(),
        palm_link: hand.palm_link.clone(),
        fingertip_radius: hand.fingertip_radius,
        link_radius: hand.link_radius,
        approach_axis: hand.approach_axis.into(),
        fingers: hand
            .fingers
            .iter()
            .enumerate()
            .map(|(k, f)| {
                let (min, max) = hand.workspace(k, samples);
                FingerDescription {
                    name: f.name.clone(),
                    tip_link: f.tip_link.clone(),
                    comment: f.comment.clone(),
                    joints: f
                        .chain
                        .actuated
                        .iter()
                        .map(|a| JointDescription {
                            name: a.name.clone(),
                            lower: finite(a.lower),
                            upper: finite(a.upper),
                            velocity: finite(a.velocity),
                        })
                        .collect(),
                    workspace: Workspace {
                        min: min.into(),
                        max: max.into(),
                    },
                }
            })
            .collect(),
    }
}
