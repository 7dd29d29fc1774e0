//! What the GPU draws per frame: one [`Instance`] per placed mesh (the scene's parts, then the
//! overlays), grouped by mesh, in a buffer that grows as needed; and the meshes themselves,
//! uploaded once into one vertex and one index buffer.

use std::ops::Range;

use nalgebra::{Matrix3, Matrix4, Vector3};
use wgpu::util::DeviceExt;

use super::mesh::Mesh;
use super::scene_model::{Anchor, BOX, FrameState, Material, SPHERE, SceneModel};
use crate::robot::Pose;

/// One placed mesh, as the shader's per-instance vertex attributes read it.
#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct Instance {
    pub world_from_mesh: [[f32; 4]; 4],
    pub normal_from_mesh: [[f32; 4]; 3],
    pub color: [f32; 4],
    /// `[material, 0, 0, 0]`.
    pub params: [f32; 4],
}

/// The draws of one mesh: its instances in the instance buffer, per material (indexed by
/// `material as usize`; each material has its own pipeline). The lit ones cast shadows.
pub(super) struct Draw {
    pub mesh: usize,
    pub by_material: [Range<u32>; 3],
}

/// A matrix as four `f32` columns (WGSL's `mat4x4<f32>` layout).
pub(super) fn cols(m: &Matrix4<f64>) -> [[f32; 4]; 4] {
    std::array::from_fn(|c| std::array::from_fn(|r| m[(r, c)] as f32))
}

fn instance(world_from_mesh: &Matrix4<f64>, color: [f32; 4], material: Material) -> Instance {
    let linear: Matrix3<f64> = world_from_mesh.fixed_view::<3, 3>(0, 0).into_owned();
    let normal = linear
        .try_inverse()
        .map(|m| m.transpose())
        .unwrap_or_else(Matrix3::identity);
    Instance {
        world_from_mesh: cols(world_from_mesh),
        normal_from_mesh: std::array::from_fn(|c| {
            [
                normal[(0, c)] as f32,
                normal[(1, c)] as f32,
                normal[(2, c)] as f32,
                0.0,
            ]
        }),
        color,
        params: [material as u32 as f32, 0.0, 0.0, 0.0],
    }
}

/// The instances of one frame, grouped by mesh and within a mesh by material (lit, floor,
/// unlit): the scene's parts, then overlays.
pub(super) fn instances_of(model: &SceneModel, state: &FrameState) -> Vec<Vec<Instance>> {
    let mut by_mesh: Vec<Vec<Instance>> = vec![Vec::new(); model.meshes.len()];
    for part in &model.parts {
        let world_from_anchor = match part.anchor {
            Anchor::World => Some(Matrix4::identity()),
            Anchor::Link(i) => state
                .world_from_link
                .get(i)
                .copied()
                .flatten()
                .map(|p| p.to_homogeneous()),
            Anchor::Ball => state.world_from_ball.map(|p| p.to_homogeneous()),
            Anchor::OtherBall(i) => state
                .world_from_other_balls
                .get(i)
                .copied()
                .flatten()
                .map(|p| p.to_homogeneous()),
        };
        if let Some(m) = world_from_anchor {
            by_mesh[part.mesh].push(instance(
                &(m * part.anchor_from_mesh),
                part.color,
                part.material,
            ));
        }
    }
    let o = &state.overlays;
    for (pose, length) in [(o.world_from_target, 0.09), (o.world_from_hand, 0.06)] {
        if let Some(pose) = pose {
            axes(&mut by_mesh[BOX], &pose, length);
        }
    }
    let r = (0.12 * model.ball_radius).max(0.002);
    for p in &o.ball_trail {
        let m = Matrix4::new_translation(&Vector3::from(*p)) * Matrix4::new_scaling(r);
        by_mesh[SPHERE].push(instance(&m, [0.9, 0.75, 0.05, 1.0], Material::Unlit));
    }
    for list in &mut by_mesh {
        // Stable: parts keep their order within a material.
        list.sort_by_key(|i| i.params[0] as u32);
    }
    by_mesh
}

/// A frame drawn as three unlit bars along its x (red), y (green) and z (blue) axes.
fn axes(out: &mut Vec<Instance>, world_from_frame: &Pose, length: f64) {
    let thick = length * 0.08;
    let colors = [
        [0.9, 0.1, 0.1, 1.0],
        [0.1, 0.8, 0.1, 1.0],
        [0.1, 0.25, 0.95, 1.0],
    ];
    for (axis, color) in colors.into_iter().enumerate() {
        let mut centre = Vector3::zeros();
        centre[axis] = 0.5 * length;
        let mut size = Vector3::repeat(thick);
        size[axis] = length;
        let m = world_from_frame.to_homogeneous()
            * Matrix4::new_translation(&centre)
            * Matrix4::new_nonuniform_scaling(&size);
        out.push(instance(&m, color, Material::Unlit));
    }
}

/// The per-frame instance buffer, grown (to the next power of two) when a frame needs more.
pub(super) struct InstanceBuffer {
    pub buffer: wgpu::Buffer,
    capacity: usize,
}

impl InstanceBuffer {
    /// A buffer for `capacity` instances.
    pub fn new(device: &wgpu::Device, capacity: usize) -> Self {
        Self {
            buffer: instance_buffer(device, capacity),
            capacity,
        }
    }

    /// Uploads one frame's instances (grouped by mesh, as [`instances_of`] gives them) and
    /// returns the draws that cover them.
    pub fn write(
        &mut self,
        device: &wgpu::Device,
        queue: &wgpu::Queue,
        by_mesh: &[Vec<Instance>],
    ) -> Vec<Draw> {
        let total: usize = by_mesh.iter().map(Vec::len).sum();
        if total > self.capacity {
            self.capacity = total.next_power_of_two();
            self.buffer = instance_buffer(device, self.capacity);
        }
        let flat: Vec<Instance> = by_mesh.iter().flatten().copied().collect();
        queue.write_buffer(&self.buffer, 0, bytemuck::cast_slice(&flat));
        draws(by_mesh)
    }
}

/// One [`Draw`] per mesh with instances, in the order they were flattened into the buffer
/// (each mesh's list sorted by material, as [`instances_of`] gives it).
fn draws(by_mesh: &[Vec<Instance>]) -> Vec<Draw> {
    let mut draws = Vec::new();
    let mut first = 0u32;
    for (mesh, list) in by_mesh.iter().enumerate() {
        if list.is_empty() {
            continue;
        }
        let by_material = Material::ALL.map(|m| {
            let before = list
                .iter()
                .filter(|i| (i.params[0] as u32) < m as u32)
                .count();
            let of = list
                .iter()
                .filter(|i| i.params[0] as u32 == m as u32)
                .count();
            first + before as u32..first + (before + of) as u32
        });
        draws.push(Draw { mesh, by_material });
        first += list.len() as u32;
    }
    draws
}

fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("instances"),
        size: (capacity * std::mem::size_of::<Instance>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// Every mesh of the scene in one vertex and one index buffer.
pub(super) struct MeshBuffers {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    /// Per mesh: first index, index count, base vertex.
    pub ranges: Vec<(u32, u32, i32)>,
}

impl MeshBuffers {
    /// Uploads `meshes`, in order (a mesh's index in the slice is its index in `ranges`).
    pub fn upload(device: &wgpu::Device, meshes: &[Mesh]) -> Self {
        let mut vertices = Vec::new();
        let mut indices = Vec::new();
        let mut ranges = Vec::new();
        for m in meshes {
            ranges.push((
                indices.len() as u32,
                m.indices.len() as u32,
                vertices.len() as i32,
            ));
            vertices.extend_from_slice(&m.vertices);
            indices.extend_from_slice(&m.indices);
        }
        let v = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("vertices"),
            contents: bytemuck::cast_slice(&vertices),
            usage: wgpu::BufferUsages::VERTEX,
        });
        let i = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("indices"),
            contents: bytemuck::cast_slice(&indices),
            usage: wgpu::BufferUsages::INDEX,
        });
        Self {
            vertices: v,
            indices: i,
            ranges,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn lit(material: Material) -> Instance {
        instance(&Matrix4::identity(), [1.0; 4], material)
    }

    #[test]
    fn draws_cover_the_flattened_instances_per_material() {
        let by_mesh = vec![
            vec![lit(Material::Lit), lit(Material::Lit), lit(Material::Unlit)],
            vec![],
            vec![lit(Material::Floor), lit(Material::Unlit)],
        ];
        let d = draws(&by_mesh);
        assert_eq!(d.len(), 2);
        assert_eq!(
            (d[0].mesh, d[0].by_material.clone()),
            (0, [0..2, 2..2, 2..3])
        );
        assert_eq!(
            (d[1].mesh, d[1].by_material.clone()),
            (2, [3..3, 3..4, 4..5])
        );
    }

    #[test]
    fn normals_use_the_inverse_transpose() {
        let m = Matrix4::new_nonuniform_scaling(&Vector3::new(2.0, 1.0, 1.0));
        let i = instance(&m, [1.0; 4], Material::Lit);
        assert_eq!(i.world_from_mesh[0][0], 2.0);
        assert_eq!(i.normal_from_mesh[0][0], 0.5);
    }
}
