//! Pictures of a simulated robot, rendered headless (cargo feature `render`).
//!
//! A [`SceneRenderer`] compiles its own copy of the scene, with fixes that matter only to the
//! picture (a sky, shadows and smoothing that a software renderer can afford, an offscreen buffer
//! of the frame's size, a scene extent that keeps the shadow map sharp), and draws it in the pose
//! it is given: the positions (`qpos`) of the simulation being watched. The simulation's own
//! model is never touched, so a run with pictures is the run without them, bit for bit.
//!
//! Rendering is MuJoCo's (OpenGL through EGL: Mesa's software renderer on a machine without a
//! GPU, through `libegl1 libegl-mesa0 libgl1-mesa-dri` on Debian; no display, no Xvfb).

use mujoco_rs::mujoco_c::{
    _mjtGeomBase as MjtGeom, _mjtObjBase as MjtObj, mjtCamLight, mjtCamera, mjtSameFrame,
};
use mujoco_rs::prelude::{MjData, MjModel};
use mujoco_rs::renderer::{MjRenderer, RendererError};
use mujoco_rs::wrappers::mj_visualization::MjvCamera;

/// The largest frame (each side, pixels): the offscreen buffer the renderer allocates.
pub const MAX_SIDE: u32 = 3840;

/// Where the picture is taken from.
#[derive(Clone, Debug, PartialEq)]
pub enum CameraSpec {
    /// Follows the robot's torso, from the side and a little ahead (the default).
    Track,
    /// Stands still beside the start, looking across the direction of travel.
    Side,
    /// Follows the torso from above.
    Top,
    /// A camera of the model, by name.
    Named(String),
}

impl std::str::FromStr for CameraSpec {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        Ok(match s.trim() {
            "track" => CameraSpec::Track,
            "side" => CameraSpec::Side,
            "top" => CameraSpec::Top,
            "" => return Err("a camera: `track`, `side`, `top` or a camera of the model".into()),
            name => CameraSpec::Named(name.to_string()),
        })
    }
}

/// The packages that give a Debian or Ubuntu machine headless OpenGL.
pub const EGL_PACKAGES: &str = "libegl1 libegl-mesa0 libgl1-mesa-dri";

/// Draws one scene in given poses.
pub struct SceneRenderer {
    data: MjData<Box<MjModel>>,
    renderer: MjRenderer,
    width: u32,
    height: u32,
}

/// The geom group the robot's visible geoms are drawn in (to hide and show it).
const ROBOT_GROUP: usize = 5;

impl std::fmt::Debug for SceneRenderer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "SceneRenderer({}x{})", self.width, self.height)
    }
}

impl SceneRenderer {
    /// Compiles `scene` (the simulation's MJCF, as [`crate::scene::compose`] made it) for
    /// pictures of `width` x `height` from `camera`, which follows the body `torso`.
    pub fn new(
        scene: &str,
        torso: &str,
        width: u32,
        height: u32,
        camera: &CameraSpec,
    ) -> Result<SceneRenderer, String> {
        if width == 0 || height == 0 || width > MAX_SIDE || height > MAX_SIDE {
            return Err(format!(
                "a frame of {width}x{height} pixels: each side must be 1..{MAX_SIDE} (the \
                 offscreen buffer Spinal allocates)"
            ));
        }
        let (mut model, torso_body) = rendering_model(scene, torso)?;
        {
            let vis = model.vis_mut();
            vis.global.offwidth = width as i32;
            vis.global.offheight = height as i32;
        }
        let cam = camera_of(&model, camera, torso_body)?;
        // The robot's visible geoms (groups 0-2 are drawn by default) into a group of their own.
        let root = model.body_rootid()[torso_body];
        let robot: Vec<usize> = (0..model.ffi().ngeom as usize)
            .filter(|&g| model.body_rootid()[model.geom_bodyid()[g] as usize] == root)
            .filter(|&g| (0..=2).contains(&model.geom_group()[g]))
            .collect();
        for g in robot {
            model.geom_group_mut()[g] = ROBOT_GROUP as i32;
        }
        let model = Box::new(model);
        let data = MjData::try_new(model).map_err(|e| format!("MuJoCo (rendering copy): {e}"))?;
        let mut renderer = MjRenderer::builder()
            .width(width)
            .height(height)
            .camera(cam)
            .build(data.model())
            .map_err(no_renderer)?;
        renderer.opts_mut().geomgroup[ROBOT_GROUP] = 1;
        Ok(SceneRenderer {
            data,
            renderer,
            width,
            height,
        })
    }

    /// The model's start pose (`qpos0`).
    pub fn start_pose(&self) -> Vec<f64> {
        self.data.model().qpos0().to_vec()
    }

    /// Hides the robot or shows it again: the scene as it is without the robot, from the same
    /// camera.
    pub fn show_robot(&mut self, shown: bool) {
        self.renderer.opts_mut().geomgroup[ROBOT_GROUP] = u8::from(shown);
    }

    /// The number of positions a pose has (the model's `nq`).
    pub fn nq(&self) -> usize {
        self.data.qpos().len()
    }

    pub fn size(&self) -> (u32, u32) {
        (self.width, self.height)
    }

    /// The scene with the robot at `qpos` (time `t`), as `height` rows of `width` RGB pixels,
    /// top row first.
    pub fn frame(&mut self, qpos: &[f64], t: f64) -> Result<&[u8], String> {
        if qpos.len() != self.nq() {
            return Err(format!(
                "a pose of {} positions for a model with {}",
                qpos.len(),
                self.nq()
            ));
        }
        self.data.qpos_mut().copy_from_slice(qpos);
        self.data.set_time(t);
        // Positions only: bodies, geoms, then cameras and lights (which can follow bodies).
        self.data.kinematics();
        self.data.com_pos();
        self.data.camlight();
        self.renderer
            .sync_data(&mut self.data)
            .map_err(|e| format!("rendering: {e}"))?;
        self.renderer
            .render()
            .map_err(|e| format!("rendering: {e}"))?;
        self.renderer
            .rgb_flat()
            .ok_or_else(|| "rendering: no RGB buffer".to_string())
    }
}

/// The rendering copy of `scene` (the simulation's MJCF): a sky, a faint grid on the ground,
/// lights that follow the robot, a shadow map a software renderer can afford, planes a hair
/// lower (no z-fighting with boards lying on them), the robot's geoms in a group of their own.
/// Only pictures see it; its physics is never stepped. Returns it with the torso's body id.
pub fn rendering_model(scene: &str, torso: &str) -> Result<(MjModel, usize), String> {
    crate::warnings::install();
    let xml = with_scenery(scene);
    let mut model =
        MjModel::from_xml_string(&xml).map_err(|e| format!("MuJoCo (rendering copy): {e}"))?;
    let torso_body = model
        .name_to_id(MjtObj::mjOBJ_BODY, torso)
        .ok_or_else(|| format!("the model has no body `{torso}` (the robot file's `torso`)"))?;
    {
        let vis = model.vis_mut();
        // MuJoCo's defaults (4096, 4 samples) cost about 70 ms a frame in software.
        vis.quality.shadowsize = 1024;
        vis.quality.offsamples = 0;
        vis.map.znear = 0.01;
    }
    // The floors are planes tens of metres long; an extent that large spreads the shadow
    // map over all of it (blotches near the robot).
    model.stat_mut().extent = 2.0;
    // A shadow map over a small box around the light (which follows the robot): sharper
    // shadows, and none of the dark streaks a large one leaves on the far ground.
    model.vis_mut().map.shadowclip = 0.5;
    // Planes 1 mm lower: a treadmill belt or a board lying on the floor would share its
    // surface and flicker (z-fighting). The geom's frame is then no longer its body's, so
    // MuJoCo must compute it (`geom_sameframe`). Only this copy's pictures see it.
    let planes: Vec<usize> = (0..model.ffi().ngeom as usize)
        .filter(|&g| model.geom_type()[g] == MjtGeom::mjGEOM_PLANE)
        .collect();
    for g in planes {
        model.geom_pos_mut()[g][2] -= 0.001;
        model.geom_sameframe_mut()[g] = mjtSameFrame::mjSAMEFRAME_NONE;
    }
    // Lights follow the robot (the centre of mass of everything that moves), so that its
    // shadow stays inside the shadow map however far it walks.
    for mode in model.light_mode_mut() {
        if *mode == mjtCamLight::mjCAMLIGHT_FIXED {
            *mode = mjtCamLight::mjCAMLIGHT_TRACKCOM;
        }
    }
    Ok((model, torso_body))
}

/// Why no renderer could be made, with what to install.
fn no_renderer(e: RendererError) -> String {
    match e {
        RendererError::GlutinError(g) => format!(
            "cannot render: no working offscreen OpenGL (EGL) on this machine ({g}). On Debian \
             or Ubuntu install {EGL_PACKAGES} (scripts/setup.sh does); no display or GPU is \
             needed"
        ),
        other => format!("cannot render: {other}"),
    }
}

/// The scene with a sky (MuJoCo draws none by default: a black sky) and a faint grid on every
/// plane or heightfield without a material of its own, so that a tracking camera shows the
/// ground moving by. Only the picture changes: materials and skyboxes do not touch the physics.
fn with_scenery(scene: &str) -> String {
    let mut assets = String::from("<asset>");
    if !scene.contains("\"skybox\"") {
        assets.push_str(
            "<texture name=\"spinal_sky\" type=\"skybox\" builtin=\"gradient\" \
             rgb1=\"0.62 0.74 0.86\" rgb2=\"0.16 0.2 0.28\" width=\"256\" height=\"256\"/>",
        );
    }
    assets.push_str(
        "<texture name=\"spinal_grid\" type=\"2d\" builtin=\"checker\" rgb1=\"1 1 1\" \
         rgb2=\"0.86 0.86 0.86\" width=\"256\" height=\"256\"/>\
         <material name=\"spinal_ground\" texture=\"spinal_grid\" texrepeat=\"4 4\" \
         texuniform=\"true\"/></asset>",
    );
    let mut out = String::with_capacity(scene.len() + assets.len() + 256);
    let mut rest = scene;
    while let Some(i) = rest.find("<geom") {
        let Some(j) = rest[i..].find('>') else { break };
        let tag = &rest[i..i + j];
        out.push_str(&rest[..i]);
        let ground = tag.contains("type=\"plane\"") || tag.contains("type=\"hfield\"");
        if ground && !tag.contains("material=") {
            out.push_str("<geom material=\"spinal_ground\"");
            out.push_str(&tag[5..]);
        } else {
            out.push_str(tag);
        }
        rest = &rest[i + j..];
    }
    out.push_str(rest);
    if let Some(at) = out
        .find("<mujoco")
        .and_then(|i| out[i..].find('>').map(|j| i + j + 1))
    {
        out.insert_str(at, &assets);
    }
    out
}

/// The camera for `spec`: distances from the robot's size at its start pose.
fn camera_of(model: &MjModel, spec: &CameraSpec, torso: usize) -> Result<MjvCamera, String> {
    let size = robot_size(model, torso);
    let mut cam = MjvCamera::new_tracking(torso);
    cam.distance = 3.2 * size;
    cam.azimuth = 120.0;
    cam.elevation = -18.0;
    match spec {
        CameraSpec::Track => {}
        CameraSpec::Top => {
            cam.distance = 3.5 * size;
            cam.azimuth = 90.0;
            cam.elevation = -89.0;
        }
        CameraSpec::Side => {
            cam.type_ = mjtCamera::mjCAMERA_FREE as i32;
            cam.trackbodyid = -1;
            cam.distance = 4.5 * size;
            cam.azimuth = 90.0;
            cam.elevation = -14.0;
            // In front of the start, so a walk crosses the picture.
            let start = body_start(model, torso);
            cam.lookat = [start[0] + 1.5 * size, start[1], start[2]];
        }
        CameraSpec::Named(name) => {
            let id = model
                .name_to_id(MjtObj::mjOBJ_CAMERA, name)
                .ok_or_else(|| {
                    let mut names: Vec<String> = (0..model.ffi().ncam as usize)
                        .filter_map(|i| model.id_to_name(MjtObj::mjOBJ_CAMERA, i))
                        .map(|n| format!("`{n}`"))
                        .collect();
                    names.sort();
                    format!(
                        "no camera `{name}`: the cameras are `track`, `side`, `top`{}{}",
                        if names.is_empty() {
                            ""
                        } else {
                            " and the model's "
                        },
                        names.join(", ")
                    )
                })?;
            cam = MjvCamera::new_fixed(id);
        }
    }
    Ok(cam)
}

/// The torso's position at the model's start pose.
pub(crate) fn body_start(model: &MjModel, torso: usize) -> [f64; 3] {
    let mut d = MjData::new(model);
    d.kinematics();
    d.xpos()[torso]
}

/// About how far the robot reaches from its torso (m): the farthest of its geoms (centre plus
/// bounding radius) at the start pose; at least 0.1 m.
fn robot_size(model: &MjModel, torso: usize) -> f64 {
    let mut d = MjData::new(model);
    d.kinematics();
    let root = model.body_rootid()[torso];
    let centre = d.xpos()[torso];
    let mut reach: f64 = 0.1;
    for g in 0..model.ffi().ngeom as usize {
        let b = model.geom_bodyid()[g] as usize;
        if model.body_rootid()[b] != root {
            continue;
        }
        let p = d.geom_xpos()[g];
        let r = model.geom_rbound()[g];
        let dist =
            ((p[0] - centre[0]).powi(2) + (p[1] - centre[1]).powi(2) + (p[2] - centre[2]).powi(2))
                .sqrt();
        reach = reach.max(dist + r);
    }
    reach
}
