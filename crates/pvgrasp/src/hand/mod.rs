//! The hand (§III-C, §V-B): fingers as kinematic chains from a URDF file, their kinematics,
//! the hand preshape and the barrier forces of the planner.
//!
//! A hand is a URDF file plus a small `hand.toml` ([`HandConfig`]) naming the palm link, the
//! fingertip links (in finger order), the fingertip radius and the approach axis. The palm
//! frame is the palm link's frame; everything a finger computes is in it (m, rad). The built-in
//! hand, `pvhand` ([`Hand::builtin`]), is the paper's four-finger, sixteen-joint hand at human
//! scale: four identical fingers on a 2.5 cm circle around the palm centre at 90° intervals,
//! each a base joint about the palm normal (±1.2 rad, to spread three fingers to 120°) and
//! three flexion joints (mcp −1.0…1.6, pip 0…1.9, dip 0…1.6 rad) on links of 5.0, 3.5 and
//! 2.5 cm; fingertip radius 1 cm, link capsules 0.9 cm, joint speeds 3 rad/s; the fingertip
//! centre reaches from the palm axis out to 11.8 cm.

mod barrier;
mod box_qp;
mod chain;
mod closing;
mod collision;
mod describe;
mod preshape;
mod urdf;

pub use barrier::{barrier_forces, barriers, Barrier, BarrierGains};
pub use chain::{ActuatedJoint, Chain, ChainJoint, Drive, IkOptions, IkSolution, Motion};
pub use closing::closing_palm;
pub use collision::{capsules, fingers_collide, fingertip_centres, fingertips_apart, Capsule};
pub use describe::{describe, FingerDescription, HandDescription, JointDescription, Workspace};
pub use preshape::{preshape_hand, HandPreshape, HandPreshapeError, PreshapeOptions};
pub use urdf::{hand_from_urdf, HandConfig};

use crate::rng::SplitMix64;
use crate::Vec3;
use nalgebra::{DVector, Isometry3};
use std::path::Path;

/// The built-in hand's URDF and configuration, embedded in the binary.
pub const BUILTIN_URDF: &str = include_str!("../../assets/pvhand.urdf");
/// See [`BUILTIN_URDF`].
pub const BUILTIN_CONFIG: &str = include_str!("../../assets/pvhand.toml");

/// Why a hand could not be loaded.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum HandError {
    #[error("{file}: {message}")]
    Io { file: String, message: String },
    #[error("{file}: not a valid hand.toml: {message}")]
    Config { file: String, message: String },
    #[error("{file}: field {field}: {message}")]
    Field {
        file: String,
        field: String,
        message: String,
    },
    #[error("{file}: not a valid URDF: {message}")]
    Urdf { file: String, message: String },
    #[error("{file}: there is no link named {link:?}")]
    MissingLink { file: String, link: String },
    #[error("{file}: fingertip link {tip:?} is not a descendant of the palm link {palm:?}")]
    NotDescendant {
        file: String,
        tip: String,
        palm: String,
    },
    #[error("{file}: joint {joint:?} {message}")]
    Joint {
        file: String,
        joint: String,
        message: String,
    },
}

/// A finger: its name, fingertip link and chain.
#[derive(Clone, Debug, PartialEq)]
pub struct Finger {
    pub name: String,
    pub tip_link: String,
    pub comment: Option<String>,
    pub chain: Chain,
    /// The median manipulability over the joint ranges (the singularity barrier's scale).
    pub typical_manipulability: f64,
}

/// A multi-fingered hand.
#[derive(Clone, Debug, PartialEq)]
pub struct Hand {
    pub name: String,
    pub palm_link: String,
    pub fingers: Vec<Finger>,
    /// Fingertip sphere radius (m).
    pub fingertip_radius: f64,
    /// Radius of the capsules around the finger links (m).
    pub link_radius: f64,
    /// Unit approach axis in the palm frame: the direction the hand moves toward the object.
    pub approach_axis: Vec3,
}

impl Hand {
    /// The built-in hand, `pvhand` (see the module documentation).
    pub fn builtin() -> Self {
        Self::from_sources(BUILTIN_CONFIG, "pvhand.toml", |_| {
            Ok(BUILTIN_URDF.to_string())
        })
        .expect("the built-in hand is valid")
    }

    /// The hand described by the `hand.toml` at `path` (its `urdf` relative to it).
    pub fn load(path: &Path) -> Result<Self, HandError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| HandError::Io {
            file: file.clone(),
            message: e.to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("")).to_path_buf();
        Self::from_sources(&text, &file, |urdf| {
            let p = dir.join(urdf);
            std::fs::read_to_string(&p).map_err(|e| HandError::Io {
                file: p.display().to_string(),
                message: e.to_string(),
            })
        })
    }

    /// The hand of the toml text `config` (named `file` in errors), reading its URDF with
    /// `read_urdf` (given the `urdf` field).
    pub fn from_sources(
        config: &str,
        file: &str,
        read_urdf: impl FnOnce(&str) -> Result<String, HandError>,
    ) -> Result<Self, HandError> {
        let c: HandConfig = toml::from_str(config).map_err(|e| HandError::Config {
            file: file.to_string(),
            message: e.message().replace('\n', " "),
        })?;
        let urdf = read_urdf(&c.urdf)?;
        hand_from_urdf(&c, file, &urdf, &c.urdf)
    }

    /// Fingertip centre of finger `f` at joint positions `q` (m, palm frame).
    pub fn fingertip(&self, f: usize, q: &DVector<f64>) -> Vec3 {
        self.fingers[f].chain.fingertip(q)
    }

    /// Fingertip centre of finger `f` in the world frame, the palm at `palm` (palm → world).
    pub fn fingertip_in_world(&self, palm: &Isometry3<f64>, f: usize, q: &DVector<f64>) -> Vec3 {
        (palm * nalgebra::Point3::from(self.fingertip(f, q))).coords
    }

    /// Every finger of `fingers` reaching for its fingertip-centre target in `targets` (m,
    /// world frame, in the same order) by IK (`ik`), the palm at `palm` (palm → world), each
    /// from and into its entry of `joints` (one per finger of the hand). Returns the largest
    /// residual (m) and, per finger, where its fingertip ends relative to its target (m, world
    /// frame).
    pub fn reach(
        &self,
        palm: &Isometry3<f64>,
        fingers: &[usize],
        targets: &[Vec3],
        joints: &mut [DVector<f64>],
        ik: &IkOptions,
    ) -> (f64, Vec<Vec3>) {
        let to_palm = palm.inverse();
        let mut worst: f64 = 0.0;
        let mut short = Vec::with_capacity(fingers.len());
        for (&f, target) in fingers.iter().zip(targets) {
            let chain = &self.fingers[f].chain;
            let local = (to_palm * nalgebra::Point3::from(*target)).coords;
            let sol = chain.inverse(&local, &joints[f], ik);
            worst = worst.max(sol.residual);
            short.push(palm.rotation * (sol.fingertip - local));
            joints[f] = sol.q;
        }
        (worst, short)
    }

    /// The axis-aligned box (palm frame, m) of `samples` fingertip positions of finger `f` drawn
    /// uniformly over its joint ranges, seeded for repeatability.
    pub fn workspace(&self, f: usize, samples: usize) -> (Vec3, Vec3) {
        let chain = &self.fingers[f].chain;
        let mut rng = SplitMix64::new(0x5eed ^ f as u64);
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for _ in 0..samples.max(1) {
            let p = chain.fingertip(&chain.random_configuration(&mut rng));
            lo = lo.inf(&p);
            hi = hi.sup(&p);
        }
        (lo, hi)
    }

    /// Distance between the fingertip spheres of fingers `a` and `b` (m; negative overlap).
    pub fn fingertip_gap(&self, a: (usize, &DVector<f64>), b: (usize, &DVector<f64>)) -> f64 {
        (self.fingertip(a.0, a.1) - self.fingertip(b.0, b.1)).norm() - 2.0 * self.fingertip_radius
    }

    /// Distance from finger `f`'s fingertip sphere to the palm plane (m; the plane through the
    /// palm origin normal to the approach axis).
    pub fn palm_gap(&self, f: usize, q: &DVector<f64>) -> f64 {
        self.fingertip(f, q).dot(&self.approach_axis) - self.fingertip_radius
    }
}

#[cfg(test)]
mod tests;
