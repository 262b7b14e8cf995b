//! # pvgrasp
//!
//! Parallel visual grasp planning for unknown objects with a multi-fingered hand, after
//! Lippiello, Ruggiero, Siciliano and Villani, "Visual Grasp Planning for Unknown Objects Using
//! a Multi-Fingered Robotic Hand" (IEEE/ASME Trans. Mechatronics). Section numbers in the doc
//! comments (§III-A, §IV, …) are the paper's.
//!
//! Units are SI throughout (metres, seconds, newtons, radians). The world frame has +z up and
//! the table is the plane z = 0.
//!
//! Stages, one module each, with plain data in and out:
//! - [`mesh`]: triangle meshes (OBJ, STL, PLY), point queries, measures, built-in objects.
//! - [`camera`]: the pinhole camera with radial-tangential distortion.
//! - [`stations`]: camera station layouts on the acquisition sphere (§III-A, Fig. 3).
//! - [`render`]: synthetic capture of a mesh on a table, as a camera would see it.
//! - [`acquisition`]: the acquisition procedure of §III (blob detection, sphere, stations).
//! - [`capture`]: synthetic capture (render + acquisition + perturbations) written to disk.
//! - [`views`]: posed views in `transforms.json` (nerfstudio convention): read, validate, write.
//! - [`silhouette`]: silhouettes and bounding boxes from images (§III-A).
//! - [`preshape`]: the polyhedron of the bounding-box planes and the initial ellipsoid (§III-B).
//! - [`visual_hull`]: the visual hull V and its signed distance estimate (§IV).
//! - [`membrane`]: the elastic membrane that shrinks onto the visual hull (§IV).
//! - [`reconstruction`]: preshape, hull and membrane together: the object's surface.
//! - [`hand`]: the hand from URDF: kinematics, hand preshaping, barrier forces (§III-C, §V-B).
//! - [`grasp`]: reconstruction and planning together, one planner step per membrane step.
//! - [`planner`]: the local grasp planner on the evolving surface (§V).
//! - [`fidelity`]: a reconstruction measured against the carved exact hull and the true object.

pub mod acquisition;
pub mod camera;
pub mod capture;
mod cores;
pub mod fidelity;
pub mod glb;
pub mod global;
pub mod grasp;
pub mod grip;
pub mod hand;
pub mod membrane;
pub mod mesh;
pub mod picture;
pub mod planner;
pub mod preshape;
pub mod quality;
pub mod reconstruction;
pub mod render;
pub mod report;
pub mod rng;
pub mod silhouette;
pub mod stations;
pub mod trajectory;
pub mod views;
pub mod visual_hull;

/// 3-vectors in metres (points, directions), in the frame the context states.
pub type Vec3 = nalgebra::Vector3<f64>;
