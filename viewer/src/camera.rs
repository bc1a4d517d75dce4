//! The orbit camera: it looks at a target (the followed character) from
//! `distance` away, turned by `yaw` about up and raised by `pitch`; a
//! mouse drag turns it, the wheel moves it in and out. Also the picking
//! ray through a pixel and the character it hits.

use crate::scene::Pickable;
use glam::{Mat4, Vec3};

/// Vertical field of view, radians.
pub const FOV_Y: f32 = 0.9;

#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Orbit {
    pub target: Vec3,
    pub yaw: f32,
    pub pitch: f32,
    pub distance: f32,
}

impl Default for Orbit {
    fn default() -> Self {
        Self {
            target: Vec3::ZERO,
            yaw: 0.6,
            pitch: 0.45,
            distance: 6.0,
        }
    }
}

impl Orbit {
    pub fn eye(&self) -> Vec3 {
        let (sy, cy) = self.yaw.sin_cos();
        let (sp, cp) = self.pitch.sin_cos();
        self.target + self.distance * Vec3::new(sy * cp, sp, cy * cp)
    }

    pub fn view(&self) -> Mat4 {
        Mat4::look_at_rh(self.eye(), self.target, Vec3::Y)
    }

    pub fn projection(&self, aspect: f32) -> Mat4 {
        Mat4::perspective_rh_gl(FOV_Y, aspect.max(1e-3), 0.05, 500.0)
    }

    /// A mouse drag of `dx`, `dy` pixels (right and down positive).
    pub fn drag(&mut self, dx: f32, dy: f32) {
        self.yaw -= dx * 0.008;
        self.pitch = (self.pitch + dy * 0.008).clamp(-0.2, 1.5);
    }

    /// A wheel turn (positive = away), in the browser's delta units.
    pub fn zoom(&mut self, delta: f32) {
        self.distance = (self.distance * (delta * 0.001).exp()).clamp(1.0, 80.0);
    }

    /// The ray from the eye through pixel (`x`, `y`) of a `w` × `h` view:
    /// origin and unit direction.
    pub fn ray(&self, x: f32, y: f32, w: f32, h: f32) -> (Vec3, Vec3) {
        let inv = (self.projection(w / h) * self.view()).inverse();
        let ndc = Vec3::new(2.0 * x / w - 1.0, 1.0 - 2.0 * y / h, 1.0);
        let far = inv.project_point3(ndc);
        let eye = self.eye();
        (eye, (far - eye).normalize())
    }
}

/// The nearest pickable whose sphere the ray enters.
pub fn pick(origin: Vec3, dir: Vec3, items: &[Pickable]) -> Option<u32> {
    items
        .iter()
        .filter_map(|p| {
            let oc = p.centre - origin;
            let t = oc.dot(dir);
            let d2 = oc.length_squared() - t * t;
            (t > 0.0 && d2 <= p.radius * p.radius).then_some((t, p.id))
        })
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map(|(_, id)| id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_centre_pixel_looks_at_the_target_and_picks_the_nearest() {
        let cam = Orbit {
            target: Vec3::new(1.0, 0.5, 2.0),
            ..Default::default()
        };
        let (o, d) = cam.ray(400.0, 300.0, 800.0, 600.0);
        assert!((o - cam.eye()).length() < 1e-5);
        assert!(d.dot((cam.target - o).normalize()) > 0.9999);
        let near = Pickable {
            id: 1,
            centre: cam.target,
            radius: 0.5,
        };
        let far = Pickable {
            id: 2,
            centre: cam.target - (cam.eye() - cam.target),
            radius: 0.5,
        };
        let aside = Pickable {
            id: 3,
            centre: cam.target + Vec3::new(0.0, 5.0, 0.0),
            radius: 0.5,
        };
        assert_eq!(pick(o, d, &[far, aside, near]), Some(1));
        assert_eq!(pick(o, d, &[aside]), None);
        assert_eq!(pick(o, -d, &[near]), None, "behind the eye");
    }

    #[test]
    fn drag_and_zoom_stay_in_range() {
        let mut c = Orbit::default();
        c.drag(0.0, 1e6);
        assert!(c.pitch <= 1.5);
        c.zoom(1e6);
        assert_eq!(c.distance, 80.0);
        c.zoom(-1e6);
        assert_eq!(c.distance, 1.0);
        assert!(c.eye().y > c.target.y);
    }
}
