//! Unit meshes the renderer instances: every shape of the scene is one of these, scaled, placed
//! and coloured per instance.

use bytemuck::{Pod, Zeroable};
use std::f32::consts::{PI, TAU};

/// One vertex: position and unit normal, model frame.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct Vertex {
    /// Position [m].
    pub position: [f32; 3],
    /// Outward unit normal.
    pub normal: [f32; 3],
}

/// An indexed triangle list.
#[derive(Debug, Clone, Default)]
pub struct Mesh {
    /// The vertices.
    pub vertices: Vec<Vertex>,
    /// Counter-clockwise triangles, seen from outside.
    pub indices: Vec<u32>,
}

/// The unit shapes, in the order the renderer uploads them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MeshKind {
    /// The cube [−1, 1]³ (scale by half extents).
    Box,
    /// Radius 1, z ∈ [−½, ½].
    Cylinder,
    /// Radius 1.
    Sphere,
    /// Base of radius 1 at z = 0, apex at z = 1.
    Cone,
}

impl MeshKind {
    /// Every kind, in upload order.
    pub const ALL: [MeshKind; 4] = [
        MeshKind::Box,
        MeshKind::Cylinder,
        MeshKind::Sphere,
        MeshKind::Cone,
    ];

    /// Its mesh.
    pub fn mesh(self) -> Mesh {
        match self {
            MeshKind::Box => unit_box(),
            MeshKind::Cylinder => cylinder(32),
            MeshKind::Sphere => sphere(16, 24),
            MeshKind::Cone => cone(32),
        }
    }
}

impl Mesh {
    fn push(&mut self, position: [f32; 3], normal: [f32; 3]) -> u32 {
        self.vertices.push(Vertex { position, normal });
        (self.vertices.len() - 1) as u32
    }

    fn quad(&mut self, a: u32, b: u32, c: u32, d: u32) {
        self.indices.extend_from_slice(&[a, b, c, a, c, d]);
    }
}

/// The cube [−1, 1]³, the terrain's box geometry.
fn unit_box() -> Mesh {
    from_geometry(&crate::sim::TerrainMesh::cuboid_of([-1.0; 3], [1.0; 3]))
}

/// A geometry-only mesh as the renderer's vertices.
fn from_geometry(g: &crate::sim::TerrainMesh) -> Mesh {
    Mesh {
        vertices: g
            .positions
            .iter()
            .zip(&g.normals)
            .map(|(&position, &normal)| Vertex { position, normal })
            .collect(),
        indices: g.triangles.iter().flatten().copied().collect(),
    }
}

fn ring(k: usize, n: usize) -> (f32, f32) {
    let a = TAU * k as f32 / n as f32;
    (a.cos(), a.sin())
}

fn cylinder(n: usize) -> Mesh {
    let mut m = Mesh::default();
    for k in 0..n {
        let (c0, s0) = ring(k, n);
        let (c1, s1) = ring(k + 1, n);
        let a = m.push([c0, s0, -0.5], [c0, s0, 0.0]);
        let b = m.push([c1, s1, -0.5], [c1, s1, 0.0]);
        let c = m.push([c1, s1, 0.5], [c1, s1, 0.0]);
        let d = m.push([c0, s0, 0.5], [c0, s0, 0.0]);
        m.quad(a, b, c, d);
        for (z, nz) in [(0.5f32, 1.0f32), (-0.5, -1.0)] {
            let o = m.push([0.0, 0.0, z], [0.0, 0.0, nz]);
            let p = m.push([c0, s0, z], [0.0, 0.0, nz]);
            let q = m.push([c1, s1, z], [0.0, 0.0, nz]);
            if nz > 0.0 {
                m.indices.extend_from_slice(&[o, p, q]);
            } else {
                m.indices.extend_from_slice(&[o, q, p]);
            }
        }
    }
    m
}

fn sphere(stacks: usize, slices: usize) -> Mesh {
    let mut m = Mesh::default();
    for i in 0..=stacks {
        let theta = PI * i as f32 / stacks as f32;
        for j in 0..=slices {
            let phi = TAU * j as f32 / slices as f32;
            let p = [
                theta.sin() * phi.cos(),
                theta.sin() * phi.sin(),
                theta.cos(),
            ];
            m.push(p, p);
        }
    }
    let row = (slices + 1) as u32;
    for i in 0..stacks as u32 {
        for j in 0..slices as u32 {
            let a = i * row + j;
            m.quad(a, a + row, a + row + 1, a + 1);
        }
    }
    m
}

fn cone(n: usize) -> Mesh {
    let mut m = Mesh::default();
    let slope = 1.0 / 2.0f32.sqrt();
    for k in 0..n {
        let (c0, s0) = ring(k, n);
        let (c1, s1) = ring(k + 1, n);
        let (cm, sm) = ring(2 * k + 1, 2 * n);
        let a = m.push([c0, s0, 0.0], [c0 * slope, s0 * slope, slope]);
        let b = m.push([c1, s1, 0.0], [c1 * slope, s1 * slope, slope]);
        let apex = m.push([0.0, 0.0, 1.0], [cm * slope, sm * slope, slope]);
        m.indices.extend_from_slice(&[a, b, apex]);
        let o = m.push([0.0, 0.0, 0.0], [0.0, 0.0, -1.0]);
        let p = m.push([c0, s0, 0.0], [0.0, 0.0, -1.0]);
        let q = m.push([c1, s1, 0.0], [0.0, 0.0, -1.0]);
        m.indices.extend_from_slice(&[o, q, p]);
    }
    m
}

/// The terrain as one lit mesh ([`crate::sim::Terrain::mesh`]), every sample of its
/// heightfield, its boxes within `margin` of the region it shows.
pub(crate) fn terrain_mesh(t: &crate::sim::Terrain, margin: f64) -> Mesh {
    from_geometry(&t.mesh(margin, 1))
}
