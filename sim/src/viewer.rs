//! `spinal view`: MuJoCo's interactive viewer (mujoco-rs's passive viewer, cargo feature
//! `viewer`) on the rendering copy of a scene ([`crate::render::rendering_model`]), shown the
//! poses of a simulation that runs elsewhere. The window needs the process's main thread (its
//! event loop must live there) and a display; the simulation runs on another thread and hands
//! over its latest pose, so the picture never slows the physics and closing the window ends
//! the run.

use mujoco_rs::prelude::{MjData, MjModel};
use mujoco_rs::viewer::MjViewer;

/// A window on a scene.
pub struct LiveView {
    viewer: MjViewer,
    data: MjData<Box<MjModel>>,
    frames: u64,
}

/// Why there is no window, before trying one: no display to open it on.
pub fn no_display() -> Option<String> {
    let set = |v: &str| std::env::var_os(v).is_some_and(|x| !x.is_empty());
    (!set("DISPLAY") && !set("WAYLAND_DISPLAY")).then(|| {
        "there is no display (neither DISPLAY nor WAYLAND_DISPLAY is set): `spinal view` opens \
         a window. On a machine without one, film the run instead: `spinal sim ... --video \
         walk.mp4`"
            .to_string()
    })
}

impl LiveView {
    /// Opens the window on `scene` (the simulation's MJCF), following the body `torso`. Must
    /// be called on the main thread.
    pub fn open(scene: &str, torso: &str, title: &str) -> Result<LiveView, String> {
        if let Some(why) = no_display() {
            return Err(why);
        }
        let (mut model, torso_body) = crate::render::rendering_model(scene, torso)?;
        // The viewer's free camera looks at the model's centre: the robot's start, here.
        model.stat_mut().center = crate::render::body_start(&model, torso_body);
        let viewer = MjViewer::builder()
            .window_name(title.to_string())
            .build_passive(&model)
            .map_err(|e| format!("cannot open the viewer window: {e}"))?;
        let data = MjData::try_new(Box::new(model)).map_err(|e| format!("MuJoCo: {e}"))?;
        Ok(LiveView {
            viewer,
            data,
            frames: 0,
        })
    }

    /// Whether the window is still open (closed by the user: Ctrl+Q or the window's button).
    pub fn running(&self) -> bool {
        self.viewer.running()
    }

    /// Frames drawn so far.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Draws the scene in the pose `qpos` at time `t` and handles the window's events.
    pub fn show(&mut self, qpos: &[f64], t: f64) -> Result<(), String> {
        if qpos.len() == self.data.qpos().len() {
            self.data.qpos_mut().copy_from_slice(qpos);
            self.data.set_time(t);
            self.data.kinematics();
            self.data.com_pos();
            self.data.camlight();
        }
        self.viewer.sync_data(&mut self.data);
        self.viewer
            .render()
            .map_err(|e| format!("the viewer: {e}"))?;
        self.frames += 1;
        Ok(())
    }
}
