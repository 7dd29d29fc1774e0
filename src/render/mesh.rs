//! Triangle meshes for drawing: unit primitives (scaled per instance) and meshes loaded from a
//! URDF's STL / OBJ / DAE files.

use std::f32::consts::TAU;
use std::path::Path;

use rapier3d_meshloader::mesh_loader;

use super::RenderError;

/// One vertex as the shader reads it.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Vertex {
    /// Position in the mesh's own frame (m; unit size for the primitives).
    pub position: [f32; 3],
    /// Unit normal in the mesh's frame; the shader carries it to the world with the inverse
    /// transpose of the instance's placement.
    pub normal: [f32; 3],
}

/// An indexed triangle list in its own frame (m).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// The vertices, indexed by `indices`.
    pub vertices: Vec<Vertex>,
    /// Three indices into `vertices` per triangle, counter-clockwise seen from the outside.
    pub indices: Vec<u32>,
    /// Drawn without back-face culling: set for meshes from files, whose winding is unknown.
    pub two_sided: bool,
}

impl Mesh {
    /// Triangles in the list (`indices.len() / 3`).
    pub fn triangles(&self) -> usize {
        self.indices.len() / 3
    }

    fn push_quad(&mut self, corners: [[f32; 3]; 4], normal: [f32; 3]) {
        let base = self.vertices.len() as u32;
        for position in corners {
            self.vertices.push(Vertex { position, normal });
        }
        self.indices
            .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
    }

    /// A unit square in the xy plane, centred on the origin, facing +z.
    pub fn unit_quad() -> Self {
        let mut m = Mesh::default();
        m.push_quad(
            [
                [-0.5, -0.5, 0.0],
                [0.5, -0.5, 0.0],
                [0.5, 0.5, 0.0],
                [-0.5, 0.5, 0.0],
            ],
            [0.0, 0.0, 1.0],
        );
        m
    }

    /// A cube of edge 1 centred on the origin, flat-shaded.
    pub fn unit_box() -> Self {
        let mut m = Mesh::default();
        for axis in 0..3 {
            for sign in [-1.0f32, 1.0] {
                let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
                let mut normal = [0.0; 3];
                normal[axis] = sign;
                let corner = |a: f32, b: f32| {
                    let mut p = [0.0; 3];
                    p[axis] = 0.5 * sign;
                    p[u] = a;
                    p[v] = b;
                    p
                };
                // Counter-clockwise seen from outside.
                let (a, b) = if sign > 0.0 { (0.5, -0.5) } else { (-0.5, 0.5) };
                m.push_quad(
                    [
                        corner(-0.5, -0.5),
                        corner(a, b),
                        corner(0.5, 0.5),
                        corner(b, a),
                    ],
                    normal,
                );
            }
        }
        m
    }

    /// A cylinder of radius 1 and length 1 along z, centred on the origin, with caps. Smooth
    /// sides: its normals only stay right under scales that are equal in x and y, which is how
    /// URDF cylinders scale.
    pub fn unit_cylinder(segments: usize) -> Self {
        let segments = segments.max(3);
        let mut m = Mesh::default();
        let ring = |i: usize| {
            let a = TAU * i as f32 / segments as f32;
            (a.cos(), a.sin())
        };
        for i in 0..segments {
            let (c0, s0) = ring(i);
            let (c1, s1) = ring(i + 1);
            let base = m.vertices.len() as u32;
            for (c, s, z) in [(c0, s0, -0.5), (c1, s1, -0.5), (c1, s1, 0.5), (c0, s0, 0.5)] {
                m.vertices.push(Vertex {
                    position: [c, s, z],
                    normal: [c, s, 0.0],
                });
            }
            m.indices
                .extend_from_slice(&[base, base + 1, base + 2, base, base + 2, base + 3]);
        }
        for (z, nz) in [(0.5f32, 1.0f32), (-0.5, -1.0)] {
            let centre = m.vertices.len() as u32;
            m.vertices.push(Vertex {
                position: [0.0, 0.0, z],
                normal: [0.0, 0.0, nz],
            });
            for i in 0..=segments {
                let (c, s) = ring(i);
                m.vertices.push(Vertex {
                    position: [c, s, z],
                    normal: [0.0, 0.0, nz],
                });
            }
            for i in 0..segments as u32 {
                let (a, b) = (centre + 1 + i, centre + 2 + i);
                if nz > 0.0 {
                    m.indices.extend_from_slice(&[centre, a, b]);
                } else {
                    m.indices.extend_from_slice(&[centre, b, a]);
                }
            }
        }
        m
    }

    /// A UV sphere of radius 1.
    pub fn unit_sphere(rings: usize, segments: usize) -> Self {
        let (rings, segments) = (rings.max(2), segments.max(3));
        let mut m = Mesh::default();
        for r in 0..=rings {
            let polar = std::f32::consts::PI * r as f32 / rings as f32;
            for s in 0..=segments {
                let a = TAU * s as f32 / segments as f32;
                let p = [polar.sin() * a.cos(), polar.sin() * a.sin(), polar.cos()];
                m.vertices.push(Vertex {
                    position: p,
                    normal: p,
                });
            }
        }
        let row = segments as u32 + 1;
        for r in 0..rings as u32 {
            for s in 0..segments as u32 {
                let (a, b) = (r * row + s, (r + 1) * row + s);
                // The rows at the poles collapse to a point: one triangle per quad there.
                if r + 1 < rings as u32 {
                    m.indices.extend_from_slice(&[a, b, b + 1]);
                }
                if r > 0 {
                    m.indices.extend_from_slice(&[a, b + 1, a + 1]);
                }
            }
        }
        m
    }

    /// A triangle list with flat normals (one vertex per corner), so meshes of any quality
    /// shade without smoothing artefacts.
    pub fn flat(positions: &[[f32; 3]], faces: &[[u32; 3]]) -> Self {
        let mut m = Mesh::default();
        for face in faces {
            let Some(p) = face
                .iter()
                .map(|&i| positions.get(i as usize).copied())
                .collect::<Option<Vec<_>>>()
            else {
                continue;
            };
            let e1 = sub(p[1], p[0]);
            let e2 = sub(p[2], p[0]);
            let n = cross(e1, e2);
            let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
            if !(len > 0.0 && len.is_finite()) {
                continue;
            }
            let normal = [n[0] / len, n[1] / len, n[2] / len];
            let base = m.vertices.len() as u32;
            for position in p {
                m.vertices.push(Vertex { position, normal });
            }
            m.indices.extend_from_slice(&[base, base + 1, base + 2]);
        }
        m
    }
}

fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// A mesh file's geometry, merged over its parts, with the first diffuse colour it declares.
pub struct LoadedMesh {
    /// All of the file's parts as one triangle list, flat-shaded and two-sided.
    pub mesh: Mesh,
    /// The first diffuse colour among the file's materials (RGBA 0 … 1, taken as sRGB); `None`
    /// if it declares none.
    pub color: Option<[f32; 4]>,
}

/// Most triangles a mesh file is drawn with: above it, the renderer draws a simplified copy.
///
/// llvmpipe's cost is per triangle: a Panda-class arm of 71 k mesh triangles rendered 19.7
/// frames/s at 640×480 with shadows and PNG writes, the same arm of 3 k primitive triangles
/// 65. Simplified to this budget per file (meshoptimizer's edge collapse, within 1 % of the
/// mesh's size) it draws at primitive speed and looks the same from the camera's distance.
/// Physics and `/scene` keep the full mesh.
pub const MAX_MESH_TRIANGLES: usize = 200;

/// Largest deviation the simplification may introduce, as a fraction of the mesh's extent.
const SIMPLIFY_ERROR: f32 = 0.01;

/// Loads an STL, OBJ or DAE file (the URDF loader has already resolved and checked the path),
/// simplified to at most [`MAX_MESH_TRIANGLES`] where the error bound allows.
pub fn load(path: &Path) -> Result<LoadedMesh, RenderError> {
    let scene = mesh_loader::Loader::default()
        .load(path)
        .map_err(|source| RenderError::MeshRead {
            path: path.to_path_buf(),
            source,
        })?;
    let (mut positions, mut faces) = (Vec::new(), Vec::new());
    for part in &scene.meshes {
        let base = positions.len() as u32;
        positions.extend_from_slice(&part.vertices);
        faces.extend(part.faces.iter().map(|f| f.map(|i| i + base)));
    }
    let faces = simplified(&positions, &faces, MAX_MESH_TRIANGLES);
    let mut out = Mesh::flat(&positions, &faces);
    if out.indices.is_empty() {
        return Err(RenderError::MeshEmpty {
            path: path.to_path_buf(),
        });
    }
    out.two_sided = true;
    let color = scene.materials.iter().find_map(|m| m.color.diffuse);
    Ok(LoadedMesh { mesh: out, color })
}

/// `faces` over `positions`, reduced towards `budget` triangles by edge collapse when there are
/// more, within `SIMPLIFY_ERROR` (1 %) of the mesh's extent; the faces unchanged when they fit, or
/// when the simplification cannot run (indices out of range).
pub fn simplified(positions: &[[f32; 3]], faces: &[[u32; 3]], budget: usize) -> Vec<[u32; 3]> {
    let n = positions.len();
    if faces.len() <= budget || faces.iter().flatten().any(|&i| i as usize >= n) {
        return faces.to_vec();
    }
    // STL repeats a vertex for every face that uses it: weld them first, or no edge is shared
    // and nothing can collapse.
    let indices: Vec<u32> = faces.iter().flatten().copied().collect();
    let (unique, remap) = meshopt::generate_vertex_remap(positions, Some(&indices));
    let welded: Vec<[f32; 3]> = meshopt::remap_vertex_buffer(positions, unique, &remap);
    let indices = meshopt::remap_index_buffer(Some(&indices), indices.len(), &remap);
    let bytes: &[u8] = bytemuck::cast_slice(&welded);
    let Ok(adapter) = meshopt::VertexDataAdapter::new(bytes, 12, 0) else {
        return faces.to_vec();
    };
    let kept = meshopt::simplify(
        &indices,
        &adapter,
        budget * 3,
        SIMPLIFY_ERROR,
        meshopt::SimplifyOptions::empty(),
        None,
    );
    // Faces index the original positions: map each welded vertex back to one of them.
    let mut original = vec![0u32; unique];
    for (i, &w) in remap.iter().enumerate() {
        if let Some(slot) = original.get_mut(w as usize) {
            *slot = i as u32;
        }
    }
    kept.chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]].map(|w| original[w as usize]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A mesh's vertex positions and faces, one vertex per face corner as an STL loads.
    fn soup(m: &Mesh) -> (Vec<[f32; 3]>, Vec<[u32; 3]>) {
        let positions = m.vertices.iter().map(|v| v.position).collect();
        let faces = m.indices.chunks(3).map(|t| [t[0], t[1], t[2]]).collect();
        (positions, faces)
    }

    fn extent(positions: &[[f32; 3]], faces: &[[u32; 3]]) -> [f32; 3] {
        let mut lo = [f32::MAX; 3];
        let mut hi = [f32::MIN; 3];
        for &i in faces.iter().flatten() {
            let p = positions[i as usize];
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        [hi[0] - lo[0], hi[1] - lo[1], hi[2] - lo[2]]
    }

    #[test]
    fn a_dense_mesh_is_drawn_simplified_and_keeps_its_shape() {
        let (positions, faces) = soup(&Mesh::unit_sphere(64, 128));
        assert!(faces.len() > 10_000);
        let kept = simplified(&positions, &faces, 200);
        assert!(
            kept.len() <= faces.len() / 10,
            "{} of {} triangles kept",
            kept.len(),
            faces.len()
        );
        assert!(kept.len() >= 50, "simplified to nothing: {}", kept.len());
        let (a, b) = (extent(&positions, &faces), extent(&positions, &kept));
        for k in 0..3 {
            assert!(
                (a[k] - b[k]).abs() <= 0.02 * a[k],
                "extent {a:?} became {b:?}"
            );
        }
        // Faces still index the given positions, and a mesh within the budget is left alone.
        assert!(
            kept.iter()
                .flatten()
                .all(|&i| (i as usize) < positions.len())
        );
        assert_eq!(
            simplified(&positions, &faces[..150], 200),
            faces[..150].to_vec()
        );
    }

    /// Every triangle winds counter-clockwise seen from outside: its geometric normal points
    /// the way of its vertex normals.
    fn outward(m: &Mesh) -> bool {
        m.indices.chunks(3).all(|t| {
            let p: Vec<[f32; 3]> = t.iter().map(|&i| m.vertices[i as usize].position).collect();
            let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
            let vn = m.vertices[t[0] as usize].normal;
            n[0] * vn[0] + n[1] * vn[1] + n[2] * vn[2] > 0.0
        })
    }

    #[test]
    fn primitives_wind_outward_and_fit_the_unit_size() {
        for m in [
            Mesh::unit_box(),
            Mesh::unit_cylinder(24),
            Mesh::unit_sphere(12, 24),
            Mesh::unit_quad(),
        ] {
            assert!(outward(&m));
            for v in &m.vertices {
                assert!(v.position.iter().all(|c| c.abs() <= 1.0 + 1e-6));
            }
        }
        assert_eq!(Mesh::unit_box().triangles(), 12);
    }

    #[test]
    fn flat_mesh_skips_degenerate_and_out_of_range_faces() {
        let p = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        let m = Mesh::flat(&p, &[[0, 1, 2], [0, 0, 1], [0, 1, 7]]);
        assert_eq!(m.triangles(), 1);
        assert_eq!(m.vertices[0].normal, [0.0, 0.0, 1.0]);
    }

    #[test]
    fn loads_stl_and_obj_fixtures_and_reports_a_broken_file() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures");
        let cube = load(&dir.join("pkg/meshkit/meshes/cube.stl")).unwrap();
        assert_eq!(cube.mesh.triangles(), 12);
        let tetra = load(&dir.join("urdf/tetra.obj")).unwrap();
        assert_eq!(tetra.mesh.triangles(), 4);
        let err = load(&dir.join("urdf/garbage.stl")).err().unwrap();
        assert!(
            matches!(
                err,
                RenderError::MeshRead { .. } | RenderError::MeshEmpty { .. }
            ),
            "{err}"
        );
    }
}
