//! A hand from a URDF file (parsed by urdf-rs) and its `hand.toml`: each finger is the chain of
//! joints from the palm link down to its fingertip link.

use super::chain::{ActuatedJoint, Chain, ChainJoint, Drive, Motion};
use super::{Finger, Hand, HandError};
use crate::Vec3;
use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use serde::Deserialize;
use std::collections::HashMap;

/// `hand.toml`: what the URDF does not say.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HandConfig {
    /// The hand's name (default: the URDF robot's name).
    pub name: Option<String>,
    /// The URDF file, relative to the toml file.
    pub urdf: String,
    /// The link whose frame is the palm frame.
    pub palm_link: String,
    /// One link per finger, whose origin is the fingertip centre; the order is the finger order.
    pub fingertip_links: Vec<String>,
    /// Finger names (default f0, f1, …).
    pub finger_names: Option<Vec<String>>,
    /// Free text per finger.
    pub comments: Option<Vec<String>>,
    /// Fingertip sphere radius (m).
    pub fingertip_radius: f64,
    /// Radius of the capsules around the finger links (m; default: the fingertip radius).
    pub link_radius: Option<f64>,
    /// The direction the hand approaches along, in the palm frame (normalised).
    pub approach_axis: [f64; 3],
}

fn pose(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

/// Checks the config's fields (`file` names it in errors).
fn check_config(c: &HandConfig, file: &str) -> Result<Vec3, HandError> {
    let field = |field: &str, message: String| HandError::Field {
        file: file.to_string(),
        field: field.to_string(),
        message,
    };
    if c.fingertip_links.is_empty() {
        return Err(field("fingertip_links", "names no link".into()));
    }
    for (name, len) in [
        ("finger_names", c.finger_names.as_ref().map(Vec::len)),
        ("comments", c.comments.as_ref().map(Vec::len)),
    ] {
        if let Some(len) = len.filter(|&l| l != c.fingertip_links.len()) {
            return Err(field(
                name,
                format!("has {len} entries for {} fingers", c.fingertip_links.len()),
            ));
        }
    }
    if !(c.fingertip_radius.is_finite() && c.fingertip_radius > 0.0) {
        return Err(field(
            "fingertip_radius",
            "must be a positive length (m)".into(),
        ));
    }
    if let Some(r) = c.link_radius.filter(|r| !(r.is_finite() && *r > 0.0)) {
        return Err(field(
            "link_radius",
            format!("{r} is not a positive length (m)"),
        ));
    }
    Vec3::from(c.approach_axis)
        .try_normalize(1e-9)
        .filter(|a| a.iter().all(|v| v.is_finite()))
        .ok_or_else(|| field("approach_axis", "must be a non-zero vector".into()))
}

/// The hand described by `config` (from the file `config_file`) and the URDF text `urdf`
/// (from `urdf_file`).
pub fn hand_from_urdf(
    config: &HandConfig,
    config_file: &str,
    urdf: &str,
    urdf_file: &str,
) -> Result<Hand, HandError> {
    let approach = check_config(config, config_file)?;
    let robot = urdf_rs::read_from_string(urdf).map_err(|e| HandError::Urdf {
        file: urdf_file.to_string(),
        message: e.to_string().replace('\n', " "),
    })?;
    let links: Vec<&str> = robot.links.iter().map(|l| l.name.as_str()).collect();
    let missing = |link: &str| HandError::MissingLink {
        file: urdf_file.to_string(),
        link: link.to_string(),
    };
    if !links.contains(&config.palm_link.as_str()) {
        return Err(missing(&config.palm_link));
    }
    let parent_joint: HashMap<&str, &urdf_rs::Joint> = robot
        .joints
        .iter()
        .map(|j| (j.child.link.as_str(), j))
        .collect();
    let mut fingers = Vec::new();
    for (k, tip) in config.fingertip_links.iter().enumerate() {
        if !links.contains(&tip.as_str()) {
            return Err(missing(tip));
        }
        // walk up from the tip to the palm
        let mut path = Vec::new();
        let mut link = tip.as_str();
        while link != config.palm_link {
            let Some(j) = parent_joint.get(link) else {
                return Err(HandError::NotDescendant {
                    file: urdf_file.to_string(),
                    tip: tip.clone(),
                    palm: config.palm_link.clone(),
                });
            };
            if path.len() > robot.joints.len() {
                return Err(HandError::Urdf {
                    file: urdf_file.to_string(),
                    message: format!("the joints above {tip} form a cycle"),
                });
            }
            path.push(*j);
            link = j.parent.link.as_str();
        }
        path.reverse();
        let chain = chain_of(&path, urdf_file, tip)?;
        let typical_manipulability = typical_manipulability(&chain);
        fingers.push(Finger {
            typical_manipulability,
            name: config
                .finger_names
                .as_ref()
                .map_or_else(|| format!("f{k}"), |n| n[k].clone()),
            tip_link: tip.clone(),
            comment: config.comments.as_ref().map(|c| c[k].clone()),
            chain,
        });
    }
    Ok(Hand {
        name: config.name.clone().unwrap_or_else(|| robot.name.clone()),
        palm_link: config.palm_link.clone(),
        fingers,
        fingertip_radius: config.fingertip_radius,
        link_radius: config.link_radius.unwrap_or(config.fingertip_radius),
        approach_axis: approach,
    })
}

/// The chain of `path` (joints from the palm down to `tip`).
fn chain_of(path: &[&urdf_rs::Joint], file: &str, tip: &str) -> Result<Chain, HandError> {
    use urdf_rs::JointType as T;
    let joint_error = |j: &urdf_rs::Joint, message: String| HandError::Joint {
        file: file.to_string(),
        joint: j.name.clone(),
        message,
    };
    let mut pending = Isometry3::identity();
    let mut joints = Vec::new();
    let mut actuated = Vec::new();
    let mut mimics = Vec::new();
    for j in path {
        let numbers = j
            .origin
            .xyz
            .iter()
            .chain(j.origin.rpy.iter())
            .chain(j.axis.xyz.iter());
        if numbers.clone().any(|v| !v.is_finite()) {
            return Err(joint_error(j, "has a non-finite origin or axis".into()));
        }
        let origin = pending * pose(&j.origin);
        let motion = match j.joint_type {
            T::Fixed => {
                pending = origin;
                continue;
            }
            T::Revolute | T::Continuous => Motion::Revolute,
            T::Prismatic => Motion::Prismatic,
            ref other => {
                return Err(joint_error(
                    j,
                    format!("{other:?} joints are not supported"),
                ));
            }
        };
        pending = Isometry3::identity();
        let axis = Vec3::from(j.axis.xyz.0)
            .try_normalize(1e-9)
            .ok_or_else(|| joint_error(j, "has a zero axis".into()))?;
        let (lower, upper) = if j.joint_type == T::Continuous {
            (f64::NEG_INFINITY, f64::INFINITY)
        } else {
            (j.limit.lower, j.limit.upper)
        };
        if lower.is_nan() || upper.is_nan() || lower > upper {
            return Err(joint_error(j, format!("limits {lower} > {upper}")));
        }
        if j.joint_type != T::Continuous && !(lower.is_finite() && upper.is_finite()) {
            return Err(joint_error(
                j,
                format!("has limits {lower}, {upper}: only a continuous joint may be unbounded"),
            ));
        }
        let drive = match &j.mimic {
            Some(m) => {
                let (mul, off) = (m.multiplier.unwrap_or(1.0), m.offset.unwrap_or(0.0));
                if !(mul.is_finite() && off.is_finite()) {
                    return Err(joint_error(
                        j,
                        "has a non-finite mimic multiplier or offset".into(),
                    ));
                }
                mimics.push((joints.len(), m.joint.clone()));
                Drive::Mimic {
                    of: usize::MAX,
                    multiplier: m.multiplier.unwrap_or(1.0),
                    offset: m.offset.unwrap_or(0.0),
                }
            }
            None => {
                actuated.push(ActuatedJoint {
                    name: j.name.clone(),
                    lower,
                    upper,
                    velocity: if j.limit.velocity > 0.0 {
                        j.limit.velocity
                    } else {
                        f64::INFINITY
                    },
                });
                Drive::Actuated(actuated.len() - 1)
            }
        };
        joints.push(ChainJoint {
            name: j.name.clone(),
            origin,
            axis,
            motion,
            drive,
        });
    }
    for (k, master) in mimics {
        let of = actuated
            .iter()
            .position(|a| a.name == master)
            .ok_or_else(|| HandError::Joint {
                file: file.to_string(),
                joint: joints[k].name.clone(),
                message: format!("mimics {master}, which is not an actuated joint of its finger"),
            })?;
        if let Drive::Mimic { of: slot, .. } = &mut joints[k].drive {
            *slot = of;
        }
    }
    if actuated.is_empty() {
        return Err(HandError::Field {
            file: file.to_string(),
            field: tip.to_string(),
            message: "the fingertip link has no moving joint between it and the palm".into(),
        });
    }
    Ok(Chain {
        joints,
        actuated,
        tip: pending,
    })
}

/// The median manipulability over 255 seeded random configurations (a positive floor keeps a
/// finger with fewer than three joints usable).
fn typical_manipulability(chain: &Chain) -> f64 {
    let mut rng = crate::rng::SplitMix64::new(0x3a61);
    let mut w: Vec<f64> = (0..255)
        .map(|_| chain.manipulability(&chain.random_configuration(&mut rng)))
        .collect();
    w.sort_by(f64::total_cmp);
    w[127].max(1e-12)
}
