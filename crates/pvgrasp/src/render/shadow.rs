//! A shadow map of the object under a directional light.

use super::raster::rasterize_triangle;
use crate::mesh::Mesh;
use crate::Vec3;

/// For a directional light along unit `toward_light`, the height along the light of the
/// object's surface nearest the light, over a grid in the plane normal to the light.
pub struct ShadowMap {
    toward_light: Vec3,
    u_axis: Vec3,
    v_axis: Vec3,
    origin: [f64; 2],
    texel: f64,
    size: usize,
    height: Vec<f32>,
}

/// Softening radius of shadow edges (m): a light of finite size gives a penumbra.
const PENUMBRA: f64 = 0.0008;
/// Depth bias against self-shadowing from sampling (m).
const BIAS: f64 = 0.0008;

impl ShadowMap {
    /// The shadow map of `mesh` lit from unit direction `toward_light`, `size` texels square.
    pub fn new(mesh: &Mesh, toward_light: Vec3, size: usize) -> Self {
        let l = toward_light.normalize();
        let u_axis = l
            .cross(&Vec3::z())
            .try_normalize(1e-9)
            .unwrap_or_else(Vec3::x);
        let v_axis = l.cross(&u_axis);
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for v in &mesh.vertices {
            let c = [v.dot(&u_axis), v.dot(&v_axis)];
            for k in 0..2 {
                lo[k] = lo[k].min(c[k]);
                hi[k] = hi[k].max(c[k]);
            }
        }
        let margin = 4.0 * PENUMBRA;
        let extent = (hi[0] - lo[0]).max(hi[1] - lo[1]) + 2.0 * margin;
        let texel = extent / size as f64;
        let origin = [lo[0] - margin, lo[1] - margin];
        let mut height = vec![f32::NEG_INFINITY; size * size];
        let grid = |p: &Vec3| {
            [
                (p.dot(&u_axis) - origin[0]) / texel,
                (p.dot(&v_axis) - origin[1]) / texel,
            ]
        };
        for t in 0..mesh.triangles.len() {
            let c = mesh.corners(t);
            let pts = [grid(&c[0]), grid(&c[1]), grid(&c[2])];
            let depth = [c[0].dot(&l), c[1].dot(&l), c[2].dot(&l)];
            rasterize_triangle(pts, depth, size, size, |i, j, d, _| {
                let h = &mut height[j * size + i];
                *h = h.max(d as f32);
            });
        }
        Self {
            toward_light: l,
            u_axis,
            v_axis,
            origin,
            texel,
            size,
            height,
        }
    }

    /// The fraction of the light that reaches world point `p` (m), in [0, 1]: 0 in full shadow.
    #[inline]
    pub fn visibility(&self, p: &Vec3) -> f32 {
        let d = p.dot(&self.toward_light) + BIAS;
        let cu = (p.dot(&self.u_axis) - self.origin[0]) / self.texel;
        let cv = (p.dot(&self.v_axis) - self.origin[1]) / self.texel;
        let r = PENUMBRA / self.texel;
        let edge = self.size as f64 + r;
        if cu < -r || cv < -r || cu >= edge || cv >= edge {
            return 1.0; // beyond the object's shadow map: nothing between the point and the light
        }
        let mut lit = 0u32;
        const TAPS: [(f64, f64); 5] =
            [(0.0, 0.0), (1.0, 0.0), (-1.0, 0.0), (0.0, 1.0), (0.0, -1.0)];
        for (du, dv) in TAPS {
            let (i, j) = (cu + du * r, cv + dv * r);
            let blocked = i >= 0.0
                && j >= 0.0
                && (i as usize) < self.size
                && (j as usize) < self.size
                && self.height[j as usize * self.size + i as usize] as f64 > d;
            lit += u32::from(!blocked);
        }
        lit as f32 / TAPS.len() as f32
    }
}
