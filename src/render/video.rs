//! Video through an external `ffmpeg` (H.264 in MP4, or whatever the file extension asks for):
//! raw RGBA frames go down its stdin, so no PNG is encoded on the way.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, ChildStdin, Command, Stdio};

use super::{Image, RenderError};

/// The ffmpeg to run: `GLOVETWIN_FFMPEG` or `ffmpeg` on the `PATH`.
pub fn ffmpeg_program() -> PathBuf {
    std::env::var_os("GLOVETWIN_FFMPEG")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("ffmpeg"))
}

/// How H.264 is encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Encoding {
    /// x264's constant rate factor: 0 lossless, 23 its default, 51 worst.
    pub crf: u8,
    /// A key frame every this many frames, and no B-frames; `None`: x264's choice (a key
    /// frame every 250 frames at most), the smallest files for watching.
    pub key_frame_every: Option<u32>,
}

impl Default for Encoding {
    /// CRF 20, x264's key frames: for watching.
    fn default() -> Self {
        Self {
            crf: 20,
            key_frame_every: None,
        }
    }
}

/// An ffmpeg process encoding frames into one file.
pub struct VideoWriter {
    child: Child,
    stdin: Option<ChildStdin>,
    path: PathBuf,
    size: (u32, u32),
    stderr: std::thread::JoinHandle<String>,
}

impl VideoWriter {
    /// Starts ffmpeg writing `path` from raw RGBA frames of `width × height` pixels at `fps`
    /// frames per second: H.264 (yuv420p, CRF 20) for `.mp4` and `.mkv`, ffmpeg's choice for
    /// other extensions; odd sizes are padded to even. [`RenderError::FfmpegMissing`] when
    /// ffmpeg is not installed (install it or set `GLOVETWIN_FFMPEG`),
    /// [`RenderError::FfmpegStart`] when it cannot start.
    pub fn create(path: &Path, width: u32, height: u32, fps: f64) -> Result<Self, RenderError> {
        Self::with_encoding(path, width, height, fps, &Encoding::default())
    }

    /// [`VideoWriter::create`] with another H.264 quality and key-frame spacing.
    pub fn with_encoding(
        path: &Path,
        width: u32,
        height: u32,
        fps: f64,
        encoding: &Encoding,
    ) -> Result<Self, RenderError> {
        let program = ffmpeg_program();
        let mut cmd = Command::new(&program);
        cmd.args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo"])
            .args(["-pix_fmt", "rgba", "-s", &format!("{width}x{height}")])
            .args(["-r", &format!("{fps}"), "-i", "-"])
            // yuv420p (what players expect) needs even sizes.
            .args(["-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2"]);
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mp4") || e.eq_ignore_ascii_case("mkv"))
        {
            cmd.args(["-c:v", "libx264", "-preset", "veryfast"]).args([
                "-crf",
                &encoding.crf.to_string(),
                "-pix_fmt",
                "yuv420p",
            ]);
            if let Some(g) = encoding.key_frame_every {
                // No B-frames either: every frame then decodes from the key frame before it.
                cmd.args(["-g", &g.to_string(), "-bf", "0"]);
            }
        }
        cmd.arg(path)
            .stdin(Stdio::piped())
            .stdout(Stdio::null())
            .stderr(Stdio::piped());
        let mut child = cmd.spawn().map_err(|source| {
            let program = program.clone();
            if source.kind() == std::io::ErrorKind::NotFound {
                RenderError::FfmpegMissing { program }
            } else {
                RenderError::FfmpegStart { program, source }
            }
        })?;
        let stdin = child.stdin.take();
        let mut stderr = child.stderr.take();
        let stderr = std::thread::spawn(move || {
            let mut s = String::new();
            if let Some(e) = stderr.as_mut() {
                let _ = std::io::Read::read_to_string(e, &mut s);
            }
            s
        });
        Ok(Self {
            child,
            stdin,
            path: path.to_path_buf(),
            size: (width, height),
            stderr,
        })
    }

    /// Sends one frame, which must have the video's size. [`RenderError::FrameSize`] for another
    /// size, [`RenderError::FfmpegStopped`] once ffmpeg has stopped taking frames (its reason
    /// comes from [`VideoWriter::finish`]).
    pub fn push(&mut self, frame: &Image) -> Result<(), RenderError> {
        if (frame.width, frame.height) != self.size {
            return Err(RenderError::FrameSize {
                frame: (frame.width, frame.height),
                video: self.size,
            });
        }
        let Some(stdin) = self.stdin.as_mut() else {
            return Err(RenderError::VideoFinished);
        };
        stdin
            .write_all(&frame.rgba)
            .map_err(|source| RenderError::FfmpegStopped {
                path: self.path.clone(),
                source,
            })
    }

    /// Closes the stream and waits for ffmpeg; its error output on failure.
    pub fn finish(mut self) -> Result<(), RenderError> {
        drop(self.stdin.take());
        let status = self.child.wait().map_err(RenderError::FfmpegWait)?;
        let stderr = self.stderr.join().unwrap_or_default();
        if status.success() {
            Ok(())
        } else {
            Err(RenderError::FfmpegFailed {
                path: self.path.clone(),
                status,
                stderr,
            })
        }
    }
}
