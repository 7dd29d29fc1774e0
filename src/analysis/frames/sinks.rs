//! Where rendered frames go: numbered PNGs written by worker threads, a video through ffmpeg,
//! a contact sheet, and the encoded PNGs kept for a copy of the recording. [`FrameSinks`] hands
//! every frame to each sink asked for, in order.

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, mpsc};

use super::{FramesError, FramesOptions, TimedPng};
use crate::record::{self, Recording};
use crate::render::{Image, VideoWriter, contact_sheet};

/// A frame for the PNG writers: its index among the rendered frames, time and image.
type Job = (usize, f64, Image);
/// A written frame: index, time and (when kept) its PNG.
type Written = Result<(usize, f64, Option<Vec<u8>>), FramesError>;

/// PNG encoding (and writing `frame_NNNNNN.png` into a directory) on worker threads behind a
/// bounded queue, so the renderer never waits for the encoder.
pub(super) struct PngWriters {
    jobs: mpsc::SyncSender<Job>,
    written: mpsc::Receiver<Written>,
}

impl PngWriters {
    /// Workers on `scope` when `options` asks for PNGs (a frames directory, or images for a
    /// copy of the recording, whose PNGs are then kept); `None` when it does not.
    pub fn start<'scope>(
        scope: &'scope std::thread::Scope<'scope, '_>,
        options: &FramesOptions,
    ) -> Option<Self> {
        let keep_png = options.images_into.is_some();
        if options.frames_dir.is_none() && !keep_png {
            return None;
        }
        let workers = std::thread::available_parallelism()
            .map_or(2, |n| n.get())
            .clamp(1, 8);
        let (jobs, job_rx) = mpsc::sync_channel::<Job>(2 * workers);
        let job_rx = Arc::new(Mutex::new(job_rx));
        let (done_tx, written) = mpsc::channel::<Written>();
        for _ in 0..workers {
            let (rx, tx) = (Arc::clone(&job_rx), done_tx.clone());
            let dir = options.frames_dir.clone();
            scope.spawn(move || png_worker(&rx, &tx, dir.as_deref(), keep_png));
        }
        Some(Self { jobs, written })
    }

    /// Queues a frame (blocks while the queue is full).
    pub fn send(&self, k: usize, t: f64, img: Image) -> Result<(), FramesError> {
        self.jobs
            .send((k, t, img))
            .map_err(|_| FramesError::WritersStopped)
    }

    /// Closes the queue, waits for the writers and returns the kept PNGs (index, time,
    /// bytes), or the first error: `render`'s (the render loop's outcome) before the
    /// writers'. With no writers, `render`'s outcome and no PNGs.
    pub fn finish(
        writers: Option<Self>,
        render: Result<(), FramesError>,
    ) -> Result<Vec<(usize, f64, Vec<u8>)>, FramesError> {
        let mut first_error = render.err();
        let mut pngs = Vec::new();
        if let Some(Self { jobs, written }) = writers {
            drop(jobs);
            for r in written {
                match r {
                    Ok((k, t, Some(png))) => pngs.push((k, t, png)),
                    Ok(_) => {}
                    Err(e) => {
                        first_error.get_or_insert(e);
                    }
                }
            }
        }
        match first_error {
            Some(e) => Err(e),
            None => Ok(pngs),
        }
    }
}

/// Encodes frames until the queue closes (or nobody listens for the results).
fn png_worker(
    rx: &Mutex<mpsc::Receiver<Job>>,
    tx: &mpsc::Sender<Written>,
    dir: Option<&Path>,
    keep_png: bool,
) {
    loop {
        let job = match rx.lock() {
            Ok(guard) => guard.recv(),
            Err(_) => return,
        };
        let Ok((k, t, img)) = job else { return };
        let out = img.encode_png().map_err(FramesError::from).and_then(|png| {
            if let Some(dir) = dir {
                let path = dir.join(format!("frame_{k:06}.png"));
                std::fs::write(&path, &png)
                    .map_err(|source| FramesError::WriteFrame { path, source })?;
            }
            Ok((k, t, keep_png.then_some(png)))
        });
        if tx.send(out).is_err() {
            return;
        }
    }
}

/// The contact sheet's frames among `n` rendered ones: every ⌊n / `sheet_frames`⌋-th from
/// the first (every one when there are fewer than two per tile), at most `sheet_frames`.
pub(super) fn sheet_picks(n: usize, sheet_frames: usize) -> Vec<usize> {
    let every = (n / sheet_frames.max(1)).max(1);
    (0..n).step_by(every).take(sheet_frames).collect()
}

/// The contact sheet: its frames, downscaled to at most about 480 px wide as they come, tiled
/// at the end.
pub(super) struct ContactSheet {
    path: PathBuf,
    /// Indices (among the rendered frames, ascending) of the frames to tile.
    picks: Vec<usize>,
    frames: Vec<(f64, Image)>,
}

impl ContactSheet {
    /// A sheet written to `path` of the frames at `picks`.
    pub fn new(path: PathBuf, picks: Vec<usize>) -> Self {
        Self {
            path,
            picks,
            frames: Vec::new(),
        }
    }

    /// Keeps frame `k` if it is one of the sheet's.
    pub fn offer(&mut self, k: usize, t: f64, img: &Image) {
        if self.picks.binary_search(&k).is_ok() {
            self.frames
                .push((t, img.downscale((img.width / 480).max(1))));
        }
    }

    /// Tiles the kept frames (at most 1920 px wide) and writes the sheet.
    pub fn finish(self) -> Result<(), FramesError> {
        contact_sheet(&self.frames, 1920)?.save_png(&self.path)?;
        Ok(())
    }
}

/// The sinks in the render loop's thread (the video and the contact sheet) and the progress
/// bar; the PNG writers come with each frame (they live on the loop's thread scope).
pub(super) struct FrameSinks {
    video: Option<VideoWriter>,
    sheet: Option<ContactSheet>,
    progress: indicatif::ProgressBar,
    delivered: usize,
}

impl FrameSinks {
    /// Starts ffmpeg when a video is asked, for `frames` frames of `width`×`height`;
    /// `sheet_picks` are the contact sheet's among them.
    pub fn open(
        o: &FramesOptions,
        frames: usize,
        sheet_picks: Vec<usize>,
        (width, height): (u32, u32),
    ) -> Result<Self, FramesError> {
        let video = match &o.video {
            Some(p) => Some(VideoWriter::create(p, width, height, o.fps)?),
            None => None,
        };
        let sheet = o
            .contact_sheet
            .clone()
            .map(|path| ContactSheet::new(path, sheet_picks));
        Ok(Self {
            video,
            sheet,
            progress: progress_bar(o.progress, frames),
            delivered: 0,
        })
    }

    /// The next frame, to every sink.
    pub fn deliver(
        &mut self,
        t: f64,
        img: Image,
        pngs: Option<&PngWriters>,
    ) -> Result<(), FramesError> {
        let k = self.delivered;
        self.delivered += 1;
        if let Some(v) = self.video.as_mut() {
            v.push(&img)?;
        }
        if let Some(sheet) = self.sheet.as_mut() {
            sheet.offer(k, t, &img);
        }
        if let Some(pngs) = pngs {
            pngs.send(k, t, img)?;
        }
        self.progress.inc(1);
        Ok(())
    }

    /// After the render loop (and the PNG writers, whose outcome is `pngs`): clears the
    /// progress bar, then finishes the video and writes the contact sheet. Returns the kept
    /// PNGs in frame order.
    pub fn finish(
        mut self,
        pngs: Result<Vec<(usize, f64, Vec<u8>)>, FramesError>,
    ) -> Result<Vec<TimedPng>, FramesError> {
        self.progress.finish_and_clear();
        let mut pngs = pngs?;
        if let Some(v) = self.video.take() {
            v.finish()?;
        }
        if let Some(sheet) = self.sheet.take() {
            sheet.finish()?;
        }
        pngs.sort_by_key(|p| p.0);
        Ok(pngs.into_iter().map(|(_, t, png)| (t, png)).collect())
    }
}

fn progress_bar(shown: bool, frames: usize) -> indicatif::ProgressBar {
    let progress = if shown {
        indicatif::ProgressBar::new(frames as u64)
    } else {
        indicatif::ProgressBar::hidden()
    };
    progress.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg} [{bar:40}] {pos}/{len} frames, {per_sec}, eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    progress.set_message("rendering");
    progress
}

/// Writes a copy of `rec` with `pngs` on `/camera/image` to `out`: beside it first, then
/// moved over it, so `out` may be the recording itself.
pub(super) fn images_into_copy(
    rec: &Recording,
    out: &Path,
    pngs: &[TimedPng],
) -> Result<(), FramesError> {
    let tmp = out.with_extension("mcap.partial");
    record::rewrite_with_images(rec, &tmp, pngs)?;
    std::fs::rename(&tmp, out).map_err(|source| FramesError::MoveIntoPlace {
        path: out.to_path_buf(),
        from: tmp.clone(),
        source,
    })
}

/// Makes `dir` and checks that files can be written in it.
pub(super) fn output_dir(dir: &Path) -> Result<(), FramesError> {
    let fail = |source| FramesError::FramesDir {
        path: dir.to_path_buf(),
        source,
    };
    std::fs::create_dir_all(dir).map_err(fail)?;
    let probe = dir.join(".glovetwin-write-probe");
    std::fs::write(&probe, b"").map_err(fail)?;
    let _ = std::fs::remove_file(probe);
    Ok(())
}

/// Makes the directory `path` goes in.
pub(super) fn output_file(path: &Path) -> Result<(), FramesError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| FramesError::OutputDir {
            path: path.to_path_buf(),
            source,
        })?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sheet_picks_spread_over_the_frames() {
        assert_eq!(
            sheet_picks(210, 12),
            (0..12).map(|k| 17 * k).collect::<Vec<_>>()
        );
        assert_eq!(sheet_picks(5, 12), vec![0, 1, 2, 3, 4]);
        assert_eq!(
            sheet_picks(24, 12),
            (0..12).map(|k| 2 * k).collect::<Vec<_>>()
        );
        assert!(sheet_picks(10, 0).is_empty());
        assert!(sheet_picks(0, 12).is_empty());
    }
}
