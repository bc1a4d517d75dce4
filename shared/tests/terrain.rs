//! Terrain: the BVH against brute force, PNG heightmaps, glTF levels and
//! hostile inputs.

use footfall::terrain::{shapes, Aabb, Compound, Ground, Heightfield, Plane, Ray, TriMesh};
use footfall::Error;
use glam::{Vec2, Vec3};
use gltf::json::{
    self as json,
    accessor::{ComponentType, GenericComponentType, Type},
    validation::{Checked::Valid, USize64},
    Index,
};

struct XorShift(u64);

impl XorShift {
    fn next(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
    fn range(&mut self, lo: f32, hi: f32) -> f32 {
        lo + (hi - lo) * self.next()
    }
    fn dir(&mut self) -> Vec3 {
        loop {
            let v = Vec3::new(
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
                self.range(-1.0, 1.0),
            );
            let l = v.length();
            if l > 0.1 && l <= 1.0 {
                return v / l;
            }
        }
    }
}

fn check_against_brute(mesh: &TriMesh, rng: &mut XorShift, n: usize, half: f32) -> usize {
    let mut hits = 0;
    for i in 0..n {
        let origin = Vec3::new(
            rng.range(-half, half),
            rng.range(-1.0, 4.0),
            rng.range(-half, half),
        );
        // Half the rays point downwards, as footprint probes do.
        let dir = if i % 2 == 0 {
            rng.dir()
        } else {
            let d = rng.dir();
            Vec3::new(d.x * 0.3, -d.y.abs() - 0.2, d.z * 0.3).normalize()
        };
        let max = if i % 5 == 0 {
            rng.range(0.1, 3.0)
        } else {
            100.0
        };
        let ray = Ray::new(origin, dir, max);
        let a = mesh.raycast(&ray);
        let b = mesh.raycast_brute(&ray);
        assert_eq!(a, b, "ray {i}: {ray:?}");
        if let Some(h) = a {
            hits += 1;
            assert!(h.distance <= max && h.distance >= 0.0);
            assert!((h.normal.length() - 1.0).abs() < 1e-5);
            assert!(h.normal.dot(dir) <= 0.0, "normal faces the ray");
        }
    }
    hits
}

#[test]
fn bvh_nearest_hit_equals_brute_force() {
    let mut rng = XorShift(0x9E37_79B9_7F4A_7C15);
    let ground = Heightfield::rough(3, 48, 0.25, 0.8)
        .unwrap()
        .to_mesh()
        .unwrap();
    assert_eq!(ground.len(), 47 * 47 * 2);
    assert!(ground.bvh_depth() <= 12, "{}", ground.bvh_depth());
    let hits = check_against_brute(&ground, &mut rng, 1000, 7.0);
    assert!(hits > 300, "{hits}");
    // Overlapping crates: many coplanar faces and ties.
    let scene = shapes::boxes(5.0, &shapes::crates(9, 60, 4.0).unwrap()).unwrap();
    let hits = check_against_brute(&scene, &mut rng, 1000, 5.0);
    assert!(hits > 300, "{hits}");
}

#[test]
fn bvh_is_deterministic() {
    let a = Heightfield::rough(11, 20, 0.5, 1.0)
        .unwrap()
        .to_mesh()
        .unwrap();
    let b = Heightfield::rough(11, 20, 0.5, 1.0)
        .unwrap()
        .to_mesh()
        .unwrap();
    assert_eq!(a, b);
}

fn encode_png(w: u32, h: u32, color: png::ColorType, depth: png::BitDepth, data: &[u8]) -> Vec<u8> {
    let mut out = Vec::new();
    {
        let mut enc = png::Encoder::new(&mut out, w, h);
        enc.set_color(color);
        enc.set_depth(depth);
        let mut wr = enc.write_header().unwrap();
        wr.write_image_data(data).unwrap();
    }
    out
}

#[test]
fn png_heightmap_gives_expected_heights() {
    use png::{BitDepth, ColorType};
    // 3 × 2, 8-bit grey: row 0 = 0, 51, 255; row 1 = 102, 204, 0.
    let bytes = encode_png(
        3,
        2,
        ColorType::Grayscale,
        BitDepth::Eight,
        &[0, 51, 255, 102, 204, 0],
    );
    let hf = Heightfield::from_png(&bytes, 1.0, Vec2::ZERO, 10.0).unwrap();
    assert_eq!(hf.size(), (3, 2));
    let expect = [0.0, 2.0, 10.0, 4.0, 8.0, 0.0];
    for z in 0..2 {
        for x in 0..3 {
            let s = hf.sample(x, z).unwrap();
            assert!((s - expect[z * 3 + x]).abs() < 1e-5, "({x},{z}) {s}");
        }
    }
    // The surface between samples is bilinear: centre of cell (0,0).
    let h = hf
        .raycast(&Ray::new(Vec3::new(0.5, 20.0, 0.5), Vec3::NEG_Y, 50.0))
        .unwrap();
    assert!((h.point.y - 3.5).abs() < 1e-4, "{h:?}");

    // 16-bit grey, big-endian: 0, 32768, 65535 → 0, ~0.5, 1.
    let bytes = encode_png(
        3,
        2,
        ColorType::Grayscale,
        BitDepth::Sixteen,
        &[0, 0, 128, 0, 255, 255, 255, 255, 128, 0, 0, 0],
    );
    let hf = Heightfield::from_png(&bytes, 0.5, Vec2::new(1.0, 2.0), 2.0).unwrap();
    assert!((hf.sample(1, 0).unwrap() - 2.0 * 32768.0 / 65535.0).abs() < 1e-5);
    assert_eq!(hf.sample(2, 0), Some(2.0));
    assert_eq!(hf.height(2.0, 2.0), Some(2.0));

    // RGB by luminance: pure green is 0.7152.
    let bytes = encode_png(
        2,
        2,
        ColorType::Rgb,
        BitDepth::Eight,
        &[0, 255, 0, 255, 255, 255, 0, 0, 0, 0, 0, 255],
    );
    let hf = Heightfield::from_png(&bytes, 1.0, Vec2::ZERO, 1.0).unwrap();
    assert!((hf.sample(0, 0).unwrap() - 0.7152).abs() < 1e-4);
    assert!((hf.sample(1, 0).unwrap() - 1.0).abs() < 1e-4);
    assert!((hf.sample(1, 1).unwrap() - 0.0722).abs() < 1e-4);
}

#[test]
fn bad_png_is_an_error() {
    use png::{BitDepth, ColorType};
    let good = encode_png(4, 4, ColorType::Grayscale, BitDepth::Eight, &[7; 16]);
    assert!(Heightfield::from_png(&good, 1.0, Vec2::ZERO, 1.0).is_ok());
    for cut in [0, 8, 20, 33, good.len() / 2, good.len() - 13] {
        let r = Heightfield::from_png(&good[..cut], 1.0, Vec2::ZERO, 1.0);
        assert!(matches!(r, Err(Error::Invalid(_))), "cut at {cut}: {r:?}");
    }
    // Every byte corrupted in turn: errors or (rarely) other heights,
    // never a panic.
    let mut errors = 0;
    for i in 0..good.len() {
        let mut bad = good.clone();
        bad[i] ^= 0xA5;
        errors += Heightfield::from_png(&bad, 1.0, Vec2::ZERO, 1.0).is_err() as usize;
    }
    assert!(errors > good.len() / 2, "{errors} of {}", good.len());
    let garbage: Vec<u8> = (0..200u32).map(|i| (i * 37 % 251) as u8).collect();
    assert!(Heightfield::from_png(&garbage, 1.0, Vec2::ZERO, 1.0).is_err());
    let mut flipped = good.clone();
    let n = flipped.len();
    flipped[n - 20] ^= 0xFF; // inside the image data: CRC or zlib error
    assert!(Heightfield::from_png(&flipped, 1.0, Vec2::ZERO, 1.0).is_err());
    // Too small and too large.
    let one = encode_png(1, 3, ColorType::Grayscale, BitDepth::Eight, &[1, 2, 3]);
    assert!(Heightfield::from_png(&one, 1.0, Vec2::ZERO, 1.0).is_err());
    let wide = encode_png(
        5000,
        2,
        ColorType::Grayscale,
        BitDepth::Eight,
        &vec![0; 10_000],
    );
    let e = Heightfield::from_png(&wide, 1.0, Vec2::ZERO, 1.0).unwrap_err();
    assert!(e.to_string().contains("4096"), "{e}");
    assert!(Heightfield::from_png(&good, 0.0, Vec2::ZERO, 1.0).is_err());
    assert!(Heightfield::from_png(&good, 1.0, Vec2::ZERO, f32::NAN).is_err());
}

/// A GLB with a unit cube mesh (u16 indices) on a child node translated
/// by (0, 1, 0), under a parent translated by (10, 0, 0) and scaled ×2.
fn box_level() -> Vec<u8> {
    box_level_with(|_| {})
}

/// [`box_level`] with the JSON edited before it is written.
fn box_level_with(edit: impl FnOnce(&mut json::Root)) -> Vec<u8> {
    let mut positions = Vec::new();
    for i in 0..8 {
        let c = |b: u32| if i & b != 0 { 0.5f32 } else { -0.5 };
        positions.extend([c(1), c(2), c(4)]);
    }
    let faces: [[u16; 4]; 6] = [
        [0, 1, 3, 2],
        [4, 6, 7, 5],
        [0, 4, 5, 1],
        [2, 3, 7, 6],
        [0, 2, 6, 4],
        [1, 5, 7, 3],
    ];
    let indices: Vec<u16> = faces
        .iter()
        .flat_map(|f| [f[0], f[1], f[2], f[0], f[2], f[3]])
        .collect();
    let mut data: Vec<u8> = positions
        .iter()
        .flat_map(|v: &f32| v.to_le_bytes())
        .collect();
    let pos_len = data.len();
    data.extend(indices.iter().flat_map(|i| i.to_le_bytes()));
    let idx_len = data.len() - pos_len;
    while data.len() % 4 != 0 {
        data.push(0);
    }
    let mut root = json::Root::default();
    root.asset.version = "2.0".into();
    let buffer = root.push(json::Buffer {
        byte_length: USize64(data.len() as u64),
        name: None,
        uri: None,
        extensions: None,
        extras: Default::default(),
    });
    let view = |offset: usize, len: usize| json::buffer::View {
        buffer,
        byte_length: USize64(len as u64),
        byte_offset: Some(USize64(offset as u64)),
        byte_stride: None,
        name: None,
        target: None,
        extensions: None,
        extras: Default::default(),
    };
    let pv = root.push(view(0, pos_len));
    let iv = root.push(view(pos_len, idx_len));
    let acc =
        |v: Index<json::buffer::View>, count: usize, ct: ComponentType, ty: Type| json::Accessor {
            buffer_view: Some(v),
            byte_offset: None,
            count: USize64(count as u64),
            component_type: Valid(GenericComponentType(ct)),
            extensions: None,
            extras: Default::default(),
            type_: Valid(ty),
            min: Some(json::Value::from(vec![-0.5f32; 3])),
            max: Some(json::Value::from(vec![0.5f32; 3])),
            name: None,
            normalized: false,
            sparse: None,
        };
    let pa = root.push(acc(pv, 8, ComponentType::F32, Type::Vec3));
    let mut ia = acc(iv, indices.len(), ComponentType::U16, Type::Scalar);
    ia.min = None;
    ia.max = None;
    let ia = root.push(ia);
    let mesh = root.push(json::Mesh {
        name: Some("crate".into()),
        primitives: vec![json::mesh::Primitive {
            attributes: [(Valid(json::mesh::Semantic::Positions), pa)]
                .into_iter()
                .collect(),
            indices: Some(ia),
            material: None,
            mode: Valid(json::mesh::Mode::Triangles),
            targets: None,
            extensions: None,
            extras: Default::default(),
        }],
        weights: None,
        extensions: None,
        extras: Default::default(),
    });
    let child = root.push(json::Node {
        mesh: Some(mesh),
        translation: Some([0.0, 1.0, 0.0]),
        ..Default::default()
    });
    let parent = root.push(json::Node {
        children: Some(vec![child]),
        translation: Some([10.0, 0.0, 0.0]),
        scale: Some([2.0, 2.0, 2.0]),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: vec![parent],
    });
    root.scene = Some(scene);
    edit(&mut root);
    let glb = gltf::binary::Glb {
        header: gltf::binary::Header {
            magic: *b"glTF",
            version: 2,
            length: 0,
        },
        json: root.to_vec().unwrap().into(),
        bin: Some(data.into()),
    };
    glb.to_vec().unwrap()
}

#[test]
fn gltf_level_in_world_space() {
    let level = TriMesh::from_gltf(&box_level()).unwrap();
    assert_eq!(level.len(), 12);
    // World box: x 9..11, y 1..3, z −1..1.
    let b = level.bounds();
    assert!((b.min - Vec3::new(9.0, 1.0, -1.0)).length() < 1e-5, "{b:?}");
    assert!((b.max - Vec3::new(11.0, 3.0, 1.0)).length() < 1e-5, "{b:?}");
    let h = level
        .raycast(&Ray::new(Vec3::new(10.5, 10.0, 0.2), Vec3::NEG_Y, 20.0))
        .unwrap();
    assert!((h.point.y - 3.0).abs() < 1e-5 && (h.distance - 7.0).abs() < 1e-5);
    assert_eq!(h.normal, Vec3::Y);
    // From the side, towards −X: the +X face at x = 11.
    let h = level
        .raycast(&Ray::new(Vec3::new(20.0, 2.0, 0.0), Vec3::NEG_X, 20.0))
        .unwrap();
    assert!((h.point.x - 11.0).abs() < 1e-5);
    assert_eq!(h.normal, Vec3::X);
    assert!(level
        .raycast(&Ray::new(Vec3::new(12.0, 10.0, 0.0), Vec3::NEG_Y, 20.0))
        .is_none());
    // Combined with a floor: the crate top where it stands, floor elsewhere.
    let scene = Compound::new()
        .with(Plane::horizontal(0.0).unwrap())
        .with(level);
    let at = |x: f32| {
        scene
            .raycast(&Ray::new(Vec3::new(x, 10.0, 0.0), Vec3::NEG_Y, 20.0))
            .unwrap()
            .point
            .y
    };
    assert!((at(10.0) - 3.0).abs() < 1e-5);
    assert_eq!(at(0.0), 0.0);
}

#[test]
fn gltf_level_hostile_bytes_are_errors() {
    let glb = box_level();
    for cut in [0, 4, 12, 19, 20, 40, glb.len() / 2, glb.len() - 1] {
        assert!(TriMesh::from_gltf(&glb[..cut]).is_err(), "cut at {cut}");
    }
    assert!(TriMesh::from_gltf(b"not a gltf at all").is_err());
    // Corrupt single bytes anywhere: never a panic (an Ok is possible when
    // only a vertex coordinate or padding changes).
    let mut errors = 0;
    for i in 0..glb.len() {
        for v in [glb[i].wrapping_add(0x55), 0x00, 0xFF, b'9'] {
            let mut bad = glb.clone();
            bad[i] = v;
            errors += TriMesh::from_gltf(&bad).is_err() as usize;
        }
    }
    assert!(errors > glb.len(), "{errors}");
    for cut in 0..glb.len() {
        assert!(TriMesh::from_gltf(&glb[..cut]).is_err(), "cut at {cut}");
    }
    // An index out of range, written into the binary chunk.
    let mut bad = glb.clone();
    let n = bad.len();
    // The binary chunk ends with the last index (u16 3; 168 bytes of
    // positions and indices need no padding).
    assert_eq!(&bad[n - 2..], &[3, 0]);
    bad[n - 2] = 0xFF;
    let e = TriMesh::from_gltf(&bad).unwrap_err();
    assert!(matches!(e, Error::Mesh { .. }), "{e:?}");
}

#[test]
fn bad_inputs_give_none_or_err() {
    let grounds: Vec<Box<dyn Ground>> = vec![
        Box::new(Plane::horizontal(0.0).unwrap()),
        Box::new(Heightfield::rough(1, 16, 1.0, 1.0).unwrap()),
        Box::new(shapes::stairs(0.2, 0.3, 3, 1.0).unwrap()),
        Box::new(shapes::sphere(Vec3::ZERO, 2.0).unwrap()),
        Box::new(Compound::new().with(Plane::horizontal(-1.0).unwrap())),
    ];
    let o = Vec3::new(0.1, 5.0, 0.1);
    let bad = [
        Ray::new(o, Vec3::ZERO, 10.0),
        Ray::new(o, Vec3::splat(f32::NAN), 10.0),
        Ray::new(o, Vec3::new(0.0, f32::INFINITY, 0.0), 10.0),
        Ray::new(Vec3::splat(f32::NAN), Vec3::NEG_Y, 10.0),
        Ray::new(Vec3::new(f32::INFINITY, 0.0, 0.0), Vec3::NEG_Y, 10.0),
        Ray::new(o, Vec3::NEG_Y, 0.0),
        Ray::new(o, Vec3::NEG_Y, -5.0),
        Ray::new(o, Vec3::NEG_Y, f32::NAN),
    ];
    for g in &grounds {
        assert!(g.raycast(&Ray::new(o, Vec3::NEG_Y, 100.0)).is_some());
        for r in &bad {
            assert!(g.raycast(r).is_none(), "{r:?}");
        }
        // Infinite max and huge coordinates: no panic.
        let _ = g.raycast(&Ray::new(o, Vec3::NEG_Y, f32::INFINITY));
        let _ = g.raycast(&Ray::new(Vec3::splat(1e30), Vec3::NEG_ONE, f32::INFINITY));
    }
    assert!(TriMesh::new(&[Vec3::ZERO, Vec3::X, Vec3::Z], &[0, 1, 7]).is_err());
    assert!(Heightfield::new(100_000, 100_000, 1.0, Vec2::ZERO, vec![]).is_err());
    assert!(Heightfield::rough(1, 1, 1.0, 1.0).is_err());
    assert!(shapes::boxes(f32::INFINITY, &[]).is_err());
    assert!(shapes::crates(1, usize::MAX, 1.0).is_err());
    assert!(Aabb::EMPTY.is_empty());
}

#[test]
fn gltf_level_structure_errors() {
    // Node 0 is the child, node 1 the parent.
    let cycle = box_level_with(|r| r.nodes[0].children = Some(vec![Index::new(1)]));
    let e = TriMesh::from_gltf(&cycle).unwrap_err();
    assert!(matches!(e, Error::Node { .. }), "{e:?}");
    let missing_child = box_level_with(|r| r.nodes[1].children = Some(vec![Index::new(9)]));
    assert!(matches!(
        TriMesh::from_gltf(&missing_child),
        Err(Error::Node { .. })
    ));
    let nan = box_level_with(|r| r.nodes[1].translation = Some([f32::NAN, 0.0, 0.0]));
    assert!(TriMesh::from_gltf(&nan).is_err());
    let missing_acc = box_level_with(|r| r.meshes[0].primitives[0].indices = Some(Index::new(7)));
    assert!(matches!(
        TriMesh::from_gltf(&missing_acc),
        Err(Error::Accessor { index: 7, .. })
    ));
    let huge_count = box_level_with(|r| r.accessors[0].count = USize64(1 << 40));
    assert!(matches!(
        TriMesh::from_gltf(&huge_count),
        Err(Error::Accessor { index: 0, .. })
    ));
    let past_end = box_level_with(|r| r.accessors[0].byte_offset = Some(USize64(100)));
    assert!(matches!(
        TriMesh::from_gltf(&past_end),
        Err(Error::Accessor { index: 0, .. })
    ));
    let view_past = box_level_with(|r| r.buffer_views[1].byte_length = USize64(1 << 20));
    assert!(TriMesh::from_gltf(&view_past).is_err());
    let int_positions = box_level_with(|r| {
        r.accessors[0].component_type = Valid(GenericComponentType(ComponentType::U8))
    });
    assert!(matches!(
        TriMesh::from_gltf(&int_positions),
        Err(Error::Accessor { .. })
    ));
    let external = box_level_with(|r| r.buffers[0].uri = Some("level.bin".into()));
    assert!(matches!(
        TriMesh::from_gltf(&external),
        Err(Error::Buffer { .. })
    ));
    // Lines are skipped, not errors; without indices vertices go in order.
    let lines = box_level_with(|r| r.meshes[0].primitives[0].mode = Valid(json::mesh::Mode::Lines));
    assert!(TriMesh::from_gltf(&lines).unwrap().is_empty());
    let strip = box_level_with(|r| {
        let p = &mut r.meshes[0].primitives[0];
        p.indices = None;
        p.mode = Valid(json::mesh::Mode::TriangleStrip);
    });
    // A strip over the 8 cube corners in index order: at most 6
    // triangles, all inside the world box.
    let m = TriMesh::from_gltf(&strip).unwrap();
    assert!(!m.is_empty() && m.len() <= 6);
    assert!(m.bounds().min.x >= 9.0 - 1e-5 && m.bounds().max.x <= 11.0 + 1e-5);
}

#[test]
fn heightfield_mesh_agrees_at_samples() {
    let hf = Heightfield::rough(5, 24, 0.4, 0.6).unwrap();
    let mesh = hf.to_mesh().unwrap();
    let o = hf.origin();
    for (x, z) in [(0, 0), (3, 7), (23, 23), (12, 5)] {
        let p = Vec3::new(o.x + x as f32 * 0.4, 10.0, o.y + z as f32 * 0.4);
        let ray = Ray::new(p, Vec3::NEG_Y, 20.0);
        let a = hf.raycast(&ray).unwrap().point.y;
        let b = mesh.raycast(&ray).unwrap().point.y;
        let s = hf.sample(x, z).unwrap();
        assert!((a - s).abs() < 1e-4 && (b - s).abs() < 1e-4, "{a} {b} {s}");
    }
}
