//! The off-screen renderer: a shadow pass from the light, a multisampled main pass, and a ring
//! of staging buffers so that reading frame N back overlaps drawing frames N+1…

use std::collections::VecDeque;
use std::sync::mpsc;

use nalgebra::{Matrix3, Matrix4, Point3, Vector3};
use wgpu::util::DeviceExt;

use super::RenderError;
use super::camera::Camera;
use super::gpu::Gpu;
use super::image::Image;
use super::mesh::Mesh;
use super::scene::{Anchor, BOX, FrameState, Material, SPHERE, SceneModel};
use crate::robot::Pose;

const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The scene's target when a post pass follows: sRGB-encoded by the shader, read as bytes.
const POST_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;
/// Frames in flight between submission and readback.
const RING: usize = 3;

/// Image size and quality switches.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RenderSettings {
    pub width: u32,
    pub height: u32,
    /// Samples per pixel (1 or 4); 4 when the adapter supports it.
    pub msaa: u32,
    /// A post pass of FXAA: anti-aliasing at a fraction of MSAA's cost on CPU rasterisers.
    pub fxaa: bool,
    pub shadows: bool,
    /// Shadow-map edge (texels).
    pub shadow_size: u32,
}

impl Default for RenderSettings {
    fn default() -> Self {
        Self {
            width: 1280,
            height: 720,
            msaa: 1,
            fxaa: true,
            shadows: true,
            shadow_size: 1024,
        }
    }
}

impl RenderSettings {
    pub fn validate(&self) -> Result<(), RenderError> {
        if self.width == 0 || self.height == 0 || self.width > 8192 || self.height > 8192 {
            return Err(RenderError::Settings(format!(
                "image size {}x{} must be between 1x1 and 8192x8192",
                self.width, self.height
            )));
        }
        if !matches!(self.msaa, 1 | 4) {
            return Err(RenderError::Settings(format!(
                "msaa {} must be 1 or 4",
                self.msaa
            )));
        }
        if self.shadows && !(64..=8192).contains(&self.shadow_size) {
            return Err(RenderError::Settings(format!(
                "shadow map size {} must be in 64..=8192",
                self.shadow_size
            )));
        }
        Ok(())
    }
}

#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
struct Globals {
    clip_from_world: [[f32; 4]; 4],
    light_clip_from_world: [[f32; 4]; 4],
    eye: [f32; 4],
    light_dir: [f32; 4],
    light_color: [f32; 4],
    misc: [f32; 4],
}

#[repr(C)]
#[derive(Clone, Copy, Debug, bytemuck::Pod, bytemuck::Zeroable)]
struct Instance {
    world_from_mesh: [[f32; 4]; 4],
    normal_from_mesh: [[f32; 4]; 3],
    color: [f32; 4],
    params: [f32; 4],
}

fn cols(m: &Matrix4<f64>) -> [[f32; 4]; 4] {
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

struct Post {
    pipeline: wgpu::RenderPipeline,
    group: wgpu::BindGroup,
    output: wgpu::Texture,
    output_view: wgpu::TextureView,
}

struct Staging {
    buffer: wgpu::Buffer,
    /// The frame's time and the receiver of its map callback while in flight.
    pending: Option<(f64, mpsc::Receiver<Result<(), wgpu::BufferAsyncError>>)>,
}

/// Renders [`FrameState`]s of one [`SceneModel`] to images.
pub struct Renderer {
    gpu: Gpu,
    settings: RenderSettings,
    model: SceneModel,
    /// Back faces culled (closed primitives), then two-sided (meshes from files).
    main_pipelines: [wgpu::RenderPipeline; 2],
    shadow_pipelines: [wgpu::RenderPipeline; 2],
    globals: wgpu::Buffer,
    globals_group: wgpu::BindGroup,
    shadow_group: wgpu::BindGroup,
    shadow_view: wgpu::TextureView,
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    /// Per mesh: first index, index count, base vertex.
    ranges: Vec<(u32, u32, i32)>,
    instances: wgpu::Buffer,
    instance_capacity: usize,
    color_msaa: Option<wgpu::TextureView>,
    color: wgpu::Texture,
    color_view: wgpu::TextureView,
    depth_view: wgpu::TextureView,
    /// With FXAA: its pipeline, its input, and the texture it writes (which is read back).
    post: Option<Post>,
    padded_row: u32,
    ring: Vec<Staging>,
    order: VecDeque<usize>,
    next: usize,
    light_from_world: Matrix4<f64>,
    towards_light: Vector3<f64>,
}

impl Renderer {
    pub fn new(
        gpu: Gpu,
        model: SceneModel,
        mut settings: RenderSettings,
    ) -> Result<Self, RenderError> {
        settings.validate()?;
        let device = &gpu.device;
        let max = device.limits().max_texture_dimension_2d;
        if settings.width > max || settings.height > max {
            return Err(RenderError::Settings(format!(
                "image size {}x{} exceeds this adapter's {max}",
                settings.width, settings.height
            )));
        }
        settings.shadow_size = settings.shadow_size.min(max);
        if settings.msaa > 1 {
            let flags = gpu.adapter.get_texture_format_features(COLOR_FORMAT).flags;
            let depth = gpu.adapter.get_texture_format_features(DEPTH_FORMAT).flags;
            let post = gpu.adapter.get_texture_format_features(POST_FORMAT).flags;
            let ok = |f: wgpu::TextureFormatFeatureFlags| f.sample_count_supported(settings.msaa);
            if !(ok(flags) && ok(depth) && (!settings.fxaa || ok(post))) {
                tracing::warn!(
                    "{}x MSAA is not supported by this adapter: rendering without",
                    settings.msaa
                );
                settings.msaa = 1;
            }
        }
        let scene_format = if settings.fxaa {
            POST_FORMAT
        } else {
            COLOR_FORMAT
        };
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("glovetwin scene shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let globals_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("globals"),
            entries: &[wgpu::BindGroupLayoutEntry {
                binding: 0,
                visibility: wgpu::ShaderStages::VERTEX_FRAGMENT,
                ty: wgpu::BindingType::Buffer {
                    ty: wgpu::BufferBindingType::Uniform,
                    has_dynamic_offset: false,
                    min_binding_size: None,
                },
                count: None,
            }],
        });
        let shadow_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow map"),
            entries: &[
                wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Depth,
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                },
                wgpu::BindGroupLayoutEntry {
                    binding: 1,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Sampler(wgpu::SamplerBindingType::Comparison),
                    count: None,
                },
            ],
        });
        let globals = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let globals_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &globals_layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: globals.as_entire_binding(),
            }],
        });
        let shadow_size = if settings.shadows {
            settings.shadow_size
        } else {
            1
        };
        let shadow_texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow map"),
            size: wgpu::Extent3d {
                width: shadow_size,
                height: shadow_size,
                depth_or_array_layers: 1,
            },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: DEPTH_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let shadow_view = shadow_texture.create_view(&Default::default());
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow comparison"),
            address_mode_u: wgpu::AddressMode::ClampToEdge,
            address_mode_v: wgpu::AddressMode::ClampToEdge,
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::LessEqual),
            ..Default::default()
        });
        let shadow_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("shadow map"),
            layout: &shadow_layout,
            entries: &[
                wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&shadow_view),
                },
                wgpu::BindGroupEntry {
                    binding: 1,
                    resource: wgpu::BindingResource::Sampler(&sampler),
                },
            ],
        });
        let vertex_layouts = [
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<super::mesh::Vertex>() as u64,
                step_mode: wgpu::VertexStepMode::Vertex,
                attributes: &wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3],
            }),
            Some(wgpu::VertexBufferLayout {
                array_stride: std::mem::size_of::<Instance>() as u64,
                step_mode: wgpu::VertexStepMode::Instance,
                attributes: &wgpu::vertex_attr_array![
                    2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
                    6 => Float32x4, 7 => Float32x4, 8 => Float32x4,
                    9 => Float32x4, 10 => Float32x4
                ],
            }),
        ];
        let main_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("main"),
            bind_group_layouts: &[Some(&globals_layout), Some(&shadow_layout)],
            immediate_size: 0,
        });
        let shadow_pipeline_layout =
            device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("shadow"),
                bind_group_layouts: &[Some(&globals_layout)],
                immediate_size: 0,
            });
        let pipelines = |cull_mode: Option<wgpu::Face>| {
            let primitive = wgpu::PrimitiveState {
                topology: wgpu::PrimitiveTopology::TriangleList,
                cull_mode,
                ..Default::default()
            };
            let main = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("main"),
                layout: Some(&main_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_main"),
                    compilation_options: Default::default(),
                    buffers: &vertex_layouts,
                },
                primitive,
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: Default::default(),
                }),
                multisample: wgpu::MultisampleState {
                    count: settings.msaa,
                    ..Default::default()
                },
                fragment: Some(wgpu::FragmentState {
                    module: &shader,
                    entry_point: Some("fs_main"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: scene_format,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
            let shadow = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("shadow"),
                layout: Some(&shadow_pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &shader,
                    entry_point: Some("vs_shadow"),
                    compilation_options: Default::default(),
                    buffers: &vertex_layouts,
                },
                primitive,
                depth_stencil: Some(wgpu::DepthStencilState {
                    format: DEPTH_FORMAT,
                    depth_write_enabled: Some(true),
                    depth_compare: Some(wgpu::CompareFunction::Less),
                    stencil: Default::default(),
                    bias: wgpu::DepthBiasState {
                        constant: 2,
                        slope_scale: 2.0,
                        clamp: 0.0,
                    },
                }),
                multisample: Default::default(),
                fragment: None,
                multiview_mask: None,
                cache: None,
            });
            (main, shadow)
        };
        // Closed primitives wind outward: culling their back faces halves the pixels shaded,
        // which is most of the cost on a CPU rasteriser. Meshes from files wind either way and
        // are drawn two-sided (the shader flips back-facing normals).
        let (main_culled, shadow_culled) = pipelines(Some(wgpu::Face::Back));
        let (main_two_sided, shadow_two_sided) = pipelines(None);
        let (vertices, indices, ranges) = upload_meshes(device, &model.meshes);
        let instance_capacity = 256;
        let instances = instance_buffer(device, instance_capacity);
        let target = |label, samples, format, usage| {
            device.create_texture(&wgpu::TextureDescriptor {
                label: Some(label),
                size: wgpu::Extent3d {
                    width: settings.width,
                    height: settings.height,
                    depth_or_array_layers: 1,
                },
                mip_level_count: 1,
                sample_count: samples,
                dimension: wgpu::TextureDimension::D2,
                format,
                usage,
                view_formats: &[],
            })
        };
        let color = target(
            "colour",
            1,
            scene_format,
            wgpu::TextureUsages::RENDER_ATTACHMENT
                | wgpu::TextureUsages::COPY_SRC
                | wgpu::TextureUsages::TEXTURE_BINDING,
        );
        let color_view = color.create_view(&Default::default());
        let post = settings.fxaa.then(|| {
            let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("fxaa"),
                entries: &[wgpu::BindGroupLayoutEntry {
                    binding: 0,
                    visibility: wgpu::ShaderStages::FRAGMENT,
                    ty: wgpu::BindingType::Texture {
                        sample_type: wgpu::TextureSampleType::Float { filterable: false },
                        view_dimension: wgpu::TextureViewDimension::D2,
                        multisampled: false,
                    },
                    count: None,
                }],
            });
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("fxaa"),
                layout: &layout,
                entries: &[wgpu::BindGroupEntry {
                    binding: 0,
                    resource: wgpu::BindingResource::TextureView(&color_view),
                }],
            });
            let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some("fxaa"),
                source: wgpu::ShaderSource::Wgsl(include_str!("fxaa.wgsl").into()),
            });
            let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
                label: Some("fxaa"),
                bind_group_layouts: &[Some(&layout)],
                immediate_size: 0,
            });
            let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
                label: Some("fxaa"),
                layout: Some(&pipeline_layout),
                vertex: wgpu::VertexState {
                    module: &module,
                    entry_point: Some("vs_fullscreen"),
                    compilation_options: Default::default(),
                    buffers: &[],
                },
                primitive: Default::default(),
                depth_stencil: None,
                multisample: Default::default(),
                fragment: Some(wgpu::FragmentState {
                    module: &module,
                    entry_point: Some("fs_fxaa"),
                    compilation_options: Default::default(),
                    targets: &[Some(wgpu::ColorTargetState {
                        format: POST_FORMAT,
                        blend: None,
                        write_mask: wgpu::ColorWrites::ALL,
                    })],
                }),
                multiview_mask: None,
                cache: None,
            });
            let output = target(
                "fxaa output",
                1,
                POST_FORMAT,
                wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            );
            let output_view = output.create_view(&Default::default());
            Post {
                pipeline,
                group,
                output,
                output_view,
            }
        });
        let color_msaa = (settings.msaa > 1).then(|| {
            target(
                "colour (multisampled)",
                settings.msaa,
                scene_format,
                wgpu::TextureUsages::RENDER_ATTACHMENT,
            )
            .create_view(&Default::default())
        });
        let depth_view = target(
            "depth",
            settings.msaa,
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default());
        let padded_row = (4 * settings.width).div_ceil(wgpu::COPY_BYTES_PER_ROW_ALIGNMENT)
            * wgpu::COPY_BYTES_PER_ROW_ALIGNMENT;
        let ring = (0..RING)
            .map(|_| Staging {
                buffer: device.create_buffer(&wgpu::BufferDescriptor {
                    label: Some("readback"),
                    size: padded_row as u64 * settings.height as u64,
                    usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                    mapped_at_creation: false,
                }),
                pending: None,
            })
            .collect();
        let towards_light = Vector3::new(0.45, -0.35, 1.0).normalize();
        let w = &model.workspace;
        let light_from_world = light_clip_from_world(w.centre(), w.radius() * 1.15, towards_light);
        Ok(Self {
            gpu,
            settings,
            model,
            main_pipelines: [main_culled, main_two_sided],
            shadow_pipelines: [shadow_culled, shadow_two_sided],
            globals,
            globals_group,
            shadow_group,
            shadow_view,
            vertices,
            indices,
            ranges,
            instances,
            instance_capacity,
            color_msaa,
            color,
            color_view,
            depth_view,
            post,
            padded_row,
            ring,
            order: VecDeque::new(),
            next: 0,
            light_from_world,
            towards_light,
        })
    }

    pub fn settings(&self) -> &RenderSettings {
        &self.settings
    }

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

    /// The instances of one frame, grouped by mesh: the scene's parts, then overlays.
    fn instances_of(&self, state: &FrameState) -> Vec<Vec<Instance>> {
        let mut by_mesh: Vec<Vec<Instance>> = vec![Vec::new(); self.model.meshes.len()];
        for part in &self.model.parts {
            let world_from_anchor = match part.anchor {
                Anchor::World => Some(Matrix4::identity()),
                Anchor::Link(i) => state
                    .world_from_link
                    .get(i)
                    .copied()
                    .flatten()
                    .map(|p| p.to_homogeneous()),
                Anchor::Ball => state.world_from_ball.map(|p| p.to_homogeneous()),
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
        let r = (0.12 * self.model.ball_radius).max(0.002);
        for p in &o.ball_trail {
            let m = Matrix4::new_translation(&Vector3::from(*p)) * Matrix4::new_scaling(r);
            by_mesh[SPHERE].push(instance(&m, [0.9, 0.75, 0.05, 1.0], Material::Unlit));
        }
        by_mesh
    }

    /// The background, encoded the way the scene's target expects.
    fn sky(&self) -> wgpu::Color {
        let encode = |v: f64| {
            if self.settings.fxaa {
                v.powf(1.0 / 2.2)
            } else {
                v
            }
        };
        wgpu::Color {
            r: encode(0.62),
            g: encode(0.7),
            b: encode(0.8),
            a: 1.0,
        }
    }

    fn globals(&self, camera: &Camera) -> Globals {
        let s = &self.settings;
        let l = self.towards_light;
        Globals {
            clip_from_world: cols(&camera.clip_from_world(s.width, s.height)),
            light_clip_from_world: cols(&self.light_from_world),
            eye: [
                camera.eye[0] as f32,
                camera.eye[1] as f32,
                camera.eye[2] as f32,
                1.0,
            ],
            light_dir: [
                l.x as f32,
                l.y as f32,
                l.z as f32,
                if s.shadows { 1.0 } else { 0.0 },
            ],
            light_color: [0.85, 0.83, 0.8, 0.32],
            misc: [
                0.25,
                1.0 / s.shadow_size.max(1) as f32,
                if s.fxaa { 1.0 } else { 0.0 },
                0.0,
            ],
        }
    }

    /// Draws a frame and queues its readback. Returns the oldest finished frame once
    /// [`RING`] frames are in flight (so images come out in submission order, a few frames
    /// late); [`Renderer::finish`] drains the rest.
    pub fn submit(
        &mut self,
        state: &FrameState,
        camera: &Camera,
    ) -> Result<Option<(f64, Image)>, RenderError> {
        camera.validate()?;
        let out = if self.ring[self.next].pending.is_some() {
            Some(self.read_oldest()?)
        } else {
            None
        };
        let by_mesh = self.instances_of(state);
        let total: usize = by_mesh.iter().map(Vec::len).sum();
        if total > self.instance_capacity {
            self.instance_capacity = total.next_power_of_two();
            self.instances = instance_buffer(&self.gpu.device, self.instance_capacity);
        }
        let flat: Vec<Instance> = by_mesh.iter().flatten().copied().collect();
        let queue = &self.gpu.queue;
        queue.write_buffer(&self.instances, 0, bytemuck::cast_slice(&flat));
        queue.write_buffer(&self.globals, 0, bytemuck::bytes_of(&self.globals(camera)));
        let mut draws = Vec::new();
        let mut first = 0u32;
        for (mesh, list) in by_mesh.iter().enumerate() {
            if !list.is_empty() {
                // Shadow casters (lit parts) come first in each list; the floor (only
                // receives) and overlays (neither) after them.
                let casters = list.iter().take_while(|i| i.params[0] < 0.5).count() as u32;
                draws.push((mesh, first..first + list.len() as u32, casters));
                first += list.len() as u32;
            }
        }
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        if self.settings.shadows {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("shadow"),
                color_attachments: &[],
                depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                    view: &self.shadow_view,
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
            self.draw(&mut pass, &draws, true);
        }
        {
            let (view, resolve) = match &self.color_msaa {
                Some(msaa) => (msaa, Some(&self.color_view)),
                None => (&self.color_view, None),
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
                    view: &self.depth_view,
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
            pass.set_bind_group(1, &self.shadow_group, &[]);
            self.draw(&mut pass, &draws, false);
        }
        if let Some(post) = &self.post {
            let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
                label: Some("fxaa"),
                color_attachments: &[Some(wgpu::RenderPassColorAttachment {
                    view: &post.output_view,
                    depth_slice: None,
                    resolve_target: None,
                    ops: wgpu::Operations {
                        load: wgpu::LoadOp::Clear(wgpu::Color::BLACK),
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
        let slot = self.next;
        let source = self.post.as_ref().map_or(&self.color, |p| &p.output);
        encoder.copy_texture_to_buffer(
            wgpu::TexelCopyTextureInfo {
                texture: source,
                mip_level: 0,
                origin: wgpu::Origin3d::ZERO,
                aspect: wgpu::TextureAspect::All,
            },
            wgpu::TexelCopyBufferInfo {
                buffer: &self.ring[slot].buffer,
                layout: wgpu::TexelCopyBufferLayout {
                    offset: 0,
                    bytes_per_row: Some(self.padded_row),
                    rows_per_image: Some(self.settings.height),
                },
            },
            wgpu::Extent3d {
                width: self.settings.width,
                height: self.settings.height,
                depth_or_array_layers: 1,
            },
        );
        self.gpu.queue.submit([encoder.finish()]);
        let (tx, rx) = mpsc::channel();
        self.ring[slot]
            .buffer
            .slice(..)
            .map_async(wgpu::MapMode::Read, move |r| {
                let _ = tx.send(r);
            });
        self.ring[slot].pending = Some((state.t, rx));
        self.order.push_back(slot);
        self.next = (slot + 1) % RING;
        let _ = self.gpu.device.poll(wgpu::PollType::Poll);
        Ok(out)
    }

    /// Draws per mesh: `(mesh, instances, shadow casters among them)`.
    fn draw(
        &self,
        pass: &mut wgpu::RenderPass<'_>,
        draws: &[(usize, std::ops::Range<u32>, u32)],
        shadow: bool,
    ) {
        pass.set_vertex_buffer(0, self.vertices.slice(..));
        pass.set_vertex_buffer(1, self.instances.slice(..));
        pass.set_index_buffer(self.indices.slice(..), wgpu::IndexFormat::Uint32);
        for (mesh, range, casters) in draws {
            // Overlays (unlit, last in each list) cast no shadows.
            let range = if shadow {
                range.start..range.start + casters
            } else {
                range.clone()
            };
            if range.is_empty() {
                continue;
            }
            let (first, count, base) = self.ranges[*mesh];
            let pipelines = if shadow {
                &self.shadow_pipelines
            } else {
                &self.main_pipelines
            };
            pass.set_pipeline(&pipelines[self.model.meshes[*mesh].two_sided as usize]);
            pass.draw_indexed(first..first + count, base, range);
        }
    }

    fn read_oldest(&mut self) -> Result<(f64, Image), RenderError> {
        let Some(slot) = self.order.pop_front() else {
            return Err(RenderError::State("no frame in flight".into()));
        };
        let Some((t, rx)) = self.ring[slot].pending.take() else {
            return Err(RenderError::State("readback slot was not in flight".into()));
        };
        let gpu_err = |m: String| RenderError::Gpu(m);
        loop {
            match rx.try_recv() {
                Ok(r) => {
                    r.map_err(|e| gpu_err(format!("reading the frame back: {e}")))?;
                    break;
                }
                Err(mpsc::TryRecvError::Empty) => {
                    self.gpu
                        .device
                        .poll(wgpu::PollType::wait_indefinitely())
                        .map_err(|e| gpu_err(format!("waiting for the frame: {e}")))?;
                }
                Err(mpsc::TryRecvError::Disconnected) => {
                    return Err(gpu_err("the frame's readback was dropped".into()));
                }
            }
        }
        let buffer = &self.ring[slot].buffer;
        let (w, h) = (self.settings.width as usize, self.settings.height as usize);
        let mut rgba = Vec::with_capacity(w * h * 4);
        {
            let view = buffer
                .slice(..)
                .get_mapped_range()
                .map_err(|e| gpu_err(format!("mapping the frame: {e}")))?;
            for row in view.chunks(self.padded_row as usize).take(h) {
                rgba.extend_from_slice(&row[..4 * w]);
            }
        }
        buffer.unmap();
        Ok((
            t,
            Image {
                width: w as u32,
                height: h as u32,
                rgba,
            },
        ))
    }

    /// Waits for every frame in flight, oldest first.
    pub fn finish(&mut self) -> Result<Vec<(f64, Image)>, RenderError> {
        let mut out = Vec::new();
        while !self.order.is_empty() {
            out.push(self.read_oldest()?);
        }
        self.next = 0;
        Ok(out)
    }

    /// One frame, synchronously (drains frames in flight first).
    pub fn render(&mut self, state: &FrameState, camera: &Camera) -> Result<Image, RenderError> {
        self.finish()?;
        self.submit(state, camera)?;
        self.finish()?
            .pop()
            .map(|(_, img)| img)
            .ok_or_else(|| RenderError::State("the frame did not come back".into()))
    }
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

fn instance_buffer(device: &wgpu::Device, capacity: usize) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("instances"),
        size: (capacity * std::mem::size_of::<Instance>()) as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

fn upload_meshes(
    device: &wgpu::Device,
    meshes: &[Mesh],
) -> (wgpu::Buffer, wgpu::Buffer, Vec<(u32, u32, i32)>) {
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
    (v, i, ranges)
}
