//! The shaders' side of the renderer: the scene shader and its bind group layouts, the main
//! pipelines (one per material, each culled and two-sided), the shadow pipelines, and the FXAA
//! post pipeline.

use super::instances::Instance;
use super::mesh::Vertex;
use super::scene_model::Material;
use super::targets::{DEPTH_FORMAT, POST_FORMAT};

/// The scene shader's uniforms (`shader.wgsl`'s `Globals`).
#[repr(C)]
#[derive(Clone, Copy, bytemuck::Pod, bytemuck::Zeroable)]
pub(super) struct Globals {
    pub clip_from_world: [[f32; 4]; 4],
    pub light_clip_from_world: [[f32; 4]; 4],
    pub eye: [f32; 4],
    /// xyz: unit vector towards the light; w: unused.
    pub light_dir: [f32; 4],
    /// rgb: light intensity; a: ambient strength.
    pub light_color: [f32; 4],
    /// x: grid spacing (m); y: shadow-map texel size (uv); zw: unused.
    pub misc: [f32; 4],
}

/// What the main pipelines draw into, and the scene shader's pipeline constants.
#[derive(Clone, Copy, Debug)]
pub(super) struct SceneTarget {
    pub format: wgpu::TextureFormat,
    pub msaa: u32,
    /// `SHADOWS`: look the shadow map up (compiled out without shadows).
    pub shadows: bool,
    /// `ENCODE`: the shader sRGB-encodes (the target is not sRGB).
    pub encode: bool,
}

/// The scene shader's bind group layouts: group 0 (globals), group 1 (the shadow map).
pub(super) struct Layouts {
    pub globals: wgpu::BindGroupLayout,
    pub shadow: wgpu::BindGroupLayout,
}

impl Layouts {
    /// Both layouts.
    pub fn new(device: &wgpu::Device) -> Self {
        let globals = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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
        let shadow = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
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
        Self { globals, shadow }
    }

    /// The globals' uniform buffer and its bind group (group 0).
    pub fn globals_binding(&self, device: &wgpu::Device) -> (wgpu::Buffer, wgpu::BindGroup) {
        let buffer = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("globals"),
            size: std::mem::size_of::<Globals>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("globals"),
            layout: &self.globals,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: buffer.as_entire_binding(),
            }],
        });
        (buffer, group)
    }
}

const VERTEX_ATTRIBUTES: [wgpu::VertexAttribute; 2] =
    wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3];
const INSTANCE_ATTRIBUTES: [wgpu::VertexAttribute; 9] = wgpu::vertex_attr_array![
    2 => Float32x4, 3 => Float32x4, 4 => Float32x4, 5 => Float32x4,
    6 => Float32x4, 7 => Float32x4, 8 => Float32x4,
    9 => Float32x4, 10 => Float32x4
];

/// Buffer 0: mesh vertices; buffer 1: [`Instance`]s.
fn vertex_layouts() -> [Option<wgpu::VertexBufferLayout<'static>>; 2] {
    [
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Vertex>() as u64,
            step_mode: wgpu::VertexStepMode::Vertex,
            attributes: &VERTEX_ATTRIBUTES,
        }),
        Some(wgpu::VertexBufferLayout {
            array_stride: std::mem::size_of::<Instance>() as u64,
            step_mode: wgpu::VertexStepMode::Instance,
            attributes: &INSTANCE_ATTRIBUTES,
        }),
    ]
}

/// The main pipelines, indexed by `[material as usize][two_sided as usize]`, and the shadow
/// pipelines, by `two_sided as usize`: back faces culled (closed primitives), then two-sided
/// (meshes from files).
pub(super) struct ScenePipelines {
    pub main: [[wgpu::RenderPipeline; 2]; 3],
    pub shadow: [wgpu::RenderPipeline; 2],
}

/// The scene shader's fragment entry point for `material`.
fn fragment_entry(material: Material) -> &'static str {
    match material {
        Material::Lit => "fs_lit",
        Material::Floor => "fs_floor",
        Material::Unlit => "fs_unlit",
    }
}

impl ScenePipelines {
    /// Pipelines drawing into `target`.
    pub fn new(device: &wgpu::Device, layouts: &Layouts, target: &SceneTarget) -> Self {
        let shader = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("glovetwin scene shader"),
            source: wgpu::ShaderSource::Wgsl(include_str!("shader.wgsl").into()),
        });
        let main_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("main"),
            bind_group_layouts: &[Some(&layouts.globals), Some(&layouts.shadow)],
            immediate_size: 0,
        });
        let shadow_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow"),
            bind_group_layouts: &[Some(&layouts.globals)],
            immediate_size: 0,
        });
        let main = |material: Material| {
            let entry = fragment_entry(material);
            let pipeline = |cull| main_pipeline(device, &main_layout, &shader, cull, entry, target);
            [pipeline(Some(wgpu::Face::Back)), pipeline(None)]
        };
        let shadow = |cull| shadow_pipeline(device, &shadow_layout, &shader, cull);
        // Closed primitives wind outward: culling their back faces halves the pixels shaded,
        // which is most of the cost on a CPU rasteriser. Meshes from files wind either way and
        // are drawn two-sided (the shader flips back-facing normals).
        Self {
            main: Material::ALL.map(main),
            shadow: [shadow(Some(wgpu::Face::Back)), shadow(None)],
        }
    }
}

fn primitive(cull_mode: Option<wgpu::Face>) -> wgpu::PrimitiveState {
    wgpu::PrimitiveState {
        topology: wgpu::PrimitiveTopology::TriangleList,
        cull_mode,
        ..Default::default()
    }
}

/// The lit pass into the scene target `(format, samples)`.
fn main_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    cull_mode: Option<wgpu::Face>,
    fragment_entry: &str,
    target: &SceneTarget,
) -> wgpu::RenderPipeline {
    let bool_constant = |b: bool| if b { 1.0 } else { 0.0 };
    let constants = [
        ("SHADOWS", bool_constant(target.shadows)),
        ("ENCODE", bool_constant(target.encode)),
    ];
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("main"),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_main"),
            compilation_options: Default::default(),
            buffers: &vertex_layouts(),
        },
        primitive: primitive(cull_mode),
        depth_stencil: Some(wgpu::DepthStencilState {
            format: DEPTH_FORMAT,
            depth_write_enabled: Some(true),
            depth_compare: Some(wgpu::CompareFunction::Less),
            stencil: Default::default(),
            bias: Default::default(),
        }),
        multisample: wgpu::MultisampleState {
            count: target.msaa,
            ..Default::default()
        },
        fragment: Some(wgpu::FragmentState {
            module: shader,
            entry_point: Some(fragment_entry),
            compilation_options: wgpu::PipelineCompilationOptions {
                constants: &constants,
                ..Default::default()
            },
            targets: &[Some(wgpu::ColorTargetState {
                format: target.format,
                blend: None,
                write_mask: wgpu::ColorWrites::ALL,
            })],
        }),
        multiview_mask: None,
        cache: None,
    })
}

/// Depth only, from the light, biased against shadow acne.
fn shadow_pipeline(
    device: &wgpu::Device,
    layout: &wgpu::PipelineLayout,
    shader: &wgpu::ShaderModule,
    cull_mode: Option<wgpu::Face>,
) -> wgpu::RenderPipeline {
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some("shadow"),
        layout: Some(layout),
        vertex: wgpu::VertexState {
            module: shader,
            entry_point: Some("vs_shadow"),
            compilation_options: Default::default(),
            buffers: &vertex_layouts(),
        },
        primitive: primitive(cull_mode),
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
    })
}

/// The FXAA pass's bind group layout (its input texture) and pipeline (a full-screen
/// triangle into [`POST_FORMAT`]).
pub(super) fn fxaa(device: &wgpu::Device) -> (wgpu::BindGroupLayout, wgpu::RenderPipeline) {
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
    (layout, pipeline)
}
