//! The terrain as triangles, for whoever draws it (the viewer, the recording): its heightfield,
//! and the tops and sides of its foothold boxes near the course. Geometry only.

use super::Terrain;

/// A lit triangle mesh, world frame.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TerrainMesh {
    /// Vertex positions [m].
    pub positions: Vec<[f32; 3]>,
    /// Unit normals, one per vertex.
    pub normals: Vec<[f32; 3]>,
    /// Counter-clockwise triangles seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl TerrainMesh {
    fn push(&mut self, p: [f64; 3], n: [f64; 3]) -> u32 {
        self.positions.push(p.map(|v| v as f32));
        self.normals.push(n.map(|v| v as f32));
        (self.positions.len() - 1) as u32
    }

    fn quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        self.triangles.extend([[a, b, c], [a, c, d]]);
    }

    /// The box [lo, hi] alone, its six faces lit from outside.
    pub fn cuboid_of(lo: [f64; 3], hi: [f64; 3]) -> Self {
        let mut m = Self::default();
        m.cuboid(lo, hi);
        m
    }

    /// Adds the box [lo, hi], its six faces.
    fn cuboid(&mut self, lo: [f64; 3], hi: [f64; 3]) {
        for axis in 0..3 {
            for (side, sign) in [(lo, -1.0), (hi, 1.0)] {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut n = [0.0; 3];
                n[axis] = sign;
                let corner = |a: f64, b: f64| {
                    let mut p = [0.0; 3];
                    p[axis] = side[axis];
                    p[u] = a;
                    p[v] = b;
                    p
                };
                let i = [
                    self.push(corner(lo[u], lo[v]), n),
                    self.push(corner(hi[u], lo[v]), n),
                    self.push(corner(hi[u], hi[v]), n),
                    self.push(corner(lo[u], hi[v]), n),
                ];
                if sign > 0.0 {
                    self.quad(i[0], i[1], i[2], i[3]);
                } else {
                    self.quad(i[0], i[3], i[2], i[1]);
                }
            }
        }
    }
}

impl Terrain {
    /// The terrain as one mesh: the heightfield at every `stride`-th sample, and the foothold
    /// boxes (stair steps, stones) within `margin` of the region it shows [m]. Boxes that are
    /// not footholds (the flat ground around a patch, a pit's floor) are left out: a ground
    /// grid stands for them.
    pub fn mesh(&self, margin: f64, stride: usize) -> TerrainMesh {
        let mut m = TerrainMesh::default();
        if let Some(f) = &self.field {
            let stride = stride.max(1);
            let last = f.samples - 1;
            let rows: Vec<usize> = (0..=last).step_by(stride).collect();
            let h = |i: usize, j: usize| f.heights[i.min(last) * f.samples + j.min(last)];
            let half = f.half_side();
            let cell = f.cell;
            for &i in &rows {
                for &j in &rows {
                    // Central differences inside, one-sided at the border.
                    let (j0, j1) = (j.saturating_sub(stride), (j + stride).min(last));
                    let (i0, i1) = (i.saturating_sub(stride), (i + stride).min(last));
                    let dx = (h(i, j1) - h(i, j0)) / ((j1 - j0).max(1) as f64 * cell);
                    let dy = (h(i1, j) - h(i0, j)) / ((i1 - i0).max(1) as f64 * cell);
                    let norm = (dx * dx + dy * dy + 1.0).sqrt();
                    m.push(
                        [-half + j as f64 * cell, -half + i as f64 * cell, h(i, j)],
                        [-dx / norm, -dy / norm, 1.0 / norm],
                    );
                }
            }
            let s = rows.len() as u32;
            for i in 0..s - 1 {
                for j in 0..s - 1 {
                    let a = i * s + j;
                    m.quad(a, a + 1, a + s + 1, a + s);
                }
            }
        }
        let [sx, sy] = self.shown;
        for b in self.blocks.iter().filter(|b| b.foothold) {
            let (c, h) = (b.centre, b.half);
            let lo = [
                (c[0] - h[0]).max(sx[0] - margin),
                (c[1] - h[1]).max(sy[0] - margin),
                c[2] - h[2],
            ];
            let hi = [
                (c[0] + h[0]).min(sx[1] + margin),
                (c[1] + h[1]).min(sy[1] + margin),
                c[2] + h[2],
            ];
            if lo[0] < hi[0] && lo[1] < hi[1] {
                m.cuboid(lo, hi);
            }
        }
        m
    }
}
