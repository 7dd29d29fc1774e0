//! What the renderer draws into: the scene's colour target (multisampled when asked, resolved
//! into a single-sample one), its depth, the shadow map, and with FXAA the post pass's output
//! — the texture each frame is read back from.

use super::RenderError;
use super::gpu::Gpu;
use super::pipelines;
use super::renderer::RenderSettings;

/// The scene's target: sRGB, read back as bytes (the hardware encodes on store).
pub(super) const COLOR_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8UnormSrgb;
/// The post pass's input view (the scene's sRGB bytes read as they are stored, the way FXAA
/// expects) and output; also the scene's target where the adapter cannot view an sRGB
/// texture as plain bytes (GL), and the shader then encodes.
pub(super) const POST_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba8Unorm;
/// Depth of the main pass and of the shadow map.
/// (A 16-bit shadow map is slower on llvmpipe: 9.75 against 8.42 CPU-s for 628 frames.)
pub(super) const DEPTH_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Depth32Float;

/// `settings` as this adapter can render them: validated, the image within its texture limit,
/// the shadow map clamped to it, and MSAA dropped (with a warning) where unsupported.
pub(super) fn fit_settings(
    gpu: &Gpu,
    mut settings: RenderSettings,
) -> Result<RenderSettings, RenderError> {
    settings.validate()?;
    let max = gpu.device.limits().max_texture_dimension_2d;
    if settings.width > max || settings.height > max {
        return Err(RenderError::AdapterSize {
            width: settings.width,
            height: settings.height,
            max,
        });
    }
    settings.shadow_size = Some(shadow_size(&settings).min(max));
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
    Ok(settings)
}

/// Whether the scene shader must sRGB-encode: with FXAA on an adapter that cannot view the
/// sRGB scene target as plain bytes (GL). Elsewhere the target's store encodes, which on
/// llvmpipe costs a fifth of the shader's `pow` (7.7 against 9.1 CPU-s for 628 frames).
pub(super) fn encode_in_shader(gpu: &Gpu, settings: &RenderSettings) -> bool {
    let flags = gpu.adapter.get_downlevel_capabilities().flags;
    settings.fxaa && !flags.contains(wgpu::DownlevelFlags::VIEW_FORMATS)
}

/// The format the scene is drawn in: [`POST_FORMAT`] when the shader encodes, else
/// [`COLOR_FORMAT`].
pub(super) fn scene_format(encode_in_shader: bool) -> wgpu::TextureFormat {
    if encode_in_shader {
        POST_FORMAT
    } else {
        COLOR_FORMAT
    }
}

/// The shadow map's edge for `settings`: as asked, or half the power of two at or above the
/// image's longer side, within 256…2048 (512 at 640×480, 1024 at 1280×720 and up to 2048 px,
/// 2048 above) — about one texel per pixel where the camera frames the workspace. The map's clear and raster cost
/// grows with its area on llvmpipe: 1024² costs 1.9 ms of CPU a frame more than 256², 2048²
/// 5.6 ms.
pub(super) fn shadow_size(settings: &RenderSettings) -> u32 {
    settings.shadow_size.unwrap_or_else(|| {
        (settings.width.max(settings.height).next_power_of_two() / 2).clamp(256, 2048)
    })
}

/// The FXAA pass: its pipeline, its input (the scene's colour), and the texture it writes.
pub(super) struct Post {
    pub pipeline: wgpu::RenderPipeline,
    pub group: wgpu::BindGroup,
    pub output: wgpu::Texture,
    pub output_view: wgpu::TextureView,
}

/// Every texture of a frame.
pub(super) struct Targets {
    /// Whether the scene shader sRGB-encodes (see [`encode_in_shader`]).
    pub encode_in_shader: bool,
    /// The multisampled colour drawn into, resolved into `color` (with MSAA only).
    pub color_msaa: Option<wgpu::TextureView>,
    pub color: wgpu::Texture,
    pub color_view: wgpu::TextureView,
    pub depth_view: wgpu::TextureView,
    pub shadow_view: wgpu::TextureView,
    /// The shadow map and its comparison sampler (the scene shader's group 1).
    pub shadow_group: wgpu::BindGroup,
    /// With FXAA: its pipeline, its input, and the texture it writes (which is read back).
    pub post: Option<Post>,
}

impl Targets {
    /// The targets for `settings` (as [`fit_settings`] returns them); `shadow_layout` is the
    /// scene shader's group 1.
    pub fn new(
        gpu: &Gpu,
        settings: &RenderSettings,
        shadow_layout: &wgpu::BindGroupLayout,
    ) -> Self {
        let device = &gpu.device;
        let encode_in_shader = encode_in_shader(gpu, settings);
        let scene_format = scene_format(encode_in_shader);
        let shadow_size = if settings.shadows {
            shadow_size(settings)
        } else {
            1
        };
        let (shadow_view, shadow_group) = shadow_map(device, shadow_layout, shadow_size);
        let byte_view = settings.fxaa && !encode_in_shader;
        let color = device.create_texture(&wgpu::TextureDescriptor {
            view_formats: if byte_view { &[POST_FORMAT] } else { &[] },
            ..texture_descriptor(
                settings,
                "colour",
                1,
                scene_format,
                wgpu::TextureUsages::RENDER_ATTACHMENT
                    | wgpu::TextureUsages::COPY_SRC
                    | wgpu::TextureUsages::TEXTURE_BINDING,
            )
        });
        let color_view = color.create_view(&Default::default());
        let post = settings.fxaa.then(|| {
            let bytes = color.create_view(&wgpu::TextureViewDescriptor {
                format: Some(POST_FORMAT),
                ..Default::default()
            });
            Post::new(device, settings, &bytes)
        });
        let color_msaa = (settings.msaa > 1).then(|| {
            let usage = wgpu::TextureUsages::RENDER_ATTACHMENT;
            let label = "colour (multisampled)";
            texture(device, settings, label, settings.msaa, scene_format, usage)
                .create_view(&Default::default())
        });
        let depth_view = texture(
            device,
            settings,
            "depth",
            settings.msaa,
            DEPTH_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT,
        )
        .create_view(&Default::default());
        Self {
            encode_in_shader,
            color_msaa,
            color,
            color_view,
            depth_view,
            shadow_view,
            shadow_group,
            post,
        }
    }

    /// The texture a frame is read back from: the post pass's output, else the colour.
    pub fn readback_source(&self) -> &wgpu::Texture {
        self.post.as_ref().map_or(&self.color, |p| &p.output)
    }
}

impl Post {
    /// The FXAA pass reading `input` (the scene's colour view).
    fn new(device: &wgpu::Device, settings: &RenderSettings, input: &wgpu::TextureView) -> Self {
        let (layout, pipeline) = pipelines::fxaa(device);
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("fxaa"),
            layout: &layout,
            entries: &[wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(input),
            }],
        });
        let output = texture(
            device,
            settings,
            "fxaa output",
            1,
            POST_FORMAT,
            wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
        );
        let output_view = output.create_view(&Default::default());
        Self {
            pipeline,
            group,
            output,
            output_view,
        }
    }
}

/// An image-sized 2D texture.
fn texture(
    device: &wgpu::Device,
    settings: &RenderSettings,
    label: &str,
    samples: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::Texture {
    device.create_texture(&texture_descriptor(settings, label, samples, format, usage))
}

/// The descriptor of an image-sized 2D texture.
fn texture_descriptor<'a>(
    settings: &RenderSettings,
    label: &'a str,
    samples: u32,
    format: wgpu::TextureFormat,
    usage: wgpu::TextureUsages,
) -> wgpu::TextureDescriptor<'a> {
    wgpu::TextureDescriptor {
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
    }
}

/// A `size`² shadow map and its bind group (with a comparison sampler) for `layout`.
fn shadow_map(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    size: u32,
) -> (wgpu::TextureView, wgpu::BindGroup) {
    let texture = device.create_texture(&wgpu::TextureDescriptor {
        label: Some("shadow map"),
        size: wgpu::Extent3d {
            width: size,
            height: size,
            depth_or_array_layers: 1,
        },
        mip_level_count: 1,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: DEPTH_FORMAT,
        usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
        view_formats: &[],
    });
    let view = texture.create_view(&Default::default());
    let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
        label: Some("shadow comparison"),
        address_mode_u: wgpu::AddressMode::ClampToEdge,
        address_mode_v: wgpu::AddressMode::ClampToEdge,
        mag_filter: wgpu::FilterMode::Linear,
        min_filter: wgpu::FilterMode::Linear,
        compare: Some(wgpu::CompareFunction::LessEqual),
        ..Default::default()
    });
    let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some("shadow map"),
        layout,
        entries: &[
            wgpu::BindGroupEntry {
                binding: 0,
                resource: wgpu::BindingResource::TextureView(&view),
            },
            wgpu::BindGroupEntry {
                binding: 1,
                resource: wgpu::BindingResource::Sampler(&sampler),
            },
        ],
    });
    (view, group)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shadow_map_follows_the_image_unless_asked() {
        let size = |width, height, asked| {
            shadow_size(&RenderSettings {
                width,
                height,
                shadow_size: asked,
                ..Default::default()
            })
        };
        assert_eq!(size(640, 480, None), 512);
        assert_eq!(size(1280, 720, None), 1024);
        assert_eq!(size(2048, 2048, None), 1024);
        assert_eq!(size(3840, 2160, None), 2048);
        assert_eq!(size(64, 48, None), 256);
        assert_eq!(size(640, 480, Some(300)), 300);
    }
}
