//! The off-screen renderer: a shadow pass from the light, a multisampled main pass, and a ring
//! of staging buffers so that reading frame N back overlaps drawing frames N+1…
//!
//! Its parts live beside it: `pipelines` (shaders, layouts, pipelines), `targets` (the
//! textures drawn into), `instances` (what is drawn per frame, and the meshes) and `readback`
//! (the staging ring).

use nalgebra::{Matrix4, Point3, Vector3};

use super::RenderError;
use super::camera::Camera;
use super::gpu::Gpu;
use super::image::Image;
use super::instances::{self, Draw, InstanceBuffer, MeshBuffers};
use super::pipelines::{Globals, Layouts, ScenePipelines, SceneTarget};
use super::readback::Readback;
use super::scene_model::{FrameState, Material, SceneModel};
use super::targets::{self, Targets};

/// Image size and quality switches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    /// Image width (pixels).
    pub width: u32,
    /// Image height (pixels).
    pub height: u32,
    /// Samples per pixel (1 or 4); 4 when the adapter supports it.
    pub msaa: u32,
    /// A post pass of FXAA: anti-aliasing at a fraction of MSAA's cost on CPU rasterisers.
    pub fxaa: bool,
    /// A shadow pass from the light (a shadow map, 2×2-texel PCF).
    pub shadows: bool,
    /// Shadow-map edge (texels); `None`: from the image size, about a texel per pixel (512 at
    /// 640×480, 1024 at 1280×720).
    pub shadow_size: Option<u32>,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 1280,
            height: 720,
            msaa: 1,
            fxaa: true,
            shadows: true,
            shadow_size: None,
        }
    }
}

impl RenderSettings {
    /// Checks the size (1×1 … 8192×8192), the samples (1 or 4) and the shadow-map size.
    pub fn validate(&self) -> Result<(), RenderError> {
        if self.width == 0 || self.height == 0 || self.width > 8192 || self.height > 8192 {
            return Err(RenderError::ImageSize {
                width: self.width,
                height: self.height,
            });
        }
        if !matches!(self.msaa, 1 | 4) {
            return Err(RenderError::Msaa(self.msaa));
        }
        if let Some(size) = self.shadow_size.filter(|s| !(64..=8192).contains(s)) {
            return Err(RenderError::ShadowSize(size));
        }
        Ok(())
    }
}

/// The direction towards the scene's one directional light (world frame, not normalised):
/// above, in front and to the right of an arm facing +x.
pub const TOWARDS_LIGHT: [f64; 3] = [0.45, -0.35, 1.0];

/// `clip_from_world` of an orthographic light looking along `-towards_light` at a sphere of
/// `radius` around `centre` (wgpu depth 0..1).
fn light_clip_from_world(
    centre: Vector3<f64>,
    radius: f64,
    towards_light: Vector3<f64>,
) -> Matrix4<f64> {
    let eye = Point3::from(centre + towards_light * 2.0 * radius);
    let up = if towards_light.cross(&Vector3::z()).norm() < 1e-6 {
        Vector3::x()
    } else {
        Vector3::z()
    };
    let view = Matrix4::look_at_rh(&eye, &Point3::from(centre), &up);
    let (r, near, far) = (radius, 0.0, 4.0 * radius);
    let mut ortho = Matrix4::identity();
    ortho[(0, 0)] = 1.0 / r;
    ortho[(1, 1)] = 1.0 / r;
    ortho[(2, 2)] = -1.0 / (far - near);
    ortho[(2, 3)] = -near / (far - near);
    ortho * view
}

/// Renders [`FrameState`]s of one [`SceneModel`] to images.
pub struct Renderer {
    gpu: Gpu,
    settings: RenderSettings,
    model: SceneModel,
    pipelines: ScenePipelines,
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    meshes: MeshBuffers,
    instances: InstanceBuffer,
    targets: Targets,
    readback: Readback,
    light_from_world: Matrix4<f64>,
    towards_light: Vector3<f64>,
}

impl Renderer {
    /// A renderer of `model` on `gpu`. `settings` are checked against the adapter: the image
    /// must fit its texture limit; the shadow map is clamped to it; MSAA it cannot do is
    /// dropped with a warning (see [`Renderer::settings`] for what was kept).
    pub fn new(gpu: Gpu, model: SceneModel, settings: RenderSettings) -> Result<Self, RenderError> {
        let settings = targets::fit_settings(&gpu, settings)?;
        let device = &gpu.device;
        let layouts = Layouts::new(device);
        let targets = Targets::new(&gpu, &settings, &layouts.shadow);
        let target = SceneTarget {
            format: targets::scene_format(targets.encode_in_shader),
            msaa: settings.msaa,
            shadows: settings.shadows,
            encode: targets.encode_in_shader,
        };
        let pipelines = ScenePipelines::new(device, &layouts, &target);
        let (globals, globals_group) = layouts.globals_binding(device);
        let meshes = MeshBuffers::upload(device, &model.meshes);
        let instances = InstanceBuffer::new(device, 256);
        let readback = Readback::new(device, settings.width, settings.height);
        let towards_light = Vector3::from(TOWARDS_LIGHT).normalize();
        let w = &model.workspace;
        let light_from_world = light_clip_from_world(w.centre(), w.radius() * 1.15, towards_light);
        Ok(Self {
            gpu,
            settings,
            model,
            pipelines,
            globals,
            globals_group,
            meshes,
            instances,
            targets,
            readback,
            light_from_world,
            towards_light,
        })
    }

    /// The settings in use (after [`Renderer::new`] fitted them to the adapter).
    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

    /// The scene drawn.
    pub fn model(&self) -> &SceneModel {
        &self.model
    }

    /// "llvmpipe (…) on Gl (Cpu)": the adapter in use.
    pub fn adapter(&self) -> String {
        self.gpu.describe()
    }

    /// Triangles in the last frame's scene, overlays included.
    pub fn scene_triangles(&self) -> usize {
        self.model.triangles()
    }

    /// The background, encoded the way the scene's target expects.
    fn sky(&self) -> wgpu::Color {
        let encode = |v: f64| {
            if !self.targets.encode_in_shader {
                v
            } else if v <= 0.0031308 {
                12.92 * v
            } else {
                1.055 * v.powf(1.0 / 2.4) - 0.055
            }
        };
        wgpu::Color {
            r: encode(0.62),
            g: encode(0.7),
            b: encode(0.8),
            a: 1.0,
        }
    }

    /// The shader's uniforms for a frame seen by `camera`.
    fn globals(&self, camera: &Camera) -> Globals {
        let s = &self.settings;
        let l = self.towards_light;
        Globals {
            clip_from_world: instances::cols(&camera.clip_from_world(s.width, s.height)),
            light_clip_from_world: instances::cols(&self.light_from_world),
            eye: [
                camera.eye[0] as f32,
                camera.eye[1] as f32,
                camera.eye[2] as f32,
                1.0,
            ],
            light_dir: [l.x as f32, l.y as f32, l.z as f32, 0.0],
            light_color: [0.85, 0.83, 0.8, 0.32],
            misc: [0.25, 1.0 / targets::shadow_size(s) as f32, 0.0, 0.0],
        }
    }

    /// Draws a frame and queues its readback. Returns the oldest finished frame once
    /// `readback::RING` (3) frames are in flight (so images come out in submission order, a
    /// few frames late); [`Renderer::finish`] drains the rest.
    pub fn submit(
        &mut self,
        state: &FrameState,
        camera: &Camera,
    ) -> Result<Option<(f64, Image)>, RenderError> {
        camera.validate()?;
        let out = if self.readback.next_in_flight() {
            Some(self.readback.read_oldest(&self.gpu.device)?)
        } else {
            None
        };
        let by_mesh = instances::instances_of(&self.model, state);
        let (device, queue) = (&self.gpu.device, &self.gpu.queue);
        let draws = self.instances.write(device, queue, &by_mesh);
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&self.globals(camera)));
        let mut encoder = device.create_command_encoder(&Default::default());
        if self.settings.shadows {
            self.shadow_pass(&mut encoder, &draws);
        }
        self.main_pass(&mut encoder, &draws);
        self.post_pass(&mut encoder);
        self.readback
            .copy(&mut encoder, self.targets.readback_source());
        self.gpu.queue.submit([encoder.finish()]);
        self.readback.queue(state.t);
        let _ = self.gpu.device.poll(wgpu::PollType::Poll);
        Ok(out)
    }

    /// Depth from the light into the shadow map, shadow casters only.
    fn shadow_pass(&self, encoder: &mut wgpu::CommandEncoder, draws: &[Draw]) {
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.targets.shadow_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Store,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.globals_group, &[]);
        self.draw(&mut pass, draws, true);
    }

    /// The lit scene over the sky, resolved from its multisampled target when there is one.
    fn main_pass(&self, encoder: &mut wgpu::CommandEncoder, draws: &[Draw]) {
        let t = &self.targets;
        let (view, resolve) = match &t.color_msaa {
            Some(msaa) => (msaa, Some(&t.color_view)),
            None => (&t.color_view, None),
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("main"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view,
                depth_slice: None,
                resolve_target: resolve,
                ops: wgpu::Operations {
                    load: wgpu::LoadOp::Clear(self.sky()),
                    store: if resolve.is_some() {
                        wgpu::StoreOp::Discard
                    } else {
                        wgpu::StoreOp::Store
                    },
                },
            })],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &t.depth_view,
                depth_ops: Some(wgpu::Operations {
                    load: wgpu::LoadOp::Clear(1.0),
                    store: wgpu::StoreOp::Discard,
                }),
                stencil_ops: None,
            }),
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_bind_group(0, &self.globals_group, &[]);
        pass.set_bind_group(1, &t.shadow_group, &[]);
        self.draw(&mut pass, draws, false);
    }

    /// FXAA from the scene's colour into the post target (with FXAA only).
    fn post_pass(&self, encoder: &mut wgpu::CommandEncoder) {
        let Some(post) = &self.targets.post else {
            return;
        };
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("fxaa"),
            color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                view: &post.output_view,
                depth_slice: None,
                resolve_target: None,
                ops: wgpu::Operations {
                    // The full-screen triangle covers every pixel: no clear needed.
                    load: wgpu::LoadOp::Load,
                    store: wgpu::StoreOp::Store,
                },
            })],
            depth_stencil_attachment: None,
            timestamp_writes: None,
            occlusion_query_set: None,
            multiview_mask: None,
        });
        pass.set_pipeline(&post.pipeline);
        pass.set_bind_group(0, &post.group, &[]);
        pass.draw(0..3, 0..1);
    }

    /// Each mesh's instances, a draw per material with its own pipeline; the shadow pass draws
    /// only the lit ones (the floor only receives, overlays neither cast nor receive).
    fn draw(&self, pass: &mut wgpu::RenderPass<'_>, draws: &[Draw], shadow: bool) {
        let m = &self.meshes;
        pass.set_vertex_buffer(0, m.vertices.slice(..));
        pass.set_vertex_buffer(1, self.instances.buffer.slice(..));
        pass.set_index_buffer(m.indices.slice(..), wgpu::IndexFormat::Uint32);
        for d in draws {
            let (first, count, base) = m.ranges[d.mesh];
            let sides = self.model.meshes[d.mesh].two_sided as usize;
            for material in Material::ALL {
                let range = d.by_material[material as usize].clone();
                if range.is_empty() || (shadow && material != Material::Lit) {
                    continue;
                }
                pass.set_pipeline(if shadow {
                    &self.pipelines.shadow[sides]
                } else {
                    &self.pipelines.main[material as usize][sides]
                });
                pass.draw_indexed(first..first + count, base, range);
            }
        }
    }

    /// Waits for every frame in flight, oldest first.
    pub fn finish(&mut self) -> Result<Vec<(f64, Image)>, RenderError> {
        self.readback.finish(&self.gpu.device)
    }

    /// One frame, synchronously (drains frames in flight first).
    pub fn render(&mut self, state: &FrameState, camera: &Camera) -> Result<Image, RenderError> {
        self.finish()?;
        self.submit(state, camera)?;
        self.finish()?
            .pop()
            .map(|(_, img)| img)
            .ok_or(RenderError::FrameLost)
    }
}
