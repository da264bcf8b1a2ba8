//! `spinal sim --video`: a clip of a run, rendered while it runs (cargo feature `render`).
//!
//! A [`VideoRecorder`] takes frames in lockstep with the simulation: after each tick it is shown
//! the body, and when a frame is due (every `1/fps` s of simulated time from `from_s`) it hands
//! the pose to a thread of its own, which renders it ([`crate::render::SceneRenderer`], its own
//! copy of the scene), draws the overlay strip and encodes it. The simulation never waits for a
//! picture except when the thread is two frames behind. A GIF is encoded here (one global
//! palette, from the first frame); an MP4 by `ffmpeg`, fed raw RGB. The thread is supervised as
//! the physics is ([`crate::physics_thread`]): a MuJoCo error while rendering ends the video with
//! MuJoCo's message, not the process.

use std::io::Write;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, SyncSender, sync_channel};

use crate::body::BodySample;
use crate::render::{CameraSpec, SceneRenderer};

/// What to film.
#[derive(Clone, Debug)]
pub struct VideoSpec {
    /// `.gif` or `.mp4`.
    pub path: PathBuf,
    pub width: u32,
    pub height: u32,
    /// Frames per second of simulated time (`None`: 25 for a GIF, 30 for an MP4).
    pub fps: Option<f64>,
    pub camera: CameraSpec,
    /// The clip's start and end (s of simulated time; end `None`: the run's end).
    pub from_s: f64,
    pub to_s: Option<f64>,
    /// The strip along the bottom: time, and per foot whether it touches the ground.
    pub overlay: bool,
}

impl VideoSpec {
    /// A clip of the whole run at the default size (480x360) and rate.
    pub fn new(path: impl Into<PathBuf>) -> VideoSpec {
        VideoSpec {
            path: path.into(),
            width: 480,
            height: 360,
            fps: None,
            camera: CameraSpec::Track,
            from_s: 0.0,
            to_s: None,
            overlay: true,
        }
    }

    pub fn format(&self) -> Result<Format, String> {
        match self.path.extension().and_then(|e| e.to_str()) {
            Some(e) if e.eq_ignore_ascii_case("gif") => Ok(Format::Gif),
            Some(e) if e.eq_ignore_ascii_case("mp4") => Ok(Format::Mp4),
            _ => Err(format!(
                "`--video {}`: the file must end in .mp4 or .gif",
                self.path.display()
            )),
        }
    }

    /// The frame rate, after the format's default.
    pub fn fps(&self) -> Result<f64, String> {
        let format = self.format()?;
        let fps = self.fps.unwrap_or(match format {
            Format::Gif => 25.0,
            Format::Mp4 => 30.0,
        });
        if !(fps.is_finite() && fps > 0.0 && fps <= 240.0) {
            return Err(format!("`--fps {fps}`: a frame rate must be in 0..240"));
        }
        if format == Format::Gif && (100.0 / fps).fract() != 0.0 {
            return Err(format!(
                "`--fps {fps}` for a GIF: a GIF's frame delay is a whole number of hundredths \
                 of a second, so the rate must divide 100 (10, 20, 25, 50)"
            ));
        }
        Ok(fps)
    }

    /// Everything about the clip that can be wrong before a frame is taken.
    pub fn check(&self) -> Result<(), String> {
        let format = self.format()?;
        self.fps()?;
        if format == Format::Mp4 && (self.width % 2 == 1 || self.height % 2 == 1) {
            return Err(format!(
                "`--video-size {}x{}` for an MP4: both sides must be even (H.264 in yuv420p)",
                self.width, self.height
            ));
        }
        if !(self.from_s.is_finite() && self.from_s >= 0.0) {
            return Err(format!("`--video-from {}`: a time >= 0 (s)", self.from_s));
        }
        if let Some(to) = self.to_s
            && !(to.is_finite() && to > self.from_s)
        {
            return Err(format!(
                "`--video-to {to}`: a time after `--video-from` ({} s)",
                self.from_s
            ));
        }
        Ok(())
    }
}

/// `WxH`, e.g. `480x360`.
pub fn parse_size(s: &str) -> Result<(u32, u32), String> {
    let bad = || format!("`--video-size {s}`: expected WIDTHxHEIGHT in pixels, e.g. 480x360");
    let (w, h) = s.split_once(['x', 'X']).ok_or_else(bad)?;
    let w: u32 = w.trim().parse().map_err(|_| bad())?;
    let h: u32 = h.trim().parse().map_err(|_| bad())?;
    if w < 16 || h < 16 || w > crate::render::MAX_SIDE || h > crate::render::MAX_SIDE {
        return Err(format!(
            "`--video-size {s}`: each side must be 16..{} pixels (the offscreen buffer Spinal \
             allocates)",
            crate::render::MAX_SIDE
        ));
    }
    Ok((w, h))
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Format {
    Gif,
    Mp4,
}

/// What a finished clip is.
#[derive(Clone, Debug)]
pub struct VideoSummary {
    pub path: PathBuf,
    pub frames: u64,
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    pub bytes: u64,
    /// Thread time spent rendering and encoding (s).
    pub render_s: f64,
    pub encode_s: f64,
}

impl std::fmt::Display for VideoSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{}: {} frames of {}x{} at {} fps, {:.2} MB (rendering {:.1} ms and encoding {:.1} ms a frame)",
            self.path.display(),
            self.frames,
            self.width,
            self.height,
            self.fps,
            self.bytes as f64 / 1e6,
            1e3 * self.render_s / self.frames.max(1) as f64,
            1e3 * self.encode_s / self.frames.max(1) as f64,
        )
    }
}

struct FrameMsg {
    qpos: Vec<f64>,
    t: f64,
    contact: Vec<bool>,
}

/// Films one run.
pub struct VideoRecorder {
    frames: Option<SyncSender<FrameMsg>>,
    done: Receiver<Result<VideoSummary, String>>,
    fps: f64,
    from_s: f64,
    to_s: Option<f64>,
    /// Index of the next frame due.
    next: u64,
    /// Set when the thread has stopped early (its error comes with [`finish`](Self::finish)).
    stopped: bool,
}

impl VideoRecorder {
    /// Opens the renderer and the output for `spec` before the run starts, so that a missing
    /// EGL or ffmpeg, a bad size or an unknown camera is an error before any physics is done.
    /// `scene` is the simulation's MJCF; `feet` name the overlay's contact bars.
    pub fn start(
        scene: &str,
        torso: &str,
        feet: &[String],
        spec: &VideoSpec,
    ) -> Result<VideoRecorder, String> {
        spec.check()?;
        let fps = spec.fps()?;
        let format = spec.format()?;
        let (ready_tx, ready_rx) = sync_channel::<Result<(), String>>(1);
        let (frames_tx, frames_rx) = sync_channel::<FrameMsg>(2);
        let (done_tx, done_rx) = sync_channel::<Result<VideoSummary, String>>(1);
        let (from_s, to_s) = (spec.from_s, spec.to_s);
        let (scene, torso, feet, spec) = (
            scene.to_string(),
            torso.to_string(),
            feet.to_vec(),
            spec.clone(),
        );
        let tell_ready = ready_tx.clone();
        let tell_done = done_tx.clone();
        std::thread::Builder::new()
            .name("spinal-video".into())
            .spawn(move || {
                crate::physics_thread::supervise_this_thread(Box::new(move |m| {
                    let why = format!("MuJoCo stopped the rendering: {m}");
                    let _ = tell_ready.try_send(Err(why.clone()));
                    let _ = tell_done.try_send(Err(why));
                }));
                let mut film = match Film::open(&scene, &torso, feet, &spec, format, fps) {
                    Ok(f) => {
                        let _ = ready_tx.send(Ok(()));
                        f
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return;
                    }
                };
                let mut failed = None;
                for msg in frames_rx {
                    if let Err(e) = film.add(&msg) {
                        failed = Some(e);
                        break;
                    }
                }
                let _ = done_tx.send(match failed {
                    Some(e) => Err(e),
                    None => film.finish(),
                });
            })
            .map_err(|e| format!("cannot start the video thread: {e}"))?;
        match ready_rx.recv() {
            Ok(Ok(())) => {}
            Ok(Err(e)) => return Err(e),
            Err(_) => return Err("the video thread ended before it started (a bug)".into()),
        }
        Ok(VideoRecorder {
            frames: Some(frames_tx),
            done: done_rx,
            fps,
            from_s,
            to_s,
            next: 0,
            stopped: false,
        })
    }

    /// Shown the body after every tick: hands over the frames that are due by now.
    pub fn observe(&mut self, body: &BodySample) {
        if self.stopped {
            return;
        }
        loop {
            let due = self.from_s + self.next as f64 / self.fps;
            // Half a microsecond of slack: tick times are sums of the physics step.
            if due > body.t + 5e-7 || self.to_s.is_some_and(|to| due >= to - 5e-7) {
                return;
            }
            let msg = FrameMsg {
                qpos: body.qpos.clone(),
                t: body.t,
                contact: body.contact.clone(),
            };
            let sent = self.frames.as_ref().is_some_and(|f| f.send(msg).is_ok());
            if !sent {
                self.stopped = true;
                return;
            }
            self.next += 1;
        }
    }

    /// Ends the clip after the run's last tick at `end_s`: the frames due before the end are
    /// all there.
    pub fn finish(mut self) -> Result<VideoSummary, String> {
        drop(self.frames.take());
        match self.done.recv() {
            Ok(r) => r,
            Err(_) => Err("the video thread ended without a word (a bug)".into()),
        }
    }
}

/// The renderer and the encoder, on the video thread.
struct Film {
    renderer: SceneRenderer,
    encoder: Encoder,
    feet: Vec<String>,
    overlay: bool,
    rgb: Vec<u8>,
    summary: VideoSummary,
}

impl Film {
    fn open(
        scene: &str,
        torso: &str,
        feet: Vec<String>,
        spec: &VideoSpec,
        format: Format,
        fps: f64,
    ) -> Result<Film, String> {
        let renderer = SceneRenderer::new(scene, torso, spec.width, spec.height, &spec.camera)?;
        let encoder = match format {
            Format::Gif => Encoder::Gif(Box::new(GifOut::create(spec, fps)?)),
            Format::Mp4 => Encoder::Mp4(Mp4Out::start(spec, fps)?),
        };
        Ok(Film {
            renderer,
            encoder,
            feet,
            overlay: spec.overlay,
            rgb: Vec::new(),
            summary: VideoSummary {
                path: spec.path.clone(),
                frames: 0,
                width: spec.width,
                height: spec.height,
                fps,
                bytes: 0,
                render_s: 0.0,
                encode_s: 0.0,
            },
        })
    }

    fn add(&mut self, msg: &FrameMsg) -> Result<(), String> {
        let start = std::time::Instant::now();
        let pixels = self.renderer.frame(&msg.qpos, msg.t)?;
        self.rgb.clear();
        self.rgb.extend_from_slice(pixels);
        if self.overlay {
            let (w, h) = self.renderer.size();
            crate::overlay::strip(&mut self.rgb, w, h, msg.t, &self.feet, &msg.contact);
        }
        let drawn = std::time::Instant::now();
        self.encoder.frame(&self.rgb)?;
        self.summary.render_s += (drawn - start).as_secs_f64();
        self.summary.encode_s += drawn.elapsed().as_secs_f64();
        self.summary.frames += 1;
        Ok(())
    }

    fn finish(mut self) -> Result<VideoSummary, String> {
        let start = std::time::Instant::now();
        self.encoder.finish()?;
        self.summary.encode_s += start.elapsed().as_secs_f64();
        self.summary.bytes = std::fs::metadata(&self.summary.path)
            .map(|m| m.len())
            .map_err(|e| format!("`{}`: {e}", self.summary.path.display()))?;
        Ok(self.summary)
    }
}

enum Encoder {
    Gif(Box<GifOut>),
    Mp4(Mp4Out),
}

impl Encoder {
    fn frame(&mut self, rgb: &[u8]) -> Result<(), String> {
        match self {
            Encoder::Gif(g) => g.frame(rgb),
            Encoder::Mp4(m) => m.frame(rgb),
        }
    }

    fn finish(self) -> Result<(), String> {
        match self {
            Encoder::Gif(g) => g.finish(),
            Encoder::Mp4(m) => m.finish(),
        }
    }
}

/// A GIF with one global palette, learnt from the first frame (NeuQuant); every pixel is then
/// mapped through a table of 15-bit colours.
struct GifOut {
    path: PathBuf,
    width: u16,
    height: u16,
    delay: u16,
    file: Option<std::io::BufWriter<std::fs::File>>,
    encoder: Option<gif::Encoder<std::io::BufWriter<std::fs::File>>>,
    quant: Option<color_quant::NeuQuant>,
    /// Palette index per 15-bit colour (`u16::MAX`: not looked up yet).
    table: Vec<u16>,
    indices: Vec<u8>,
}

impl GifOut {
    fn create(spec: &VideoSpec, fps: f64) -> Result<GifOut, String> {
        let file = std::fs::File::create(&spec.path)
            .map_err(|e| format!("`--video {}`: {e}", spec.path.display()))?;
        let side =
            |v: u32| u16::try_from(v).map_err(|_| "a GIF's sides are at most 65535".to_string());
        Ok(GifOut {
            path: spec.path.clone(),
            width: side(spec.width)?,
            height: side(spec.height)?,
            delay: (100.0 / fps).round() as u16,
            file: Some(std::io::BufWriter::new(file)),
            encoder: None,
            quant: None,
            table: vec![u16::MAX; 1 << 15],
            indices: Vec::new(),
        })
    }

    fn frame(&mut self, rgb: &[u8]) -> Result<(), String> {
        let io = |e: gif::EncodingError| format!("`{}`: {e}", self.path.display());
        if self.encoder.is_none() {
            let mut rgba =
                Vec::with_capacity(rgb.len() / 3 * 4 + 4 * crate::overlay::COLOURS.len());
            for p in rgb.chunks_exact(3) {
                rgba.extend_from_slice(&[p[0], p[1], p[2], 255]);
            }
            // The overlay's colours, whether or not this frame shows them all.
            for c in crate::overlay::COLOURS {
                for _ in 0..64 {
                    rgba.extend_from_slice(&[c[0], c[1], c[2], 255]);
                }
            }
            let quant = color_quant::NeuQuant::new(10, 256, &rgba);
            let palette = quant.color_map_rgb();
            let file = self
                .file
                .take()
                .expect("the file is open until the first frame");
            let mut enc = gif::Encoder::new(file, self.width, self.height, &palette).map_err(io)?;
            enc.set_repeat(gif::Repeat::Infinite).map_err(io)?;
            self.encoder = Some(enc);
            self.quant = Some(quant);
        }
        let quant = self.quant.as_ref().expect("set with the encoder");
        self.indices.clear();
        for p in rgb.chunks_exact(3) {
            let key =
                ((p[0] as usize >> 3) << 10) | ((p[1] as usize >> 3) << 5) | (p[2] as usize >> 3);
            let mut i = self.table[key];
            if i == u16::MAX {
                // The centre of the 15-bit cell.
                let c = |v: u8| (v & 0xf8) | 0x04;
                i = quant.index_of(&[c(p[0]), c(p[1]), c(p[2]), 255]) as u16;
                self.table[key] = i;
            }
            self.indices.push(i as u8);
        }
        let frame = gif::Frame {
            width: self.width,
            height: self.height,
            delay: self.delay,
            buffer: std::borrow::Cow::Borrowed(&self.indices),
            ..gif::Frame::default()
        };
        let enc = self.encoder.as_mut().expect("made above");
        enc.write_frame(&frame)
            .map_err(|e| format!("`{}`: {e}", self.path.display()))
    }

    fn finish(self) -> Result<(), String> {
        let path = self.path.display().to_string();
        match self.encoder {
            Some(enc) => {
                let mut w = enc.into_inner().map_err(|e| format!("`{path}`: {e}"))?;
                w.flush().map_err(|e| format!("`{path}`: {e}"))
            }
            None => Err(format!(
                "`{path}`: no frame was due (the clip starts after the run ends?)"
            )),
        }
    }
}

/// An MP4 (H.264) by `ffmpeg`, fed raw RGB frames on its standard input.
struct Mp4Out {
    path: PathBuf,
    child: std::process::Child,
    stdin: Option<std::process::ChildStdin>,
    frames: u64,
}

impl Mp4Out {
    fn start(spec: &VideoSpec, fps: f64) -> Result<Mp4Out, String> {
        let mut child = std::process::Command::new("ffmpeg")
            .args(["-hide_banner", "-loglevel", "error", "-y", "-f", "rawvideo"])
            .args(["-pix_fmt", "rgb24", "-s"])
            .arg(format!("{}x{}", spec.width, spec.height))
            .arg("-framerate")
            .arg(format!("{fps}"))
            .args(["-i", "-", "-an", "-c:v", "libx264", "-preset", "veryfast"])
            .args(["-pix_fmt", "yuv420p", "-movflags", "+faststart"])
            .arg(&spec.path)
            .stdin(std::process::Stdio::piped())
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .map_err(|e| {
                if e.kind() == std::io::ErrorKind::NotFound {
                    "an MP4 is encoded by ffmpeg, which is not on PATH: install it (Debian or \
                     Ubuntu: `apt-get install ffmpeg`; scripts/setup.sh does), or write a .gif, \
                     which needs nothing"
                        .to_string()
                } else {
                    format!("cannot start ffmpeg: {e}")
                }
            })?;
        let stdin = child.stdin.take();
        Ok(Mp4Out {
            path: spec.path.clone(),
            child,
            stdin,
            frames: 0,
        })
    }

    fn frame(&mut self, rgb: &[u8]) -> Result<(), String> {
        let Some(stdin) = self.stdin.as_mut() else {
            return Err("ffmpeg's input is closed".into());
        };
        if stdin.write_all(rgb).is_err() {
            // ffmpeg stopped: its message says why.
            drop(self.stdin.take());
            return Err(self.ffmpeg_said());
        }
        self.frames += 1;
        Ok(())
    }

    fn ffmpeg_said(&mut self) -> String {
        let mut said = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            use std::io::Read as _;
            let _ = e.read_to_string(&mut said);
        }
        let status = self.child.wait().map(|s| s.to_string()).unwrap_or_default();
        format!(
            "ffmpeg could not write `{}` ({status}): {}",
            self.path.display(),
            said.trim()
        )
    }

    fn finish(mut self) -> Result<(), String> {
        drop(self.stdin.take());
        let mut said = String::new();
        if let Some(mut e) = self.child.stderr.take() {
            use std::io::Read as _;
            let _ = e.read_to_string(&mut said);
        }
        let status = self
            .child
            .wait()
            .map_err(|e| format!("waiting for ffmpeg: {e}"))?;
        if !status.success() {
            return Err(format!(
                "ffmpeg could not write `{}` ({status}): {}",
                self.path.display(),
                said.trim()
            ));
        }
        if self.frames == 0 {
            return Err(format!(
                "`{}`: no frame was due (the clip starts after the run ends?)",
                self.path.display()
            ));
        }
        Ok(())
    }
}
