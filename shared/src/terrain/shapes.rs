//! Builders for the evaluation scenes: slopes, stairs, crates on a floor,
//! a small planet. Each returns a plain [`TriMesh`] (or the analytic
//! [`Sphere`]) so scenes are just data, and the measurements of a scene
//! (tread heights, slope angle) are known exactly for tests.
//!
//! Conventions: +Y up, the walking direction is +Z, shapes are centred on
//! x = 0 and start at z = 0 (run-ins extend to negative z).

use super::{Aabb, Sphere, TriMesh};
use crate::Error;
use glam::Vec3;

/// Most steps in one flight (bounds the triangle count).
pub const MAX_STEPS: usize = 10_000;
/// Most boxes in one scene.
pub const MAX_BOXES: usize = 100_000;

fn positive(what: &str, v: f32) -> Result<f32, Error> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Error::invalid(format!(
            "{what} must be finite and positive, got {v}"
        )))
    }
}

/// Two triangles, corners in order (counter-clockwise seen from the
/// front; meshes are two-sided anyway).
fn quad(a: Vec3, b: Vec3, c: Vec3, d: Vec3) -> [[Vec3; 3]; 2] {
    [[a, b, c], [a, c, d]]
}

/// The 12 triangles of an axis-aligned box.
fn cuboid(b: &Aabb) -> Vec<[Vec3; 3]> {
    let (l, h) = (b.min, b.max);
    let p = |x: bool, y: bool, z: bool| {
        Vec3::new(
            if x { h.x } else { l.x },
            if y { h.y } else { l.y },
            if z { h.z } else { l.z },
        )
    };
    let faces = [
        quad(
            p(false, true, false),
            p(false, true, true),
            p(true, true, true),
            p(true, true, false),
        ), // top
        quad(
            p(false, false, false),
            p(true, false, false),
            p(true, false, true),
            p(false, false, true),
        ), // bottom
        quad(
            p(false, false, false),
            p(false, false, true),
            p(false, true, true),
            p(false, true, false),
        ), // -x
        quad(
            p(true, false, false),
            p(true, true, false),
            p(true, true, true),
            p(true, false, true),
        ), // +x
        quad(
            p(false, false, false),
            p(false, true, false),
            p(true, true, false),
            p(true, false, false),
        ), // -z
        quad(
            p(false, false, true),
            p(true, false, true),
            p(true, true, true),
            p(false, true, true),
        ), // +z
    ];
    faces.iter().flatten().copied().collect()
}

/// A horizontal rectangle at height `y` over x ∈ ±`half_width`, z ∈ z0..z1.
fn strip(y: f32, half_width: f32, z0: f32, z1: f32) -> [[Vec3; 3]; 2] {
    quad(
        Vec3::new(-half_width, y, z0),
        Vec3::new(-half_width, y, z1),
        Vec3::new(half_width, y, z1),
        Vec3::new(half_width, y, z0),
    )
}

/// A flat run-in (z ∈ −length..0, y = 0), an incline of `angle_deg`
/// (negative: downhill) over z ∈ 0..length, and a flat top beyond it
/// (z ∈ length..2·length), `width` across. |angle| must be below 85°.
pub fn slope(angle_deg: f32, width: f32, length: f32) -> Result<TriMesh, Error> {
    let w = positive("slope width", width)? * 0.5;
    let len = positive("slope length", length)?;
    if !(angle_deg.is_finite() && angle_deg.abs() < 85.0) {
        return Err(Error::invalid(format!(
            "slope angle must be within ±85°, got {angle_deg}"
        )));
    }
    let top = len * angle_deg.to_radians().tan();
    let mut tris = Vec::new();
    tris.extend(strip(0.0, w, -len, 0.0));
    tris.extend(quad(
        Vec3::new(-w, 0.0, 0.0),
        Vec3::new(-w, top, len),
        Vec3::new(w, top, len),
        Vec3::new(w, 0.0, 0.0),
    ));
    tris.extend(strip(top, w, len, 2.0 * len));
    TriMesh::from_triangles(&tris)
}

/// One flight of stairs up: a run-in floor of two treads (z < 0), then
/// `steps` steps, step k (1-based) a solid block over z ∈ (k−1)·tread ..
/// k·tread whose top is at k·rise, then a landing of two treads at the top.
pub fn stairs(rise: f32, tread: f32, steps: usize, width: f32) -> Result<TriMesh, Error> {
    flights(rise, tread, steps, width, false)
}

/// Stairs up, a landing of two treads, and the same stairs back down to a
/// run-out floor of two treads: the "up and back down" scenario. Going
/// down, step k (1-based, counted from the landing) has its top at
/// (steps − k)·rise.
pub fn stairs_up_down(rise: f32, tread: f32, steps: usize, width: f32) -> Result<TriMesh, Error> {
    flights(rise, tread, steps, width, true)
}

fn flights(rise: f32, tread: f32, steps: usize, width: f32, down: bool) -> Result<TriMesh, Error> {
    let rise = positive("stair rise", rise)?;
    let tread = positive("stair tread", tread)?;
    let w = positive("stair width", width)? * 0.5;
    if steps == 0 || steps > MAX_STEPS {
        return Err(Error::invalid(format!(
            "stairs need 1..={MAX_STEPS} steps, got {steps}"
        )));
    }
    let block =
        |z0: f32, z1: f32, h: f32| cuboid(&Aabb::new(Vec3::new(-w, 0.0, z0), Vec3::new(w, h, z1)));
    let mut tris = Vec::new();
    tris.extend(strip(0.0, w, -2.0 * tread, 0.0));
    for k in 1..=steps {
        tris.extend(block(
            (k - 1) as f32 * tread,
            k as f32 * tread,
            k as f32 * rise,
        ));
    }
    let top = steps as f32 * rise;
    let landing = steps as f32 * tread;
    tris.extend(block(landing, landing + 2.0 * tread, top));
    if down {
        let start = landing + 2.0 * tread;
        for k in 1..steps {
            let z0 = start + (k - 1) as f32 * tread;
            tris.extend(block(z0, z0 + tread, (steps - k) as f32 * rise));
        }
        let end = start + (steps - 1) as f32 * tread;
        tris.extend(strip(0.0, w, end, end + 2.0 * tread));
    }
    TriMesh::from_triangles(&tris)
}

/// A square floor (y = 0, x and z within ±`floor_half`) with solid
/// axis-aligned boxes on it.
pub fn boxes(floor_half: f32, boxes: &[Aabb]) -> Result<TriMesh, Error> {
    let f = positive("floor half-size", floor_half)?;
    if boxes.len() > MAX_BOXES {
        return Err(Error::invalid(format!(
            "at most {MAX_BOXES} boxes, got {}",
            boxes.len()
        )));
    }
    let mut tris = strip(0.0, f, -f, f).to_vec();
    for (i, b) in boxes.iter().enumerate() {
        if !(b.min.is_finite() && b.max.is_finite()) || b.min.cmpge(b.max).any() {
            return Err(Error::invalid(format!(
                "box {i} must be finite with min < max on every axis, got {b:?}"
            )));
        }
        tris.extend(cuboid(b));
    }
    TriMesh::from_triangles(&tris)
}

/// `count` deterministic crates standing on the floor within ±`half`
/// (x and z): cubes of 0.2..0.6 m, positions and sizes from a seeded
/// xorshift. Feed them to [`boxes`].
pub fn crates(seed: u64, count: usize, half: f32) -> Result<Vec<Aabb>, Error> {
    let half = positive("crate area half-size", half)?;
    if count > MAX_BOXES {
        return Err(Error::invalid(format!(
            "at most {MAX_BOXES} crates, got {count}"
        )));
    }
    // xorshift64*: seed 0 would stick at zero, so mix it first.
    let mut s = seed ^ 0x9E37_79B9_7F4A_7C15;
    if s == 0 {
        s = 1;
    }
    let mut next = move || {
        s ^= s >> 12;
        s ^= s << 25;
        s ^= s >> 27;
        (s.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 40) as f32 / (1u64 << 24) as f32
    };
    Ok((0..count)
        .map(|_| {
            let size = 0.2 + 0.4 * next();
            let x = (next() * 2.0 - 1.0) * (half - size * 0.5).max(0.0);
            let z = (next() * 2.0 - 1.0) * (half - size * 0.5).max(0.0);
            Aabb::new(
                Vec3::new(x - size * 0.5, 0.0, z - size * 0.5),
                Vec3::new(x + size * 0.5, size, z + size * 0.5),
            )
        })
        .collect())
}

/// A small planet: the analytic [`Sphere`] (exact hits, outward normals).
pub fn sphere(centre: Vec3, radius: f32) -> Result<Sphere, Error> {
    Sphere::new(centre, radius)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::{Ground, Ray};

    fn down(g: &impl Ground, x: f32, z: f32) -> Option<crate::terrain::Hit> {
        g.raycast(&Ray::new(Vec3::new(x, 100.0, z), Vec3::NEG_Y, 200.0))
    }

    #[test]
    fn stairs_treads_at_rise_multiples() {
        let (rise, tread, n) = (0.17, 0.28, 6);
        let s = stairs(rise, tread, n, 1.2).unwrap();
        assert!((down(&s, 0.1, -0.3).unwrap().point.y).abs() < 1e-5);
        for k in 1..=n {
            let z = (k as f32 - 0.5) * tread;
            let h = down(&s, 0.1, z).unwrap();
            assert!(
                (h.point.y - rise * k as f32).abs() < 1e-5,
                "step {k}: {h:?}"
            );
            assert_eq!(h.normal, Vec3::Y);
            // Just before the front edge of step k: the lower tread.
            let edge = (k as f32 - 1.0) * tread;
            let h = down(&s, 0.1, edge - 1e-3).unwrap();
            assert!(
                (h.point.y - rise * (k as f32 - 1.0)).abs() < 1e-5,
                "edge {k}: {h:?}"
            );
        }
        let landing = down(&s, 0.0, n as f32 * tread + 0.5).unwrap();
        assert!((landing.point.y - rise * n as f32).abs() < 1e-5);
        // Walking into a riser: horizontal ray hits its vertical face.
        let h = s
            .raycast(&Ray::new(Vec3::new(0.0, 0.25, -1.0), Vec3::Z, 10.0))
            .unwrap();
        assert!((h.point.z - tread).abs() < 1e-5, "{h:?}");
        assert_eq!(h.normal, Vec3::NEG_Z);
    }

    #[test]
    fn stairs_back_down() {
        let (rise, tread, n) = (0.2, 0.3, 4);
        let s = stairs_up_down(rise, tread, n, 1.0).unwrap();
        let start = (n as f32 + 2.0) * tread;
        for k in 1..n {
            let z = start + (k as f32 - 0.5) * tread;
            let h = down(&s, 0.0, z).unwrap();
            assert!(
                (h.point.y - rise * (n - k) as f32).abs() < 1e-5,
                "{k}: {h:?}"
            );
            // Just past the step's far edge: the lower tread.
            let h = down(&s, 0.0, start + k as f32 * tread + 1e-3).unwrap();
            assert!(
                (h.point.y - rise * (n - k - 1) as f32).abs() < 1e-5,
                "{k}: {h:?}"
            );
        }
        assert!(stairs(0.2, 0.3, 0, 1.0).is_err());
        assert!(stairs(f32::NAN, 0.3, 3, 1.0).is_err());
        assert!(stairs(0.2, 0.3, MAX_STEPS + 1, 1.0).is_err());
    }

    #[test]
    fn slope_normal_tilted_by_angle() {
        for angle in [10.0f32, 30.0, -20.0] {
            let s = slope(angle, 2.0, 4.0).unwrap();
            let h = down(&s, 0.3, 2.0).unwrap();
            let tilt = h.normal.dot(Vec3::Y).acos().to_degrees();
            assert!((tilt - angle.abs()).abs() < 1e-3, "{angle}: {tilt}");
            assert!(h.normal.z * angle.signum() < 0.0, "faces downhill");
            assert!((h.point.y - 2.0 * angle.to_radians().tan()).abs() < 1e-4);
            let top = down(&s, 0.0, 6.0).unwrap();
            assert!((top.point.y - 4.0 * angle.to_radians().tan()).abs() < 1e-4);
            assert_eq!(down(&s, 0.0, -1.0).unwrap().point.y, 0.0);
        }
        assert!(slope(90.0, 1.0, 1.0).is_err());
        assert!(slope(10.0, 0.0, 1.0).is_err());
    }

    #[test]
    fn crates_on_floor() {
        let list = crates(5, 20, 5.0).unwrap();
        assert_eq!(list, crates(5, 20, 5.0).unwrap());
        assert_ne!(list, crates(6, 20, 5.0).unwrap());
        let scene = boxes(6.0, &list).unwrap();
        assert_eq!(scene.len(), 2 + 12 * 20);
        let b = list[3];
        let c = b.centre();
        let h = down(&scene, c.x, c.z).unwrap();
        // The top of this crate or of one overlapping it above.
        assert!(h.point.y >= b.max.y - 1e-5, "{h:?}");
        assert!(boxes(1.0, &[Aabb::new(Vec3::ONE, Vec3::ZERO)]).is_err());
        assert!(boxes(1.0, &[Aabb::new(Vec3::ZERO, Vec3::NAN)]).is_err());
    }
}
