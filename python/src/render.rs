//! Pictures of a simulated robot from Python: [`Renderer`] draws a robot file's scene in a given
//! pose (`qpos`, which every `SimSession` observation carries) as a `(height, width, 3)` uint8
//! array, as Gymnasium's MuJoCo environments return frames. It renders headless (EGL; no
//! display), on the thread that made it: its OpenGL context lives there.

use numpy::{PyArray1, PyArray3, PyArrayMethods, PyReadonlyArray1};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use spinal_sim::render::{CameraSpec, SceneRenderer};

/// Renderer(robot, terrain=None, width=480, height=360, camera="track", seed=0)
///
/// Draws the robot file's scene on `terrain` (procedural terrains with `seed`, as `--model
/// seed=`) from `camera` (`track`, `side`, `top` or a camera of the model).
#[pyclass(unsendable, module = "spinal")]
pub struct Renderer {
    inner: SceneRenderer,
    width: usize,
    height: usize,
}

#[pymethods]
impl Renderer {
    #[new]
    #[pyo3(signature = (robot, terrain = None, width = 480, height = 360, camera = "track", seed = 0))]
    fn new(
        robot: &str,
        terrain: Option<String>,
        width: u32,
        height: u32,
        camera: &str,
        seed: u64,
    ) -> PyResult<Renderer> {
        let r = spinal_lab::robot_file::read(std::path::Path::new(robot))
            .map_err(PyValueError::new_err)?;
        let terrain = terrain.unwrap_or_else(|| r.terrain.clone());
        let scene = r
            .scene(&terrain, seed)
            .map_err(|e| PyValueError::new_err(format!("{robot}: {e}")))?;
        let camera: CameraSpec = camera.parse().map_err(PyValueError::new_err)?;
        let inner = SceneRenderer::new(&scene, &r.torso, width, height, &camera)
            .map_err(PyRuntimeError::new_err)?;
        Ok(Renderer {
            inner,
            width: width as usize,
            height: height as usize,
        })
    }

    /// The model's start pose (`qpos0`), a pose to draw before any run.
    fn start_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.inner.start_pose())
    }

    /// frame(qpos, t=0.0) -> numpy.ndarray of shape (height, width, 3), dtype uint8
    #[pyo3(signature = (qpos, t = 0.0))]
    fn frame<'py>(
        &mut self,
        py: Python<'py>,
        qpos: PyReadonlyArray1<'py, f64>,
        t: f64,
    ) -> PyResult<Bound<'py, PyArray3<u8>>> {
        let q = qpos.as_slice()?;
        let rgb = self.inner.frame(q, t).map_err(PyValueError::new_err)?;
        PyArray1::from_slice(py, rgb)
            .reshape([self.height, self.width, 3])
            .map_err(|e| PyRuntimeError::new_err(e.to_string()))
    }
}
