//! The orbit camera: orbit, pan and zoom about a target that follows the robot by default, as in
//! MuJoCo's viewer.

use nalgebra::{Matrix4, Point3, Vector3, Vector4};

/// An orbit camera, z up.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OrbitCamera {
    /// The point it looks at and orbits [m].
    pub target: Vector3<f32>,
    /// Azimuth of the eye about z, from +x [rad].
    pub yaw: f32,
    /// Elevation of the eye above the target's horizontal plane [rad].
    pub pitch: f32,
    /// Eye distance from the target [m].
    pub distance: f32,
    /// Vertical field of view [rad].
    pub fovy: f32,
    /// Whether the target follows the robot.
    pub follow: bool,
}

impl Default for OrbitCamera {
    /// Three-quarter view from front-left, 1.1 m away, following.
    fn default() -> Self {
        Self {
            target: Vector3::new(0.0, 0.0, 0.25),
            yaw: -0.9,
            pitch: 0.35,
            distance: 1.1,
            fovy: 45f32.to_radians(),
            follow: true,
        }
    }
}

const NEAR: f32 = 0.02;
const FAR: f32 = 100.0;

impl OrbitCamera {
    /// The eye position [m].
    pub fn eye(&self) -> Vector3<f32> {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vector3::new(cp * cy, cp * sy, sp)
    }

    /// World → view (right-handed, looking down −z).
    pub fn view(&self) -> Matrix4<f32> {
        Matrix4::look_at_rh(
            &Point3::from(self.eye()),
            &Point3::from(self.target),
            &Vector3::z(),
        )
    }

    /// View → clip with wgpu's depth range [0, 1].
    pub fn projection(&self, aspect: f32) -> Matrix4<f32> {
        let f = 1.0 / (self.fovy / 2.0).tan();
        let (n, far) = (NEAR, FAR);
        Matrix4::new(
            f / aspect,
            0.0,
            0.0,
            0.0,
            0.0,
            f,
            0.0,
            0.0,
            0.0,
            0.0,
            far / (n - far),
            n * far / (n - far),
            0.0,
            0.0,
            -1.0,
            0.0,
        )
    }

    /// World → clip for a viewport of `width`×`height` pixels.
    pub(crate) fn view_projection(&self, width: u32, height: u32) -> Matrix4<f32> {
        self.projection(width as f32 / height.max(1) as f32) * self.view()
    }

    /// Pixel (x right, y down, origin top-left) of a world point, or `None` behind the eye.
    pub fn project(&self, p: &Vector3<f32>, width: u32, height: u32) -> Option<[f32; 2]> {
        let clip = self.view_projection(width, height) * Vector4::new(p.x, p.y, p.z, 1.0);
        if clip.w <= 0.0 {
            return None;
        }
        let ndc = clip.xyz() / clip.w;
        Some([
            (ndc.x + 1.0) * 0.5 * width as f32,
            (1.0 - ndc.y) * 0.5 * height as f32,
        ])
    }

    /// The ray through a pixel: origin (the eye) and unit direction, world frame.
    pub fn ray(&self, pixel: [f32; 2], width: u32, height: u32) -> (Vector3<f32>, Vector3<f32>) {
        let ndc_x = 2.0 * pixel[0] / width as f32 - 1.0;
        let ndc_y = 1.0 - 2.0 * pixel[1] / height as f32;
        let inv = self
            .view_projection(width, height)
            .try_inverse()
            .unwrap_or_else(Matrix4::identity);
        let far = inv * Vector4::new(ndc_x, ndc_y, 1.0, 1.0);
        let eye = self.eye();
        let dir = (far.xyz() / far.w - eye).normalize();
        (eye, dir)
    }

    /// Turns the view by a mouse drag of (dx, dy) pixels.
    pub fn orbit(&mut self, dx: f32, dy: f32) {
        self.yaw -= 0.008 * dx;
        self.pitch = (self.pitch + 0.008 * dy).clamp(-1.5, 1.5);
    }

    /// Moves the target in the view plane by a drag of (dx, dy) pixels; stops following.
    pub(crate) fn pan(&mut self, dx: f32, dy: f32, height: u32) {
        let per_pixel = 2.0 * self.distance * (self.fovy / 2.0).tan() / height.max(1) as f32;
        let forward = (self.target - self.eye()).normalize();
        let right = forward.cross(&Vector3::z()).normalize();
        let up = right.cross(&forward);
        self.target += per_pixel * (-dx * right + dy * up);
        self.follow = false;
    }

    /// Zooms by `steps` wheel notches (positive: closer).
    pub fn zoom(&mut self, steps: f32) {
        self.distance = (self.distance * 0.9f32.powf(steps)).clamp(0.2, 20.0);
    }
}
