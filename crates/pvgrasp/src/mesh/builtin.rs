//! Built-in procedural objects at the paper's scale, for demos and tests.
//!
//! Every object rests on the table (its lowest point at z = 0) and is centred in x and y, in
//! metres. The two objects of the paper's experiments (§VII-B, Fig. 5), both about 11 cm tall:
//! [`bottle`], a surface of revolution with a body, shoulders, a neck and a lip; and [`teddy`], a
//! sitting bear assembled from overlapping ellipsoids (body, head, snout, ears, arms, legs),
//! whose parts form a union like the multi-part OBJ files of the corpus.

use super::Mesh;
use crate::Vec3;
use nalgebra::{Rotation3, Vector3};
use std::f64::consts::{PI, TAU};

/// The names accepted by [`by_name`] (and by the CLI as `builtin:NAME`).
pub const NAMES: &[&str] = &["teddy", "bottle", "sphere", "box", "cylinder", "ellipsoid"];

/// A built-in object by name: `teddy`, `bottle`, `sphere` (8 cm), `box` (6 × 5 × 7 cm),
/// `cylinder` (radius 3 cm, 10 cm tall), `ellipsoid` (semi-axes 3, 2, 4.5 cm).
pub fn by_name(name: &str) -> Option<Mesh> {
    Some(match name {
        "teddy" => teddy(),
        "bottle" => bottle(),
        "sphere" => sphere(0.04, 64),
        "box" => cuboid(Vec3::new(0.06, 0.05, 0.07)),
        "cylinder" => cylinder(0.03, 0.10, 64),
        "ellipsoid" => ellipsoid(Vec3::new(0.03, 0.02, 0.045), 64),
        _ => return None,
    })
}

/// The triangles of a closed grid surface: vertex 0 is the north pole, then `rings` rings of
/// `around` vertices each (ring r, position j at 1 + r·around + j), then the south pole. Wound
/// counter-clockwise seen from outside when the rings run counter-clockwise seen from the
/// north pole and are listed from north to south.
pub fn grid_triangles(rings: usize, around: usize) -> Vec<[u32; 3]> {
    let n = around as u32;
    let south = (1 + rings * around) as u32;
    let at = |ring: u32, j: u32| 1 + ring * n + (j % n);
    let mut triangles = Vec::with_capacity(2 * rings * around);
    for j in 0..n {
        triangles.push([0, at(0, j), at(0, j + 1)]);
    }
    for i in 0..rings as u32 - 1 {
        for j in 0..n {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            triangles.push([a, b, c]);
            triangles.push([b, d, c]);
        }
    }
    let last = rings as u32 - 1;
    for j in 0..n {
        triangles.push([south, at(last, j + 1), at(last, j)]);
    }
    triangles
}

/// A closed surface from rings of equal length listed from top to bottom, closed by a north
/// and a south pole (see [`grid_triangles`]).
fn ringed_surface(north: Vec3, rings: &[Vec<Vec3>], south: Vec3) -> Mesh {
    let mut vertices = vec![north];
    for r in rings {
        vertices.extend(r);
    }
    vertices.push(south);
    Mesh::single(vertices, grid_triangles(rings.len(), rings[0].len()))
}

/// An ellipsoid with semi-axes `semi` (m) along the axes of `rotation`, centred at `centre`,
/// with `segments` meridians and `segments / 2` rings of latitude.
pub fn ellipsoid_at(centre: Vec3, semi: Vec3, rotation: Rotation3<f64>, segments: usize) -> Mesh {
    let m = segments.max(6);
    let rings_n = (m / 2).max(3);
    let point = |theta: f64, phi: f64| {
        let local = Vector3::new(
            semi.x * theta.sin() * phi.cos(),
            semi.y * theta.sin() * phi.sin(),
            semi.z * theta.cos(),
        );
        centre + rotation * local
    };
    let rings: Vec<Vec<Vec3>> = (1..rings_n)
        .map(|i| {
            let theta = PI * i as f64 / rings_n as f64;
            (0..m)
                .map(|j| point(theta, TAU * j as f64 / m as f64))
                .collect()
        })
        .collect();
    ringed_surface(point(0.0, 0.0), &rings, point(PI, 0.0))
}

/// A surface of revolution about the z axis through `profile`, a list of (radius, height)
/// pairs from bottom to top (m); the first and last points lie on the axis and become poles.
pub fn revolution(profile: &[(f64, f64)], segments: usize) -> Mesh {
    let m = segments.max(6);
    let interior = &profile[1..profile.len() - 1];
    let rings: Vec<Vec<Vec3>> = interior
        .iter()
        .rev()
        .map(|&(r, z)| {
            (0..m)
                .map(|j| {
                    let phi = TAU * j as f64 / m as f64;
                    Vec3::new(r * phi.cos(), r * phi.sin(), z)
                })
                .collect()
        })
        .collect();
    let (_, z_top) = profile[profile.len() - 1];
    let (_, z_bottom) = profile[0];
    ringed_surface(
        Vec3::new(0.0, 0.0, z_top),
        &rings,
        Vec3::new(0.0, 0.0, z_bottom),
    )
}

/// A sphere of `radius` (m) resting on the table.
pub fn sphere(radius: f64, segments: usize) -> Mesh {
    ellipsoid(Vec3::repeat(radius), segments)
}

/// An axis-aligned ellipsoid with semi-axes `semi` (m) resting on the table.
pub fn ellipsoid(semi: Vec3, segments: usize) -> Mesh {
    ellipsoid_at(
        Vec3::new(0.0, 0.0, semi.z),
        semi,
        Rotation3::identity(),
        segments,
    )
}

/// An upright cylinder of `radius` and `height` (m) resting on the table.
pub fn cylinder(radius: f64, height: f64, segments: usize) -> Mesh {
    revolution(
        &[(0.0, 0.0), (radius, 0.0), (radius, height), (0.0, height)],
        segments,
    )
}

/// A box with edge lengths `size` (m) resting on the table.
pub fn cuboid(size: Vec3) -> Mesh {
    let h = size * 0.5;
    let vertices: Vec<Vec3> = (0..8)
        .map(|i| {
            Vec3::new(
                if i & 1 == 0 { -h.x } else { h.x },
                if i & 2 == 0 { -h.y } else { h.y },
                if i & 4 == 0 { 0.0 } else { size.z },
            )
        })
        .collect();
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3], // bottom (-z)
        [4, 5, 6],
        [5, 7, 6], // top (+z)
        [0, 1, 4],
        [1, 5, 4], // -y
        [2, 6, 3],
        [3, 6, 7], // +y
        [0, 4, 2],
        [2, 4, 6], // -x
        [1, 3, 5],
        [3, 7, 5], // +x
    ];
    Mesh::single(vertices, triangles)
}

/// The little bottle of the paper's experiments: 11 cm tall, a 2.5 cm-radius body, rounded
/// shoulders, a 0.9 cm-radius neck and a lip; about 5,000 triangles.
pub fn bottle() -> Mesh {
    let mut profile = vec![(0.0, 0.0), (0.0225, 0.0), (0.0245, 0.0015), (0.025, 0.004)];
    // straight body
    for k in 1..=12 {
        profile.push((0.025, 0.004 + 0.061 * k as f64 / 12.0));
    }
    // shoulders: a quarter-ellipse from the body (r 2.5 cm, z 6.5 cm) to the neck (0.9, 8.7)
    for k in 1..=14 {
        let a = 0.5 * PI * k as f64 / 14.0;
        profile.push((0.009 + 0.016 * a.cos(), 0.065 + 0.022 * a.sin()));
    }
    for k in 1..=5 {
        profile.push((0.009, 0.087 + 0.014 * k as f64 / 5.0));
    }
    profile.extend([
        (0.0105, 0.1015),
        (0.0105, 0.109),
        (0.0095, 0.110),
        (0.0, 0.110),
    ]);
    revolution(&profile, 64)
}

/// The teddy bear of the paper's experiments: a sitting bear about 11 cm tall, the union of
/// nine ellipsoids, facing −y.
pub fn teddy() -> Mesh {
    let seg = 40;
    let id = Rotation3::identity();
    let tilt = |angle: f64| Rotation3::from_axis_angle(&Vector3::y_axis(), angle);
    let mut parts = vec![
        ellipsoid_at(
            Vec3::new(0.0, 0.0, 0.040),
            Vec3::new(0.026, 0.022, 0.031),
            id,
            seg,
        ),
        ellipsoid_at(
            Vec3::new(0.0, -0.002, 0.083),
            Vec3::new(0.021, 0.019, 0.020),
            id,
            seg,
        ),
        ellipsoid_at(
            Vec3::new(0.0, -0.020, 0.079),
            Vec3::new(0.009, 0.008, 0.007),
            id,
            seg,
        ),
    ];
    for side in [-1.0, 1.0] {
        parts.push(ellipsoid_at(
            Vec3::new(side * 0.016, 0.0, 0.099),
            Vec3::new(0.008, 0.0045, 0.008),
            id,
            seg,
        ));
        parts.push(ellipsoid_at(
            Vec3::new(side * 0.029, -0.006, 0.050),
            Vec3::new(0.009, 0.009, 0.019),
            tilt(side * 0.45),
            seg,
        ));
        parts.push(ellipsoid_at(
            Vec3::new(side * 0.014, -0.014, 0.010),
            Vec3::new(0.010, 0.017, 0.010),
            id,
            seg,
        ));
    }
    rest_on_table(Mesh::union(parts))
}

/// `mesh` moved so that it is centred in x and y and its lowest point is at z = 0.
pub fn rest_on_table(mesh: Mesh) -> Mesh {
    let bb = mesh.aabb();
    let c = bb.center();
    mesh.translated(Vec3::new(-c.x, -c.y, -bb.min.z))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mesh::measure::{closed_surface_volume_centroid, volume_centroid};

    #[test]
    fn primitives_have_their_analytic_volumes() {
        let (v, c) = volume_centroid(&sphere(0.04, 128), 100);
        assert!(
            (v / (4.0 / 3.0 * PI * 0.04f64.powi(3)) - 1.0).abs() < 2e-3,
            "{v}"
        );
        assert!((c - Vec3::new(0.0, 0.0, 0.04)).norm() < 1e-6);
        let (v, _) = volume_centroid(&cylinder(0.03, 0.1, 256), 100);
        assert!((v / (PI * 0.03f64.powi(2) * 0.1) - 1.0).abs() < 1e-3, "{v}");
    }

    #[test]
    fn every_builtin_rests_on_the_table_and_is_outward_wound() {
        for name in NAMES {
            let m = by_name(name).unwrap();
            m.validate(std::path::Path::new(name)).unwrap();
            let bb = m.aabb();
            assert!(bb.min.z.abs() < 1e-9, "{name} min z {}", bb.min.z);
            assert!(bb.center().xy().norm() < 1e-3, "{name} not centred");
            for r in &m.parts {
                let (v, _) = closed_surface_volume_centroid(&m, r.clone());
                let signed = crate::mesh::measure::signed_volume_of_part(&m, r.clone());
                assert!(v > 0.0 && signed > 0.0, "{name} part wound inside-out");
            }
        }
    }

    #[test]
    fn paper_objects_are_about_eleven_centimetres_tall() {
        for m in [teddy(), bottle()] {
            let h = m.aabb().extent().z;
            assert!((0.105..=0.115).contains(&h), "height {h}");
        }
        let t = bottle().triangles.len();
        assert!((4000..6000).contains(&t), "{t} triangles");
    }
}
