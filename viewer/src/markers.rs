//! The footprint debug view: every leg's footprint (where the foot stands
//! or last stood) and its next one (where a foot in flight will land) as
//! thin slabs on the ground, heel to toe, turned to the ground's normal.

use footfall::{
    wire::{CharacterFrame, FootprintState},
    Attachment, Mesh,
};
use glam::{Mat3, Mat4, Vec2, Vec3};

/// Slab width and thickness relative to its heel–toe length, and the
/// least length drawn (a point footprint still shows).
const WIDTH: f32 = 0.35;
const THICKNESS: f32 = 0.08;
const MIN_LENGTH: f32 = 0.05;

/// Which footprint a marker shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Footprint,
    Next,
    /// A point of a foot's flight path (the flight-path view).
    Flight,
    /// A foot in flight where the pose has it now.
    Foot,
}

impl Kind {
    /// Every kind, in the order the GPU keeps their meshes.
    pub const ALL: [Kind; 4] = [Kind::Footprint, Kind::Next, Kind::Flight, Kind::Foot];

    /// Its colour (linear RGBA).
    pub fn colour(self) -> [f32; 4] {
        match self {
            Kind::Footprint => [0.1, 0.75, 0.2, 1.0],
            Kind::Next => [1.0, 0.45, 0.05, 1.0],
            Kind::Flight => [0.15, 0.45, 1.0, 1.0],
            Kind::Foot => [0.95, 0.1, 0.6, 1.0],
        }
    }

    pub fn index(self) -> usize {
        self as usize
    }
}

/// A small cube of side `size` centred on `at` (flight-path points).
pub fn dot(at: Vec3, size: f32) -> Mat4 {
    Mat4::from_scale_rotation_translation(Vec3::splat(size), glam::Quat::IDENTITY, at)
}

/// The matrix taking the unit cube (−0.5…0.5) to the slab of `f`: centred
/// between heel and toe, +Z heel → toe, +Y along the normal, sitting on
/// the ground.
pub fn slab(f: &FootprintState) -> Mat4 {
    let along = f.toe - f.heel;
    let length = along.length().max(MIN_LENGTH);
    let y = f.normal.try_normalize().unwrap_or(Vec3::Y);
    let z = (along - y * along.dot(y))
        .try_normalize()
        .unwrap_or_else(|| y.any_orthonormal_vector());
    let x = y.cross(z);
    let size = Vec3::new(WIDTH * length, THICKNESS * length, length);
    let centre = (f.heel + f.toe) * 0.5 + y * (0.5 * size.y);
    Mat4::from_translation(centre)
        * Mat4::from_mat3(Mat3::from_cols(x, y, z))
        * Mat4::from_scale(size)
}

/// Every marker of one character: (kind, matrix). A planted leg's next
/// footprint is its footprint, so it is drawn once.
pub fn of(state: &CharacterFrame, out: &mut Vec<(Kind, Mat4)>) {
    for leg in &state.legs {
        out.push((Kind::Footprint, slab(&leg.footprint)));
        if leg.next != leg.footprint {
            out.push((Kind::Next, slab(&leg.next)));
        }
    }
}

/// The unit cube (−0.5…0.5) with a normal per face, for the slabs.
pub fn cube() -> Mesh {
    let mut m = Mesh {
        name: Some("marker".into()),
        attachment: Attachment::Static(Mat4::IDENTITY),
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        joints: Vec::new(),
        weights: Vec::new(),
        indices: Vec::new(),
        material: None,
    };
    for n in [Vec3::X, -Vec3::X, Vec3::Y, -Vec3::Y, Vec3::Z, -Vec3::Z] {
        let (u, v) = (
            n.any_orthonormal_vector(),
            n.cross(n.any_orthonormal_vector()),
        );
        let base = m.positions.len() as u32;
        for (a, b) in [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)] {
            m.positions.push(0.5 * (n + a * u + b * v));
            m.normals.push(n);
            m.uvs.push(Vec2::ZERO);
        }
        m.indices
            .extend([base, base + 1, base + 2, base, base + 2, base + 3]);
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;
    use footfall::{solver::LegPhase, wire::LegState};

    #[test]
    fn a_slab_lies_heel_to_toe_on_its_ground() {
        let f = FootprintState {
            heel: Vec3::new(1.0, 0.2, 0.0),
            toe: Vec3::new(1.0, 0.2, 0.2),
            normal: Vec3::Y,
        };
        let m = slab(&f);
        // The cube's heel-end bottom centre lands on the heel, toe end on the toe.
        assert!((m.transform_point3(Vec3::new(0.0, -0.5, -0.5)) - f.heel).length() < 1e-5);
        assert!((m.transform_point3(Vec3::new(0.0, -0.5, 0.5)) - f.toe).length() < 1e-5);
        assert!(m
            .transform_vector3(Vec3::Y)
            .normalize()
            .abs_diff_eq(Vec3::Y, 1e-5));
        // Degenerate input still gives a finite matrix.
        let z = FootprintState {
            normal: Vec3::ZERO,
            ..FootprintState::ZERO
        };
        assert!(slab(&z).is_finite());
    }

    /// Every cube face winds counter-clockwise seen from outside.
    #[test]
    fn the_cube_faces_outwards() {
        let c = cube();
        assert_eq!(c.indices.len(), 36);
        for t in c.indices.chunks(3) {
            let [a, b, d] = [0, 1, 2].map(|i| c.positions[t[i] as usize]);
            let n = (b - a).cross(d - a);
            assert!(n.dot(a + b + d) > 0.0, "an inward face");
        }
    }

    #[test]
    fn a_planted_leg_shows_one_marker_a_leg_in_flight_two() {
        let planted = LegState::REST;
        let flying = LegState {
            phase: LegPhase::Flight,
            next: FootprintState {
                heel: Vec3::X,
                toe: Vec3::X + Vec3::Z * 0.2,
                normal: Vec3::Y,
            },
            ..LegState::REST
        };
        let state = CharacterFrame {
            legs: vec![planted, flying],
            ..Default::default()
        };
        let mut out = Vec::new();
        of(&state, &mut out);
        let kinds: Vec<Kind> = out.iter().map(|m| m.0).collect();
        assert_eq!(kinds, [Kind::Footprint, Kind::Footprint, Kind::Next]);
    }

    #[test]
    fn kinds_index_their_colours_and_dots_sit_where_asked() {
        for (i, k) in Kind::ALL.iter().enumerate() {
            assert_eq!(k.index(), i);
        }
        let m = dot(Vec3::new(1.0, 2.0, 3.0), 0.1);
        assert!(
            (m.transform_point3(Vec3::splat(0.5)) - Vec3::new(1.05, 2.05, 3.05)).length() < 1e-6
        );
    }
}
