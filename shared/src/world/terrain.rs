//! A world's ground as data: a [`TerrainSpec`] is what the API accepts and
//! what a client receives, and [`TerrainSpec::build`] turns it into the
//! same raycastable ground on every machine (the builders are
//! deterministic), so the browser predicts its character on exactly the
//! ground the server solves it on.

use crate::terrain::{shapes, Aabb, Compound, Ground, Heightfield, Hit, Plane, Ray, TriMesh};
use crate::Error;
use glam::{Vec2, Vec3};
use serde::{Deserialize, Serialize};

use super::UpField;

/// The most samples an uploaded heightfield may have (2049² ≈ 4 M).
pub const MAX_HEIGHTFIELD_SAMPLES: usize = 2049 * 2049;

/// A world's terrain, as the API describes it (`{"kind": "demo"}`, …).
/// Lengths are in the world's units (metres for the built-ins).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TerrainSpec {
    /// A horizontal floor at y = 0.
    Flat,
    /// The demo's mixed ground on a floor: stairs up and down, a hill of
    /// two slopes, a patch of rough ground and a field of crates (see
    /// [`demo_features`] for where each lies).
    Demo {
        #[serde(default)]
        seed: u64,
    },
    /// A heightfield, `columns × rows` samples row by row (x fastest),
    /// `cell` apart, sample (0, 0) at `origin` (x, z).
    Heightfield {
        columns: usize,
        rows: usize,
        cell: f32,
        #[serde(default)]
        origin: [f32; 2],
        heights: Vec<f32>,
    },
    /// A sphere of `radius` centred `radius` below the origin: a small
    /// planet whose up follows the radius.
    Planet { radius: f32 },
}

/// Where the demo's features lie (x/z centre, half extents), for a
/// controller that wants to walk across them.
pub struct DemoFeatures {
    /// Foot of the stairs (they climb along +z from here).
    pub stairs: Vec3,
    pub stairs_length: f32,
    /// Foot of the hill (it climbs along +x).
    pub hill: Vec3,
    pub hill_length: f32,
    pub rough: Vec3,
    pub rough_half: f32,
    pub crates: Vec3,
    pub crates_half: f32,
}

/// The demo terrain's layout.
pub fn demo_features() -> DemoFeatures {
    DemoFeatures {
        stairs: Vec3::new(-6.0, 0.0, -4.0),
        stairs_length: (2 * STAIRS_STEPS + 3) as f32 * STAIRS_TREAD,
        hill: Vec3::new(2.0, 0.0, -8.0),
        hill_length: 3.0 * HILL_RUN,
        rough: Vec3::new(8.0, 0.0, 4.0),
        rough_half: 5.0,
        crates: Vec3::new(-6.0, 0.0, 8.0),
        crates_half: 3.5,
    }
}

const STAIRS_RISE: f32 = 0.15;
const STAIRS_TREAD: f32 = 0.32;
const STAIRS_STEPS: usize = 6;
const HILL_RUN: f32 = 4.0;
const HILL_DEG: f32 = 12.0;

impl TerrainSpec {
    /// The ground and the up field it implies.
    pub fn build(&self) -> Result<(Box<dyn Ground>, UpField), Error> {
        let up = UpField::Fixed(Vec3::Y);
        Ok(match self {
            TerrainSpec::Flat => (Box::new(Plane::horizontal(0.0)?), up),
            TerrainSpec::Demo { seed } => (Box::new(demo(*seed)?), up),
            TerrainSpec::Heightfield {
                columns,
                rows,
                cell,
                origin,
                heights,
            } => {
                if columns.saturating_mul(*rows) > MAX_HEIGHTFIELD_SAMPLES {
                    return Err(Error::invalid(format!(
                        "a heightfield may have at most {MAX_HEIGHTFIELD_SAMPLES} samples, got {columns} × {rows}"
                    )));
                }
                if heights.len() != columns.saturating_mul(*rows) {
                    return Err(Error::invalid(format!(
                        "a {columns} × {rows} heightfield needs {} heights, got {}",
                        columns.saturating_mul(*rows),
                        heights.len()
                    )));
                }
                let origin = Vec2::from(*origin);
                if !origin.is_finite() {
                    return Err(Error::invalid("heightfield origin must be finite"));
                }
                let hf = Heightfield::new(*columns, *rows, *cell, origin, heights.clone())?;
                (Box::new(hf), up)
            }
            TerrainSpec::Planet { radius } => {
                if !(radius.is_finite() && *radius > 0.5 && *radius < 1e5) {
                    return Err(Error::invalid(format!(
                        "planet radius must be within 0.5 .. 100000, got {radius}"
                    )));
                }
                let centre = Vec3::new(0.0, -radius, 0.0);
                (
                    Box::new(shapes::sphere(centre, *radius)?),
                    UpField::Radial(centre),
                )
            }
        })
    }
}

/// A ground moved by `offset`.
pub struct Placed<G> {
    pub ground: G,
    pub offset: Vec3,
}

impl<G: Ground> Ground for Placed<G> {
    fn raycast(&self, ray: &Ray) -> Option<Hit> {
        let local = Ray::new(ray.origin - self.offset, ray.dir, ray.max);
        self.ground.raycast(&local).map(|h| Hit {
            point: h.point + self.offset,
            ..h
        })
    }

    fn bounds(&self) -> Aabb {
        let b = self.ground.bounds();
        Aabb::new(b.min + self.offset, b.max + self.offset)
    }

    /// The moved ground's own triangles over the region moved back, then
    /// moved by the offset (so the demo ground can be drawn).
    fn tessellate(
        &self,
        region: &Aabb,
        tolerance: f32,
    ) -> Result<crate::terrain::Tessellation, Error> {
        let local = Aabb::new(region.min - self.offset, region.max - self.offset);
        let mut t = self.ground.tessellate(&local, tolerance)?;
        for p in &mut t.positions {
            *p += self.offset;
        }
        Ok(t)
    }
}

/// The demo ground: floor, stairs, hill, rough patch, crates.
fn demo(seed: u64) -> Result<Compound, Error> {
    let f = demo_features();
    let mut ground = Compound::new();
    ground.push(Plane::horizontal(0.0)?);
    ground.push(Placed {
        ground: shapes::stairs_up_down(STAIRS_RISE, STAIRS_TREAD, STAIRS_STEPS, 2.5)?,
        offset: f.stairs,
    });
    ground.push(Placed {
        ground: hill(HILL_DEG, HILL_RUN, 3.0)?,
        offset: f.hill,
    });
    // Rough ground: 0.12 m bumps in a 10 m patch; where it dips below the
    // floor the floor shows (the nearest hit wins).
    let size = 41;
    let cell = 2.0 * f.rough_half / (size - 1) as f32;
    let mut rough = Heightfield::rough(seed ^ 0x5eed, size, cell, 0.12)?;
    rough = Heightfield::new(
        size,
        size,
        cell,
        Vec2::new(f.rough.x - f.rough_half, f.rough.z - f.rough_half),
        (0..size * size)
            .map(|i| rough.sample(i % size, i / size).unwrap_or(0.0))
            .collect(),
    )?;
    ground.push(rough);
    let crates = shapes::crates(seed ^ 0xc7a7e, 10, f.crates_half)?;
    // The crates: 0.2–0.6 m cubes; the biped steps onto the low ones and
    // round the high ones.
    let boxes: Vec<Aabb> = crates
        .iter()
        .map(|b| Aabb::new(b.min + f.crates, b.max + f.crates))
        .collect();
    ground.push(shapes::boxes(0.01, &boxes)?);
    Ok(ground)
}

/// A hill across x: up at `deg` over `run`, a flat top of `run`, down
/// again over `run`, `width` deep (z ∈ ±width/2), starting at the origin.
fn hill(deg: f32, run: f32, width: f32) -> Result<TriMesh, Error> {
    let h = run * deg.to_radians().tan();
    let w = width * 0.5;
    let profile = [(0.0, 0.0), (run, h), (2.0 * run, h), (3.0 * run, 0.0)];
    let mut tris = Vec::new();
    for s in profile.windows(2) {
        let (a, b) = (s[0], s[1]);
        let p = [
            Vec3::new(a.0, a.1, -w),
            Vec3::new(b.0, b.1, -w),
            Vec3::new(b.0, b.1, w),
            Vec3::new(a.0, a.1, w),
        ];
        tris.push([p[0], p[2], p[1]]);
        tris.push([p[0], p[3], p[2]]);
    }
    TriMesh::from_triangles(&tris)
}
