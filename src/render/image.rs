//! Rendered images: RGBA pixels, fast PNG encoding, and the contact sheet of a session.

use std::path::Path;

use super::RenderError;

/// An 8-bit sRGB RGBA image, rows top to bottom.
#[derive(Clone, Debug, PartialEq)]
pub struct Image {
    /// Width (pixels).
    pub width: u32,
    /// Height (pixels).
    pub height: u32,
    /// `width × height × 4` bytes, row by row from the top-left pixel: sRGB R, G, B, then alpha.
    pub rgba: Vec<u8>,
}

impl Image {
    /// The RGBA bytes of pixel (`x`, `y`), from the top-left; panics outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 4] {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        [
            self.rgba[i],
            self.rgba[i + 1],
            self.rgba[i + 2],
            self.rgba[i + 3],
        ]
    }

    /// The image as an RGB PNG. Fast compression (fdeflate): a 640×480 frame encodes in about
    /// a millisecond, at roughly the size zlib's level 1 gives.
    pub fn encode_png(&self) -> Result<Vec<u8>, RenderError> {
        let rgb: Vec<u8> = self
            .rgba
            .chunks_exact(4)
            .flat_map(|p| [p[0], p[1], p[2]])
            .collect();
        let mut out = Vec::with_capacity(rgb.len() / 4);
        let mut encoder = png::Encoder::new(&mut out, self.width, self.height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Fast);
        encoder.set_filter(png::FilterType::Sub);
        let png_err = RenderError::PngEncode;
        let mut writer = encoder.write_header().map_err(png_err)?;
        writer.write_image_data(&rgb).map_err(png_err)?;
        writer.finish().map_err(png_err)?;
        Ok(out)
    }

    /// Writes [`Image::encode_png`]'s PNG (RGB, alpha dropped) to `path`; [`RenderError::Io`] if
    /// the file cannot be written.
    pub fn save_png(&self, path: &Path) -> Result<(), RenderError> {
        let bytes = self.encode_png()?;
        std::fs::write(path, bytes).map_err(|source| RenderError::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Decodes a PNG (RGB or RGBA, 8 bit).
    pub fn decode_png(bytes: &[u8]) -> Result<Self, RenderError> {
        let bad = RenderError::PngDecode;
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .map_err(bad)?;
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).map_err(bad)?;
        let data = &buf[..info.buffer_size()];
        let rgba = match (info.color_type, info.bit_depth) {
            (png::ColorType::Rgba, png::BitDepth::Eight) => data.to_vec(),
            (png::ColorType::Rgb, png::BitDepth::Eight) => data
                .chunks_exact(3)
                .flat_map(|p| [p[0], p[1], p[2], 255])
                .collect(),
            (colour, depth) => return Err(RenderError::PngFormat { colour, depth }),
        };
        Ok(Self {
            width: info.width,
            height: info.height,
            rgba,
        })
    }

    /// A box-filtered copy `factor` times smaller in each direction.
    pub fn downscale(&self, factor: u32) -> Self {
        let f = factor.max(1);
        let (w, h) = ((self.width / f).max(1), (self.height / f).max(1));
        let mut rgba = vec![0u8; (w * h * 4) as usize];
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0u32; 4];
                let mut n = 0;
                for dy in 0..f {
                    for dx in 0..f {
                        let (sx, sy) = (x * f + dx, y * f + dy);
                        if sx < self.width && sy < self.height {
                            let p = self.pixel(sx, sy);
                            for c in 0..4 {
                                sum[c] += p[c] as u32;
                            }
                            n += 1;
                        }
                    }
                }
                let i = 4 * (y * w + x) as usize;
                for c in 0..4 {
                    rgba[i + c] = (sum[c] / n.max(1)) as u8;
                }
            }
        }
        Self {
            width: w,
            height: h,
            rgba,
        }
    }
}

/// A contact-sheet label that plotters could not draw.
fn label_err<E: std::error::Error + Send + Sync + 'static>(e: E) -> RenderError {
    RenderError::Label(Box::new(e))
}

/// One image of `frames` in a grid, each labelled with its session time (s), at most
/// `max_width` pixels wide.
pub fn contact_sheet(frames: &[(f64, Image)], max_width: u32) -> Result<Image, RenderError> {
    use plotters::prelude::*;
    let Some((_, first)) = frames.first() else {
        return Err(RenderError::EmptySheet);
    };
    let cols = (frames.len() as f64).sqrt().ceil().max(1.0) as u32;
    let rows = (frames.len() as u32).div_ceil(cols);
    let factor = (first.width * cols).div_ceil(max_width.max(64)).max(1);
    let (tw, th) = (
        (first.width / factor).max(1),
        (first.height / factor).max(1),
    );
    let gap = 4;
    let (w, h) = (cols * (tw + gap) + gap, rows * (th + gap) + gap);
    let mut rgb = vec![255u8; (w * h * 3) as usize];
    for (k, (_, frame)) in frames.iter().enumerate() {
        let thumb = frame.downscale(factor);
        let (ox, oy) = (
            gap + (k as u32 % cols) * (tw + gap),
            gap + (k as u32 / cols) * (th + gap),
        );
        for y in 0..th.min(thumb.height) {
            for x in 0..tw.min(thumb.width) {
                let p = thumb.pixel(x, y);
                let i = 3 * ((oy + y) * w + ox + x) as usize;
                rgb[i..i + 3].copy_from_slice(&p[..3]);
            }
        }
    }
    if super::font::register_font() {
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        let size = (th / 9).clamp(10, 28);
        let style = TextStyle::from((super::font::FAMILY, size).into_font()).color(&BLACK);
        for (k, (t, _)) in frames.iter().enumerate() {
            let (ox, oy) = (
                gap + (k as u32 % cols) * (tw + gap),
                gap + (k as u32 / cols) * (th + gap),
            );
            let label = format!("t = {t:.2} s");
            let at = (ox as i32 + 6, oy as i32 + 4);
            root.draw(&Rectangle::new(
                [
                    (at.0 - 3, at.1 - 2),
                    (
                        at.0 + (label.len() as i32 * size as i32 * 6) / 10,
                        at.1 + size as i32 + 2,
                    ),
                ],
                WHITE.mix(0.8).filled(),
            ))
            .map_err(label_err)?;
            root.draw_text(&label, &style, at).map_err(label_err)?;
        }
        root.present().map_err(label_err)?;
    }
    Ok(Image {
        width: w,
        height: h,
        rgba: rgb
            .chunks_exact(3)
            .flat_map(|p| [p[0], p[1], p[2], 255])
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn checker(w: u32, h: u32) -> Image {
        let rgba = (0..w * h)
            .flat_map(|i| {
                let v = if (i % w + i / w).is_multiple_of(2) {
                    0
                } else {
                    200
                };
                [v, 255 - v, 7, 255]
            })
            .collect();
        Image {
            width: w,
            height: h,
            rgba,
        }
    }

    #[test]
    fn png_round_trips_pixels() {
        let img = checker(33, 17);
        let back = Image::decode_png(&img.encode_png().unwrap()).unwrap();
        assert_eq!(back, img);
    }

    #[test]
    fn downscale_averages() {
        let small = checker(8, 8).downscale(2);
        assert_eq!((small.width, small.height), (4, 4));
        assert_eq!(small.pixel(1, 1), [100, 155, 7, 255]);
    }

    #[test]
    fn contact_sheet_tiles_every_frame() {
        let frames: Vec<(f64, Image)> = (0..5).map(|k| (k as f64, checker(64, 48))).collect();
        let sheet = contact_sheet(&frames, 10_000).unwrap();
        // 3 columns × 2 rows of 64×48 with 4 px gaps.
        assert_eq!((sheet.width, sheet.height), (3 * 68 + 4, 2 * 52 + 4));
        assert!(contact_sheet(&[], 100).is_err());
    }
}
