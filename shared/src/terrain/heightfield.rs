//! A heightfield: a regular grid of heights over x/z, the usual outdoor
//! ground.
//!
//! The surface is the bilinear interpolation of the four heights around a
//! point (what a level designer painting a heightmap expects, and smooth
//! within each cell). Raycasts are exact: the ray's x/z projection walks
//! the cells it crosses with a 2D DDA, and in each cell the ray height
//! minus the bilinear height is a quadratic in the ray parameter, solved in
//! closed form (f64, cancellation-free roots, with a bisection fallback
//! when rounding disagrees with a sign change). Nothing is sampled, so a
//! ridge thinner than any step size cannot be missed.
//!
//! The grid is a solid slab: above the surface is air, below it is solid
//! down to the lowest height. Rays starting below the surface return
//! `None`; a ray entering the slab through its side or bottom hits that
//! face (normal along the face's axis). Outside the grid there is no
//! ground.

use super::{
    tessellation::{check_budget, check_request},
    Aabb, Ground, Hit, Ray, Tessellation, TriMesh,
};
use crate::Error;
use glam::{DVec3, Vec2, Vec3};

/// Largest number of samples along either side (4096² heights are 64 MiB):
/// a hostile size cannot make us allocate without bound.
pub const MAX_SIDE: usize = 4096;

/// How far below the surface an origin may be and still count as on it
/// (metres): a foot standing exactly on the ground may raycast from there.
const ON_SURFACE: f64 = 1e-5;

#[derive(Clone, Debug, PartialEq)]
pub struct Heightfield {
    nx: usize,
    nz: usize,
    cell: f32,
    origin: Vec2,
    /// Row-major: `heights[z * nx + x]`.
    heights: Vec<f32>,
    min_h: f32,
    max_h: f32,
}

impl Heightfield {
    /// `nx × nz` samples (`heights[z * nx + x]`), `cell` metres apart,
    /// sample (0, 0) at world `(origin.x, origin.y)` in x/z.
    pub fn new(
        nx: usize,
        nz: usize,
        cell: f32,
        origin: Vec2,
        heights: Vec<f32>,
    ) -> Result<Self, Error> {
        check_size(nx, nz)?;
        if !(cell.is_finite() && cell > 0.0) {
            return Err(Error::invalid(format!(
                "heightfield cell size must be finite and positive, got {cell}"
            )));
        }
        if !origin.is_finite() {
            return Err(Error::invalid(format!(
                "heightfield origin must be finite, got {origin}"
            )));
        }
        if heights.len() != nx * nz {
            return Err(Error::invalid(format!(
                "heightfield of {nx}×{nz} needs {} heights, got {}",
                nx * nz,
                heights.len()
            )));
        }
        if let Some(i) = heights.iter().position(|h| !h.is_finite()) {
            return Err(Error::invalid(format!(
                "heightfield height at x {} z {} is not finite",
                i % nx,
                i / nx
            )));
        }
        let min_h = heights.iter().copied().fold(f32::INFINITY, f32::min);
        let max_h = heights.iter().copied().fold(f32::NEG_INFINITY, f32::max);
        Ok(Self {
            nx,
            nz,
            cell,
            origin,
            heights,
            min_h,
            max_h,
        })
    }

    /// A greyscale PNG as heights: pixel column → x, row → z, and black..
    /// white → 0..`height_scale`. 8- and 16-bit grey (with or without alpha,
    /// which is ignored) are read as they are; palette and low bit depths
    /// are expanded; colour images are converted by Rec. 709 luminance
    /// (a coloured heightmap is usually a grey one saved as RGB). Malformed
    /// or truncated data, or an image larger than [`MAX_SIDE`], is
    /// `Error::Invalid`.
    pub fn from_png(
        bytes: &[u8],
        cell: f32,
        origin: Vec2,
        height_scale: f32,
    ) -> Result<Self, Error> {
        use png::{BitDepth, ColorType, Transformations};
        if !height_scale.is_finite() {
            return Err(Error::invalid(format!(
                "heightmap scale must be finite, got {height_scale}"
            )));
        }
        let bad = |e: png::DecodingError| Error::invalid(format!("heightmap PNG: {e}"));
        // 4096² RGBA16 is 128 MiB; the size check below comes first anyway.
        let limits = png::Limits { bytes: 1 << 28 };
        let mut dec = png::Decoder::new_with_limits(std::io::Cursor::new(bytes), limits);
        dec.set_transformations(Transformations::EXPAND);
        let (w, h) = {
            let info = dec.read_header_info().map_err(bad)?;
            (info.width as usize, info.height as usize)
        };
        check_size(w, h)?;
        let mut reader = dec.read_info().map_err(bad)?;
        let (color, depth) = reader.output_color_type();
        let size = reader
            .output_buffer_size()
            .ok_or_else(|| Error::invalid("heightmap PNG: image too large"))?;
        let mut buf = vec![0u8; size];
        let frame = reader.next_frame(&mut buf).map_err(bad)?;
        let line = frame.line_size;
        let channels = match color {
            ColorType::Grayscale => 1,
            ColorType::GrayscaleAlpha => 2,
            ColorType::Rgb => 3,
            ColorType::Rgba => 4,
            ColorType::Indexed => {
                return Err(Error::invalid(
                    "heightmap PNG: palette image was not expanded",
                ))
            }
        };
        let (bytes_per, max) = match depth {
            BitDepth::Eight => (1, 255.0f32),
            BitDepth::Sixteen => (2, 65535.0f32),
            other => {
                return Err(Error::invalid(format!(
                    "heightmap PNG: unsupported bit depth {other:?} after expansion"
                )))
            }
        };
        let px = channels * bytes_per;
        if line < w * px || buf.len() < line * h.saturating_sub(1) + w * px {
            return Err(Error::invalid("heightmap PNG: decoded image is short"));
        }
        let sample = |b: &[u8], c: usize| -> f32 {
            let at = c * bytes_per;
            let v = if bytes_per == 1 {
                b[at] as f32
            } else {
                u16::from_be_bytes([b[at], b[at + 1]]) as f32
            };
            v / max
        };
        let mut heights = Vec::with_capacity(w * h);
        for row in 0..h {
            let r = &buf[row * line..row * line + w * px];
            for col in 0..w {
                let p = &r[col * px..(col + 1) * px];
                let grey = if channels >= 3 {
                    0.2126 * sample(p, 0) + 0.7152 * sample(p, 1) + 0.0722 * sample(p, 2)
                } else {
                    sample(p, 0)
                };
                heights.push(grey * height_scale);
            }
        }
        Self::new(w, h, cell, origin, heights)
    }

    /// Deterministic rough ground for the "rough" evaluation scenario:
    /// `size × size` samples centred on the origin, four octaves of value
    /// noise (smoothstep-interpolated lattice values from a hash of seed,
    /// octave and lattice point; wavelengths 16, 8, 4 and 2 samples),
    /// heights within ±`amplitude`. The same seed always gives the same
    /// ground, on every platform (integer hashing, no global state).
    pub fn rough(seed: u64, size: usize, cell: f32, amplitude: f32) -> Result<Self, Error> {
        check_size(size, size)?;
        if !amplitude.is_finite() {
            return Err(Error::invalid(format!(
                "rough ground amplitude must be finite, got {amplitude}"
            )));
        }
        let octaves = [
            (16.0f64, 0.5333f64),
            (8.0, 0.2667),
            (4.0, 0.1333),
            (2.0, 0.0667),
        ];
        let mut heights = Vec::with_capacity(size * size);
        for z in 0..size {
            for x in 0..size {
                let mut h = 0.0f64;
                for (o, &(wave, weight)) in octaves.iter().enumerate() {
                    h += weight * value_noise(seed, o as u64, x as f64 / wave, z as f64 / wave);
                }
                heights.push((h * amplitude as f64) as f32);
            }
        }
        let half = (size - 1) as f32 * cell * 0.5;
        Self::new(size, size, cell, Vec2::splat(-half), heights)
    }

    pub fn size(&self) -> (usize, usize) {
        (self.nx, self.nz)
    }

    pub fn cell(&self) -> f32 {
        self.cell
    }

    pub fn origin(&self) -> Vec2 {
        self.origin
    }

    /// The stored sample at grid point (x, z).
    pub fn sample(&self, x: usize, z: usize) -> Option<f32> {
        (x < self.nx && z < self.nz).then(|| self.heights[z * self.nx + x])
    }

    /// The bilinear surface height at world (x, z), `None` outside the grid.
    pub fn height(&self, x: f32, z: f32) -> Option<f32> {
        let (ix, iz, u, v) = self.locate(x as f64, z as f64)?;
        let [a, b, c, d] = self.patch(ix, iz);
        Some((a + b * u + c * v + d * u * v) as f32)
    }

    /// The unit surface normal at world (x, z), from the bilinear gradient.
    pub fn normal(&self, x: f32, z: f32) -> Option<Vec3> {
        let (ix, iz, u, v) = self.locate(x as f64, z as f64)?;
        Some(self.patch_normal(ix, iz, u, v))
    }

    /// Two triangles per cell (split along the (0,0)–(1,1) diagonal): the
    /// same samples as a mesh, for levels and for benchmarking the BVH.
    pub fn to_mesh(&self) -> Result<TriMesh, Error> {
        let mut positions = Vec::with_capacity(self.heights.len());
        for z in 0..self.nz {
            for x in 0..self.nx {
                positions.push(Vec3::new(
                    self.origin.x + x as f32 * self.cell,
                    self.heights[z * self.nx + x],
                    self.origin.y + z as f32 * self.cell,
                ));
            }
        }
        let mut indices = Vec::with_capacity((self.nx - 1) * (self.nz - 1) * 6);
        for z in 0..self.nz - 1 {
            for x in 0..self.nx - 1 {
                let i = (z * self.nx + x) as u32;
                let (r, d, rd) = (i + 1, i + self.nx as u32, i + self.nx as u32 + 1);
                indices.extend_from_slice(&[i, d, rd, i, rd, r]);
            }
        }
        TriMesh::new(&positions, &indices)
    }

    /// Cell and local coordinates of world (x, z); `None` outside.
    fn locate(&self, x: f64, z: f64) -> Option<(usize, usize, f64, f64)> {
        let gx = (x - self.origin.x as f64) / self.cell as f64;
        let gz = (z - self.origin.y as f64) / self.cell as f64;
        let (mx, mz) = ((self.nx - 1) as f64, (self.nz - 1) as f64);
        if !(gx >= 0.0 && gx <= mx && gz >= 0.0 && gz <= mz) {
            return None;
        }
        let ix = (gx.floor() as usize).min(self.nx - 2);
        let iz = (gz.floor() as usize).min(self.nz - 2);
        Some((ix, iz, gx - ix as f64, gz - iz as f64))
    }

    /// Bilinear coefficients of cell (ix, iz): h = a + b u + c v + d u v.
    fn patch(&self, ix: usize, iz: usize) -> [f64; 4] {
        let at = |x: usize, z: usize| self.heights[z * self.nx + x] as f64;
        let (h00, h10, h01, h11) = (
            at(ix, iz),
            at(ix + 1, iz),
            at(ix, iz + 1),
            at(ix + 1, iz + 1),
        );
        [h00, h10 - h00, h01 - h00, h00 - h10 - h01 + h11]
    }

    fn patch_normal(&self, ix: usize, iz: usize, u: f64, v: f64) -> Vec3 {
        let [_, b, c, d] = self.patch(ix, iz);
        let (u, v) = (u.clamp(0.0, 1.0), v.clamp(0.0, 1.0));
        let cell = self.cell as f64;
        let dhdx = (b + d * v) / cell;
        let dhdz = (c + d * u) / cell;
        DVec3::new(-dhdx, 1.0, -dhdz).normalize().as_vec3()
    }

    /// Smallest t in `[ta, tb]` where the ray reaches the surface of cell
    /// (ix, iz). `g` is the origin in grid units (x, y in metres, z), `dg`
    /// the direction per metre of t.
    fn cell_hit(&self, ix: usize, iz: usize, g: DVec3, dg: DVec3, ta: f64, tb: f64) -> Option<f64> {
        let [a, b, c, d] = self.patch(ix, iz);
        let (u0, v0) = (g.x - ix as f64, g.z - iz as f64);
        let (du, dv) = (dg.x, dg.z);
        // f(t) = ray height − surface height = qa t² + qb t + qc.
        let qa = -d * du * dv;
        let qb = dg.y - (b * du + c * dv + d * (u0 * dv + v0 * du));
        let qc = g.y - (a + b * u0 + c * v0 + d * u0 * v0);
        let f = |t: f64| (qa * t + qb) * t + qc;
        let df = |t: f64| 2.0 * qa * t + qb;
        // Already on (or within ON_SURFACE below) the surface: a hit now if
        // moving into it; if moving out (a foot on the ground casting
        // upwards), only a later downward crossing counts.
        let leaving = f(ta) <= 0.0;
        if leaving && df(ta) <= 0.0 {
            return Some(ta);
        }
        let slack = 1e-9 * (1.0 + tb.abs());
        let mut best: Option<f64> = None;
        let mut consider = |t: f64| {
            if leaving && (t <= ta + slack || df(t) > 0.0) {
                return;
            }
            if t.is_finite() && t >= ta - slack && t <= tb + slack {
                let t = t.clamp(ta, tb);
                if best.is_none_or(|b| t < b) {
                    best = Some(t);
                }
            }
        };
        if qa == 0.0 {
            if qb != 0.0 {
                consider(-qc / qb);
            }
        } else {
            let disc = qb * qb - 4.0 * qa * qc;
            if disc >= 0.0 {
                let q = -0.5 * (qb + disc.sqrt().copysign(qb));
                if q != 0.0 {
                    consider(qc / q);
                }
                consider(q / qa);
            }
        }
        if best.is_none() && !leaving && f(tb) <= 0.0 {
            // Rounding lost a root that the sign change proves: bisect.
            let (mut lo, mut hi) = (ta, tb);
            for _ in 0..64 {
                let mid = 0.5 * (lo + hi);
                if f(mid) > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            best = Some(hi);
        }
        best
    }
}

impl Ground for Heightfield {
    fn raycast(&self, ray: &Ray) -> Option<Hit> {
        let ray = ray.normalized()?;
        let cell = self.cell as f64;
        let o = ray.origin.as_dvec3();
        let d = ray.dir.as_dvec3();
        // Grid units in x/z (one per cell), metres in y; t stays metres.
        let g = DVec3::new(
            (o.x - self.origin.x as f64) / cell,
            o.y,
            (o.z - self.origin.y as f64) / cell,
        );
        let dg = DVec3::new(d.x / cell, d.y, d.z / cell);
        if let Some(h) = self.height(ray.origin.x, ray.origin.z) {
            if o.y < h as f64 - ON_SURFACE {
                return None; // starts inside the ground
            }
        }
        // Clip to the slab [0, nx-1] × [min_h, max_h] × [0, nz-1].
        let lo = DVec3::new(0.0, self.min_h as f64, 0.0);
        let hi = DVec3::new(
            (self.nx - 1) as f64,
            self.max_h as f64,
            (self.nz - 1) as f64,
        );
        let (mut t0, mut t1) = (0.0f64, ray.max as f64);
        let mut entry_axis = None;
        for k in 0..3 {
            if dg[k] == 0.0 {
                if g[k] < lo[k] || g[k] > hi[k] {
                    return None;
                }
                continue;
            }
            let (mut ta, mut tb) = ((lo[k] - g[k]) / dg[k], (hi[k] - g[k]) / dg[k]);
            if ta > tb {
                std::mem::swap(&mut ta, &mut tb);
            }
            if ta > t0 {
                t0 = ta;
                entry_axis = Some(k);
            }
            t1 = t1.min(tb);
        }
        if t0 > t1 {
            return None;
        }
        let at = |t: f64| g + dg * t;
        let p0 = at(t0);
        let (mx, mz) = (self.nx - 2, self.nz - 2);
        let mut ix = (p0.x.floor().max(0.0) as usize).min(mx);
        let mut iz = (p0.z.floor().max(0.0) as usize).min(mz);

        let hit = |t: f64, ix: usize, iz: usize, side: Option<usize>| {
            let p = at(t);
            let normal = match side {
                // Entered the solid slab through a side or the bottom.
                Some(k) => {
                    let mut n = Vec3::ZERO;
                    n[k] = -(dg[k].signum() as f32);
                    n
                }
                None => self.patch_normal(ix, iz, p.x - ix as f64, p.z - iz as f64),
            };
            Hit {
                point: (o + d * t).as_vec3(),
                normal,
                distance: t as f32,
            }
        };

        // Entering below the surface through a side face or the bottom.
        if t0 > 0.0 {
            let [a, b, c, dd] = self.patch(ix, iz);
            let (u, v) = (
                (p0.x - ix as f64).clamp(0.0, 1.0),
                (p0.z - iz as f64).clamp(0.0, 1.0),
            );
            if p0.y < a + b * u + c * v + dd * u * v - ON_SURFACE {
                return Some(hit(t0, ix, iz, entry_axis));
            }
        }

        // 2D DDA over the cells the x/z projection crosses.
        let step = |dv: f64| -> (i64, f64) {
            if dv > 0.0 {
                (1, 1.0 / dv)
            } else if dv < 0.0 {
                (-1, -1.0 / dv)
            } else {
                (0, f64::INFINITY)
            }
        };
        let (sx, dtx) = step(dg.x);
        let (sz, dtz) = step(dg.z);
        let next = |i: usize, s: i64, gc: f64, dc: f64| -> f64 {
            match s {
                1 => (i as f64 + 1.0 - gc) / dc,
                -1 => (i as f64 - gc) / dc,
                _ => f64::INFINITY,
            }
        };
        let mut tmx = next(ix, sx, g.x, dg.x);
        let mut tmz = next(iz, sz, g.z, dg.z);
        let mut t = t0;
        // Each step crosses one grid line: at most nx + nz steps.
        for _ in 0..(self.nx + self.nz + 2) {
            let end = tmx.min(tmz).min(t1).max(t);
            // Cheap cull: skip the cell if the ray stays above its top.
            let top = {
                let at = |x: usize, z: usize| self.heights[z * self.nx + x];
                at(ix, iz)
                    .max(at(ix + 1, iz))
                    .max(at(ix, iz + 1))
                    .max(at(ix + 1, iz + 1)) as f64
            };
            let (ya, yb) = (at(t).y, at(end).y);
            if ya.min(yb) <= top {
                if let Some(th) = self.cell_hit(ix, iz, g, dg, t, end) {
                    return Some(hit(th, ix, iz, None));
                }
            }
            if end >= t1 {
                break;
            }
            if tmx < tmz {
                let n = ix as i64 + sx;
                if n < 0 || n > mx as i64 {
                    break;
                }
                ix = n as usize;
                tmx += dtx;
            } else {
                let n = iz as i64 + sz;
                if n < 0 || n > mz as i64 {
                    break;
                }
                iz = n as usize;
                tmz += dtz;
            }
            t = end;
        }
        None
    }

    fn bounds(&self) -> Aabb {
        let far = Vec2::new(
            self.origin.x + (self.nx - 1) as f32 * self.cell,
            self.origin.y + (self.nz - 1) as f32 * self.cell,
        );
        Aabb::new(
            Vec3::new(self.origin.x, self.min_h, self.origin.y),
            Vec3::new(far.x, self.max_h, far.y),
        )
    }

    /// The cells under the region (in x/z), each split into k × k
    /// sub-cells of two triangles with their corners on the bilinear
    /// surface. Two triangles over a bilinear patch h = a + b·u + c·v +
    /// d·u·v stray at most |d| / 4 from it, and a sub-cell's twist is
    /// d / k², so k = ⌈√(max |d| / 4 tolerance)⌉ over the cells drawn.
    /// The slab's sides and bottom are left out: nothing stands on them.
    fn tessellate(&self, region: &Aabb, tolerance: f32) -> Result<Tessellation, Error> {
        check_request(region, tolerance)?;
        let cell = self.cell as f64;
        let range = |lo: f32, hi: f32, origin: f32, cells: usize| -> Option<(usize, usize)> {
            let a = ((lo - origin) as f64 / cell).floor();
            let b = ((hi - origin) as f64 / cell).ceil();
            if b < 0.0 || a > cells as f64 {
                return None;
            }
            let a = a.max(0.0) as usize;
            let b = (b.min(cells as f64) as usize).max(a + 1).min(cells);
            (a < b).then_some((a, b))
        };
        let (Some((x0, x1)), Some((z0, z1))) = (
            range(region.min.x, region.max.x, self.origin.x, self.nx - 1),
            range(region.min.z, region.max.z, self.origin.y, self.nz - 1),
        ) else {
            return Ok(Tessellation::default());
        };
        let mut twist = 0.0f64;
        for iz in z0..z1 {
            for ix in x0..x1 {
                twist = twist.max(self.patch(ix, iz)[3].abs());
            }
        }
        let k = (twist / (4.0 * tolerance as f64)).sqrt().ceil().max(1.0);
        let (cx, cz) = (x1 - x0, z1 - z0);
        let triangles = (cx * cz) as f64 * k * k * 2.0;
        check_budget(triangles.min(usize::MAX as f64) as usize)?;
        let k = k as usize;
        let (vx, vz) = (cx * k + 1, cz * k + 1);
        let mut out = Tessellation {
            positions: Vec::with_capacity(vx * vz),
            normals: Vec::with_capacity(vx * vz),
            indices: Vec::with_capacity(triangles as usize * 3),
        };
        // Fine grid point g (0..=cells·k) → its cell and the local
        // coordinate in it; every vertex is computed once, from one cell,
        // so neighbouring cells share it exactly.
        let split = |g: usize, cells: usize| {
            let c = (g / k).min(cells - 1);
            (c, (g - c * k) as f64 / k as f64)
        };
        for gz in 0..vz {
            let (cj, v) = split(gz, cz);
            for gx in 0..vx {
                let (ci, u) = split(gx, cx);
                let (ix, iz) = (x0 + ci, z0 + cj);
                let [a, b, c, d] = self.patch(ix, iz);
                let p = Vec3::new(
                    (self.origin.x as f64 + (ix as f64 + u) * cell) as f32,
                    (a + b * u + c * v + d * u * v) as f32,
                    (self.origin.y as f64 + (iz as f64 + v) * cell) as f32,
                );
                out.vertex(p, self.patch_normal(ix, iz, u, v));
            }
        }
        for gz in 0..vz - 1 {
            for gx in 0..vx - 1 {
                // As `to_mesh`: counter-clockwise seen from above.
                let i = (gz * vx + gx) as u32;
                let (r, d, rd) = (i + 1, i + vx as u32, i + vx as u32 + 1);
                out.triangle(i, d, rd);
                out.triangle(i, rd, r);
            }
        }
        Ok(out)
    }
}

fn check_size(nx: usize, nz: usize) -> Result<(), Error> {
    if nx < 2 || nz < 2 || nx > MAX_SIDE || nz > MAX_SIDE {
        return Err(Error::invalid(format!(
            "heightfield must be between 2×2 and {MAX_SIDE}×{MAX_SIDE} samples, got {nx}×{nz}"
        )));
    }
    Ok(())
}

/// SplitMix64 finaliser: a well-mixed 64-bit hash.
fn mix(mut z: u64) -> u64 {
    z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A lattice value in [-1, 1] for (seed, octave, x, z).
fn lattice(seed: u64, octave: u64, x: i64, z: i64) -> f64 {
    let h = mix(mix(mix(seed ^ octave.wrapping_mul(0xA24B_AED4_963E_E407)) ^ x as u64) ^ z as u64);
    (h >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
}

fn value_noise(seed: u64, octave: u64, x: f64, z: f64) -> f64 {
    let (fx, fz) = (x.floor(), z.floor());
    let (ix, iz) = (fx as i64, fz as i64);
    let s = |t: f64| t * t * (3.0 - 2.0 * t);
    let (u, v) = (s(x - fx), s(z - fz));
    let l = |dx: i64, dz: i64| lattice(seed, octave, ix + dx, iz + dz);
    let a = l(0, 0) + (l(1, 0) - l(0, 0)) * u;
    let b = l(0, 1) + (l(1, 1) - l(0, 1)) * u;
    a + (b - a) * v
}

#[cfg(test)]
mod tests {
    use super::*;

    /// 3×3 samples, cell 2 m, origin (10, 20).
    fn small() -> Heightfield {
        #[rustfmt::skip]
        let h = vec![
            0.0, 1.0, 2.0,
            1.0, 3.0, 0.0,
            2.0, 0.0, 4.0,
        ];
        Heightfield::new(3, 3, 2.0, Vec2::new(10.0, 20.0), h).unwrap()
    }

    fn down(hf: &Heightfield, x: f32, z: f32) -> Option<Hit> {
        hf.raycast(&Ray::new(Vec3::new(x, 50.0, z), Vec3::NEG_Y, 100.0))
    }

    #[test]
    fn tessellation_follows_the_bilinear_surface_within_tolerance() {
        let hf = Heightfield::rough(7, 40, 0.25, 0.2).unwrap();
        let region = Aabb::new(Vec3::new(-2.0, -1.0, -3.0), Vec3::new(1.5, 1.0, 2.0));
        let tol = 5e-4;
        let t = hf.tessellate(&region, tol).unwrap();
        let mesh = t.to_trimesh().unwrap();
        // The field starts at −4.875: the region touches cells 11..26 in x
        // and 7..28 in z, each split into more than two triangles.
        let cells = 15 * 21;
        assert!(t.triangle_count() > 2 * cells, "{}", t.triangle_count());
        assert_eq!(t.triangle_count() % (2 * cells), 0);
        let mut worst = 0.0f32;
        for iz in 0..=200 {
            for ix in 0..=140 {
                let (x, z) = (-2.0 + ix as f32 * 0.025, -3.0 + iz as f32 * 0.025);
                let ray = Ray::new(Vec3::new(x, 5.0, z), Vec3::NEG_Y, 10.0);
                let drawn = mesh.raycast(&ray).expect("the region is covered").point.y;
                worst = worst.max((drawn - hf.height(x, z).unwrap()).abs());
            }
        }
        assert!(worst <= tol, "{worst}");
        // The plain two triangles per cell would not have been enough.
        let coarse = hf.to_mesh().unwrap();
        let mut coarse_worst = 0.0f32;
        for iz in 0..=200 {
            for ix in 0..=140 {
                let (x, z) = (-2.0 + ix as f32 * 0.025, -3.0 + iz as f32 * 0.025);
                let ray = Ray::new(Vec3::new(x, 5.0, z), Vec3::NEG_Y, 10.0);
                let y = coarse.raycast(&ray).unwrap().point.y;
                coarse_worst = coarse_worst.max((y - hf.height(x, z).unwrap()).abs());
            }
        }
        assert!(coarse_worst > tol, "{coarse_worst}");
        for (tri, n) in t.indices.chunks_exact(3).zip(0..) {
            let [a, b, c] = [0, 1, 2].map(|k| t.positions[tri[k] as usize]);
            assert!((b - a).cross(c - a).y > 0.0, "triangle {n} faces up");
        }
        assert!(t
            .normals
            .iter()
            .all(|n| (n.length() - 1.0).abs() < 1e-5 && n.y > 0.0));
        // Outside the grid: nothing to draw.
        let away = Aabb::new(Vec3::splat(100.0), Vec3::splat(101.0));
        assert!(hf.tessellate(&away, tol).unwrap().is_empty());
        assert!(
            hf.tessellate(&region, 1e-12).is_err(),
            "over the triangle budget"
        );
    }

    #[test]
    fn downward_ray_equals_bilinear_height() {
        let hf = small();
        // Cell (0,0) centre: mean of 0, 1, 1, 3 = 1.25.
        assert!((down(&hf, 11.0, 21.0).unwrap().point.y - 1.25).abs() < 1e-4);
        // Cell (1,1) centre: mean of 3, 0, 0, 4 = 1.75.
        assert!((down(&hf, 13.0, 23.0).unwrap().point.y - 1.75).abs() < 1e-4);
        // Edge midpoint between samples (1,0)=1 and (1,1)=3 → 2.
        assert!((down(&hf, 12.0, 21.0).unwrap().point.y - 2.0).abs() < 1e-4);
        // u = 0.25, v = 0.5 in cell (1,0): h00=1 h10=2 h01=3 h11=0:
        // 1 + 1·.25 + 2·.5 + (1-2-3+0)·.125 = 1.75.
        let h = down(&hf, 12.5, 21.0).unwrap();
        assert!((h.point.y - 1.75).abs() < 1e-4, "{h:?}");
        assert!((h.distance - 48.25).abs() < 1e-4);
        // Sample points themselves, including the far corner.
        assert!((down(&hf, 14.0, 24.0).unwrap().point.y - 4.0).abs() < 1e-4);
        assert!((down(&hf, 10.0, 20.0).unwrap().point.y - 0.0).abs() < 1e-4);
        assert_eq!(
            hf.height(12.5, 21.0).map(|h| (h * 1e4).round()),
            Some(17500.0)
        );
        // Outside: nothing.
        assert!(down(&hf, 9.9, 21.0).is_none());
        assert!(down(&hf, 12.0, 24.1).is_none());
    }

    #[test]
    fn oblique_rays_land_on_the_surface() {
        let hf = Heightfield::rough(7, 33, 0.5, 1.0).unwrap();
        let mut state = 0x1234_5678_9ABC_DEF0u64;
        let mut rnd = || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 40) as f32 / (1u64 << 24) as f32
        };
        let mut hits = 0;
        for _ in 0..300 {
            let o = Vec3::new(rnd() * 20.0 - 10.0, 3.0 + rnd(), rnd() * 20.0 - 10.0);
            let d = Vec3::new(rnd() - 0.5, -rnd() - 0.05, rnd() - 0.5);
            if let Some(h) = hf.raycast(&Ray::new(o, d, 100.0)) {
                hits += 1;
                if h.normal.y > 0.0 {
                    let s = hf.height(h.point.x, h.point.z).unwrap();
                    assert!((h.point.y - s).abs() < 1e-4, "{h:?} vs {s}");
                }
            }
            // Dense sampling: the first sample inside the slab (below the
            // surface, above its bottom) must come at or after the
            // reported hit (no misses, no late hits).
            let dn = d.normalize();
            let bottom = hf.bounds().min.y;
            let first_below = (0..6000).map(|k| k as f32 * 0.005).find(|&t| {
                let p = o + dn * t;
                p.y >= bottom && hf.height(p.x, p.z).is_some_and(|s| p.y < s - 1e-3)
            });
            if let Some(tb) = first_below {
                let h = hf.raycast(&Ray::new(o, d, 100.0)).expect("missed");
                assert!(h.distance <= tb + 1e-4, "{h:?} vs sample {tb}");
                assert!(h.distance >= tb - 0.02, "{h:?} early vs sample {tb}");
            }
        }
        assert!(hits > 100, "{hits}");
    }

    #[test]
    fn grazing_ray_across_thin_ridge_is_not_missed() {
        // A flat field at 0 with one sample at 1 m: a narrow peak.
        let n = 65;
        let mut h = vec![0.0; n * n];
        h[32 * n + 32] = 1.0;
        let hf = Heightfield::new(n, n, 1.0, Vec2::ZERO, h).unwrap();
        // Nearly horizontal ray over the peak, 0.999 m up at the peak.
        let o = Vec3::new(0.0, 1.0, 32.0);
        let d = Vec3::new(1.0, -0.001 / 32.0, 0.0);
        let hit = hf.raycast(&Ray::new(o, d, 200.0)).expect("ridge missed");
        assert!(hit.point.x < 32.0 && hit.point.x > 31.0, "{hit:?}");
        let s = hf.height(hit.point.x, hit.point.z).unwrap();
        assert!((hit.point.y - s).abs() < 1e-4);
        // Just above the peak: passes, and then nothing.
        let o = Vec3::new(0.0, 1.001, 32.0);
        assert!(hf.raycast(&Ray::new(o, Vec3::X, 200.0)).is_none());
        // A diagonal ray that crosses the peak cell only at a corner region.
        let o = Vec3::new(20.0, 0.9, 20.0);
        let d = Vec3::new(1.0, 0.0, 1.0);
        let hit = hf.raycast(&Ray::new(o, d, 200.0)).expect("diagonal missed");
        assert!((hit.point.x - hit.point.z).abs() < 1e-4);
        assert!(hit.point.x > 31.0 && hit.point.x < 32.0);
    }

    #[test]
    fn dip_inside_one_cell_is_found() {
        // h = u·v on one cell: along the anti-diagonal the surface rises to
        // 0.25 mid-cell and is 0 at both ends, so a ray at 0.2 enters and
        // leaves the cell above the surface but dips under it in between.
        let hf = Heightfield::new(2, 2, 1.0, Vec2::ZERO, vec![0.0, 0.0, 0.0, 1.0]).unwrap();
        let d = Vec3::new(-1.0, 0.0, 1.0);
        let h = hf
            .raycast(&Ray::new(Vec3::new(1.0, 0.2, 0.0), d, 10.0))
            .expect("dip missed");
        let s = (1.0 - (1.0f32 - 0.8).sqrt()) / 2.0;
        assert!(
            (h.point - Vec3::new(1.0 - s, 0.2, s)).length() < 1e-5,
            "{h:?}"
        );
        assert!((h.distance - s * 2f32.sqrt()).abs() < 1e-5);
        // Normal from the gradient (v, u) at that point.
        let n = Vec3::new(-s, 1.0, -(1.0 - s)).normalize();
        assert!((h.normal - n).length() < 1e-5, "{h:?}");
        // Reversed direction: the other side of the bump.
        let h = hf
            .raycast(&Ray::new(Vec3::new(0.0, 0.2, 1.0), -d, 10.0))
            .expect("dip missed");
        assert!(
            (h.point - Vec3::new(s, 0.2, 1.0 - s)).length() < 1e-5,
            "{h:?}"
        );
        // Just above the bump's top along that line: a miss.
        assert!(hf
            .raycast(&Ray::new(Vec3::new(1.0, 0.2501, 0.0), d, 10.0))
            .is_none());
    }

    #[test]
    fn tilted_plane_normals() {
        // h = 0.3 x − 0.2 z: bilinear is exact, normal ∝ (−0.3, 1, 0.2).
        let n = 9;
        let cell = 0.75;
        let mut hs = Vec::new();
        for z in 0..n {
            for x in 0..n {
                hs.push(0.3 * x as f32 * cell - 0.2 * z as f32 * cell);
            }
        }
        let hf = Heightfield::new(n, n, cell, Vec2::ZERO, hs).unwrap();
        let expect = Vec3::new(-0.3, 1.0, 0.2).normalize();
        for &(x, z) in &[(0.1, 0.1), (3.0, 2.2), (5.9, 5.9), (1.5, 4.5)] {
            let h = down(&hf, x, z).unwrap();
            assert!((h.normal - expect).length() < 1e-5, "{h:?}");
            assert!((h.point.y - (0.3 * x - 0.2 * z)).abs() < 1e-4);
            assert!((hf.normal(x, z).unwrap() - expect).length() < 1e-5);
        }
    }

    #[test]
    fn inside_and_degenerate() {
        let hf = small();
        // Below the surface: inside.
        assert!(hf
            .raycast(&Ray::new(Vec3::new(11.0, 0.5, 21.0), Vec3::NEG_Y, 10.0))
            .is_none());
        // Standing exactly on it: hit at distance 0.
        let h = hf
            .raycast(&Ray::new(Vec3::new(11.0, 1.25, 21.0), Vec3::NEG_Y, 10.0))
            .unwrap();
        assert!(h.distance.abs() < 1e-4);
        // Standing on it and casting upwards: nothing above.
        assert!(hf
            .raycast(&Ray::new(Vec3::new(11.0, 1.25, 21.0), Vec3::Y, 10.0))
            .is_none());
        for r in [
            Ray::new(Vec3::new(11.0, 5.0, 21.0), Vec3::ZERO, 10.0),
            Ray::new(Vec3::new(f32::NAN, 5.0, 21.0), Vec3::NEG_Y, 10.0),
            Ray::new(Vec3::new(11.0, 5.0, 21.0), Vec3::NEG_Y, -1.0),
            Ray::new(Vec3::new(11.0, 5.0, 21.0), Vec3::NEG_Y, 1.0),
        ] {
            assert!(hf.raycast(&r).is_none(), "{r:?}");
        }
        // From the side, below the top: hits the side wall.
        let h = hf
            .raycast(&Ray::new(Vec3::new(0.0, 0.5, 23.9), Vec3::X, 100.0))
            .unwrap();
        assert!((h.point.x - 10.0).abs() < 1e-4);
        assert_eq!(h.normal, Vec3::NEG_X);
    }

    #[test]
    fn bad_sizes_are_errors() {
        assert!(Heightfield::new(1, 5, 1.0, Vec2::ZERO, vec![0.0; 5]).is_err());
        assert!(Heightfield::new(2, 2, 1.0, Vec2::ZERO, vec![0.0; 3]).is_err());
        assert!(Heightfield::new(2, 2, 0.0, Vec2::ZERO, vec![0.0; 4]).is_err());
        assert!(Heightfield::new(2, 2, 1.0, Vec2::ZERO, vec![0.0, f32::NAN, 0.0, 0.0]).is_err());
        assert!(Heightfield::new(5000, 2, 1.0, Vec2::ZERO, vec![]).is_err());
        assert!(Heightfield::new(usize::MAX, usize::MAX, 1.0, Vec2::ZERO, vec![]).is_err());
        assert!(Heightfield::rough(1, 100_000, 1.0, 1.0).is_err());
        let e = Heightfield::new(1, 1, 1.0, Vec2::ZERO, vec![0.0]).unwrap_err();
        assert!(matches!(e, Error::Invalid(m) if m.contains("2×2")));
    }

    #[test]
    fn rough_is_deterministic_and_bounded() {
        let a = Heightfield::rough(42, 64, 0.25, 0.3).unwrap();
        let b = Heightfield::rough(42, 64, 0.25, 0.3).unwrap();
        let c = Heightfield::rough(43, 64, 0.25, 0.3).unwrap();
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert!(a.heights.iter().all(|h| h.abs() <= 0.3));
        let spread = a.max_h - a.min_h;
        assert!(spread > 0.1, "{spread}");
        // Centred on the origin.
        let bb = a.bounds();
        assert!((bb.min.x + bb.max.x).abs() < 1e-5);
    }
}
