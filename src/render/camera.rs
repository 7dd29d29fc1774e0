//! Cameras: a pinhole looking from `eye` at `target`, its projection (wgpu clip space, depth
//! 0..1) and the named presets that frame a scene's workspace.

use nalgebra::{Matrix4, Point3, Vector3};
use serde::{Deserialize, Serialize};

use super::{CameraProblem, RenderError};

/// A perspective camera in the world frame (z up).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Camera {
    /// Where the camera is (world, m).
    pub eye: [f64; 3],
    /// The point it looks at, imaged at the centre (world, m).
    pub target: [f64; 3],
    /// Vertical field of view (degrees).
    pub fov_y_deg: f64,
    /// Near clip plane: distance from the eye (m), > 0; depth 0 there.
    pub near: f64,
    /// Far clip plane (m), > `near`; depth 1 there, nothing beyond is drawn.
    pub far: f64,
}

/// The names `Camera::preset` knows, the default first.
pub const PRESETS: [&str; 4] = ["three-quarter", "front", "side", "top"];

/// What a camera preset frames: an axis-aligned box in the world (m).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Workspace {
    /// The corner with the smallest x, y and z (world, m).
    pub min: [f64; 3],
    /// The corner with the largest x, y and z (world, m).
    pub max: [f64; 3],
}

impl Workspace {
    /// The box's centre (world, m): where the presets look.
    pub fn centre(&self) -> Vector3<f64> {
        Vector3::from_fn(|i, _| 0.5 * (self.min[i] + self.max[i]))
    }

    /// Half the box's diagonal (m): its bounding sphere, which the presets fit into the view.
    pub fn radius(&self) -> f64 {
        0.5 * Vector3::from_fn(|i, _| self.max[i] - self.min[i]).norm()
    }
}

impl Camera {
    /// A named preset framing `workspace`: `three-quarter` (the default: front-left and above),
    /// `front` (facing the arm from ahead of it, +x), `side` (from its right, −y) and `top`.
    pub fn preset(name: &str, workspace: &Workspace) -> Result<Self, RenderError> {
        let direction = match name {
            "three-quarter" | "default" => Vector3::new(0.55, -1.2, 0.75),
            "front" => Vector3::new(1.0, 0.0, 0.25),
            "side" => Vector3::new(0.0, -1.0, 0.25),
            // Not exactly vertical so that "up" on the image stays +x.
            "top" => Vector3::new(-1e-3, 0.0, 1.0),
            _ => {
                return Err(RenderError::UnknownCamera {
                    name: name.to_string(),
                });
            }
        };
        let fov_y_deg: f64 = 40.0;
        let centre = workspace.centre();
        // Far enough that the workspace's bounding sphere fits the narrower (vertical) view.
        let distance = 0.85 * workspace.radius() / (0.5 * fov_y_deg.to_radians()).sin();
        let eye = centre + direction.normalize() * distance;
        Ok(Self {
            eye: eye.into(),
            target: centre.into(),
            fov_y_deg,
            near: (distance * 0.05).max(0.01),
            far: distance * 4.0,
        })
    }

    /// Checks that the camera can make an image: finite, eye ≠ target, 0 < fov < 180°,
    /// 0 < near < far.
    pub fn validate(&self) -> Result<(), RenderError> {
        let bad = |problem| Err(RenderError::Camera(problem));
        let all =
            self.eye
                .iter()
                .chain(&self.target)
                .chain([&self.fov_y_deg, &self.near, &self.far]);
        if !all.into_iter().all(|v| v.is_finite()) {
            return bad(CameraProblem::NotFinite);
        }
        if (Vector3::from(self.eye) - Vector3::from(self.target)).norm() < 1e-9 {
            return bad(CameraProblem::EyeAtTarget);
        }
        if !(self.fov_y_deg > 0.0 && self.fov_y_deg < 179.0) {
            return bad(CameraProblem::FieldOfView);
        }
        if !(self.near > 0.0 && self.far > self.near) {
            return bad(CameraProblem::Planes);
        }
        Ok(())
    }

    /// `view_from_world`: right-handed, looking down −z, with world +z up on the image (or
    /// +x when looking straight down).
    pub fn view_from_world(&self) -> Matrix4<f64> {
        let eye = Point3::from(self.eye);
        let target = Point3::from(self.target);
        let forward = (target - eye).normalize();
        let up = if forward.cross(&Vector3::z()).norm() < 1e-6 {
            Vector3::x()
        } else {
            Vector3::z()
        };
        Matrix4::look_at_rh(&eye, &target, &up)
    }

    /// `clip_from_view` for wgpu (depth 0 at `near`, 1 at `far`).
    pub fn clip_from_view(&self, aspect: f64) -> Matrix4<f64> {
        let f = 1.0 / (0.5 * self.fov_y_deg.to_radians()).tan();
        let (n, far) = (self.near, self.far);
        let mut m = Matrix4::zeros();
        m[(0, 0)] = f / aspect;
        m[(1, 1)] = f;
        m[(2, 2)] = far / (n - far);
        m[(2, 3)] = n * far / (n - far);
        m[(3, 2)] = -1.0;
        m
    }

    /// `clip_from_world` for a `width × height` image (pixels): [`Camera::clip_from_view`] at
    /// that aspect times [`Camera::view_from_world`].
    pub fn clip_from_world(&self, width: u32, height: u32) -> Matrix4<f64> {
        self.clip_from_view(width as f64 / height.max(1) as f64) * self.view_from_world()
    }

    /// Where a world point lands on a `width × height` image, in pixels from the top-left
    /// corner (a pixel's centre is at +0.5); `None` behind the camera.
    pub fn project(&self, point_in_world: [f64; 3], width: u32, height: u32) -> Option<[f64; 2]> {
        let clip =
            self.clip_from_world(width, height) * Point3::from(point_in_world).to_homogeneous();
        if clip.w <= 1e-12 {
            return None;
        }
        let (x, y) = (clip.x / clip.w, clip.y / clip.w);
        Some([
            (x * 0.5 + 0.5) * width as f64,
            (0.5 - y * 0.5) * height as f64,
        ])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn workspace() -> Workspace {
        Workspace {
            min: [-0.2, -0.6, 0.0],
            max: [1.0, 0.6, 1.6],
        }
    }

    #[test]
    fn the_target_projects_to_the_image_centre_for_every_preset() {
        for name in PRESETS {
            let c = Camera::preset(name, &workspace()).unwrap();
            c.validate().unwrap();
            let p = c.project(c.target, 640, 480).unwrap();
            assert!(
                (p[0] - 320.0).abs() < 1e-6 && (p[1] - 240.0).abs() < 1e-6,
                "{name}"
            );
        }
    }

    #[test]
    fn up_is_up_and_right_is_right() {
        let c = Camera::preset("front", &workspace()).unwrap();
        let t = Vector3::from(c.target);
        let above = c
            .project((t + Vector3::z() * 0.1).into(), 640, 480)
            .unwrap();
        assert!(above[1] < 240.0);
        // From the front (looking along −x), world +y is on the image's right.
        let right = c
            .project((t + Vector3::y() * 0.1).into(), 640, 480)
            .unwrap();
        assert!(right[0] > 320.0);
        let top = Camera::preset("top", &workspace()).unwrap();
        let ahead = top
            .project(
                (Vector3::from(top.target) + Vector3::x() * 0.1).into(),
                640,
                480,
            )
            .unwrap();
        assert!(ahead[1] < 240.0, "+x is up in the top view");
    }

    #[test]
    fn the_workspace_fits_in_the_default_view() {
        let w = workspace();
        let c = Camera::preset("three-quarter", &w).unwrap();
        // The framing is tight (a box's corners are its least interesting part): the middle
        // three quarters of the box are in view.
        let centre = w.centre();
        for i in 0..8 {
            let corner: [f64; 3] = std::array::from_fn(|k| {
                let end = if i & (1 << k) == 0 {
                    w.min[k]
                } else {
                    w.max[k]
                };
                centre[k] + 0.75 * (end - centre[k])
            });
            let p = c.project(corner, 1280, 720).unwrap();
            assert!(
                p[0] > -1.0 && p[0] < 1281.0 && p[1] > -1.0 && p[1] < 721.0,
                "{p:?}"
            );
        }
    }

    #[test]
    fn bad_cameras_are_rejected_by_name() {
        assert!(Camera::preset("fisheye", &workspace()).is_err());
        let mut c = Camera::preset("side", &workspace()).unwrap();
        c.target = c.eye;
        assert!(c.validate().is_err());
        c = Camera::preset("side", &workspace()).unwrap();
        c.fov_y_deg = f64::NAN;
        assert!(c.validate().is_err());
    }
}
