//! Compressed and web-optimised glTF against their plain originals: every
//! compressed file in `../shared/data` that has its original beside it
//! imports to the same skeleton, clips, vertices (positions within the
//! quantisation step, skin weights) and keyframes, and its texture decodes
//! to the original's size and colours.

mod common;

use common::{data_path, read_data};
use footfall::{import, pose::model_space, Model};
use glam::{Affine3A, Mat4, Vec3};

/// Compressed file, plain original. The Draco file in the data folder has
/// no original; it is checked on its own below.
const PAIRS: [(&str, &str); 3] = [
    (
        "quaternius_UAL1_Standard.meshopt.glb",
        "UAL1/AnimationLibrary_Godot_Standard.gltf",
    ),
    ("quaternius_Mech_Leela.webp_meshopt.glb", "Leela.glb"),
    ("quaternius_Mech_Leela.basisu_quantized.glb", "Leela.glb"),
];

fn load(file: &str) -> Model {
    let path = data_path(file);
    let dir = path.parent().unwrap().to_path_buf();
    let bytes = read_data(file);
    import::gltf::import(&bytes, &mut |uri| std::fs::read(dir.join(uri)).ok())
        .unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Every skinned vertex at the rest pose in model space, with its weight
/// per skeleton joint: what a renderer shows, whatever the file's
/// quantisation put in the vertex data and the inverse bind matrices.
fn rest_vertices(model: &Model) -> Vec<(Vec3, Vec<(u16, f32)>)> {
    let rest = model.skeleton.rest_pose();
    let mut world = vec![Affine3A::IDENTITY; model.skeleton.len()];
    model_space(&model.skeleton, rest.locals(), &mut world);
    let mut out = Vec::new();
    for mesh in &model.meshes {
        let footfall::Attachment::Skin(s) = mesh.attachment else {
            continue;
        };
        let skin = &model.skins[s];
        for ((p, slots), weights) in mesh.positions.iter().zip(&mesh.joints).zip(&mesh.weights) {
            let mut pos = Vec3::ZERO;
            let mut by_joint: Vec<(u16, f32)> = Vec::new();
            for (&slot, &w) in slots.iter().zip(weights) {
                let joint = skin.joints[slot as usize];
                let m = Mat4::from(world[joint as usize]) * skin.inverse_bind[slot as usize];
                pos += w * m.transform_point3(*p);
                match by_joint.iter_mut().find(|(j, _)| *j == joint) {
                    Some(e) => e.1 += w,
                    None if w > 0.0 => by_joint.push((joint, w)),
                    None => {}
                }
            }
            by_joint.sort_by_key(|e| e.0);
            out.push((pos, by_joint));
        }
    }
    out
}

fn weight_gap(a: &[(u16, f32)], b: &[(u16, f32)]) -> f32 {
    let of = |s: &[(u16, f32)], j: u16| s.iter().find(|e| e.0 == j).map_or(0.0, |e| e.1);
    a.iter()
        .chain(b)
        .map(|&(j, _)| (of(a, j) - of(b, j)).abs())
        .fold(0.0, f32::max)
}

#[test]
fn compressed_files_import_like_their_originals() {
    for (packed, plain) in PAIRS {
        let (a, b) = (load(packed), load(plain));
        let names = |m: &Model| {
            m.skeleton
                .joints()
                .iter()
                .map(|j| j.name.clone())
                .collect::<Vec<_>>()
        };
        assert_eq!(names(&a), names(&b), "{packed}: joints");
        let clips = |m: &Model| {
            m.clips
                .iter()
                .map(|c| (c.name.clone(), c.duration()))
                .collect::<Vec<_>>()
        };
        for ((na, da), (nb, db)) in clips(&a).into_iter().zip(clips(&b)) {
            assert_eq!(na, nb, "{packed}: clip names");
            assert!(
                (da - db).abs() < 1e-3,
                "{packed} {na}: duration {da} vs {db}"
            );
        }
        assert_eq!(a.clips.len(), b.clips.len(), "{packed}: clip count");
        let verts = |m: &Model| m.meshes.iter().map(|m| m.positions.len()).sum::<usize>();
        assert_eq!(verts(&a), verts(&b), "{packed}: vertex count");
        let (va, vb) = (rest_vertices(&a), rest_vertices(&b));
        let (lo, hi) = vb.iter().fold((Vec3::MAX, Vec3::MIN), |(lo, hi), v| {
            (lo.min(v.0), hi.max(v.0))
        });
        let extent = (hi - lo).max_element();
        // glTF-Transform quantises positions to 14 bits of the mesh's extent.
        let step = extent / (1 << 14) as f32;
        let (mut worst_pos, mut worst_weight) = (0.0f32, 0.0f32);
        for (p, w) in &vb {
            let near = va
                .iter()
                .filter(|(q, _)| (*q - *p).abs().max_element() <= 2.0 * step)
                .map(|(q, wq)| ((*q - *p).abs().max_element(), weight_gap(w, wq)))
                .min_by(|x, y| x.1.total_cmp(&y.1));
            let (d, g) = near.unwrap_or_else(|| panic!("{packed}: no vertex near {p}"));
            worst_pos = worst_pos.max(d);
            worst_weight = worst_weight.max(g);
        }
        eprintln!("{packed}: extent {extent:.3}, worst position {worst_pos:.6} (step {step:.6}), worst weight {worst_weight:.4}");
        assert!(
            worst_pos <= step,
            "{packed}: a vertex moved {worst_pos} (step {step})"
        );
        // Weights are quantised to 8 bits, then renormalised.
        assert!(
            worst_weight <= 2.0 / 255.0,
            "{packed}: weights off by {worst_weight}"
        );
        keyframes_agree(packed, &a, &b, extent);
        textures_agree(packed, &a, &b);
    }
}

/// Each clip sampled at 60 Hz gives the same local rotations and
/// translations, within what quantisation and resampling leave.
fn keyframes_agree(packed: &str, a: &Model, b: &Model, extent: f32) {
    let (mut pa, mut pb) = (a.skeleton.rest_pose(), b.skeleton.rest_pose());
    let (mut worst_deg, mut worst_move) = (0.0f32, 0.0f32);
    let size = b.skeleton.joints().len();
    for (ca, cb) in a.clips.iter().zip(&b.clips) {
        let frames = (cb.duration() * 60.0).ceil() as usize;
        for f in 0..=frames {
            let t = (f as f32 / 60.0).min(cb.duration());
            ca.sample(&a.skeleton, t, footfall::clip::Wrap::Clamp, &mut pa);
            cb.sample(&b.skeleton, t, footfall::clip::Wrap::Clamp, &mut pb);
            for j in 0..size {
                let (x, y) = (pa.locals()[j], pb.locals()[j]);
                worst_deg = worst_deg.max(common::rotation_gap_deg(x.rotation, y.rotation));
                worst_move = worst_move.max((x.translation - y.translation).length());
            }
        }
    }
    eprintln!("{packed}: worst joint rotation {worst_deg:.4}°, translation {worst_move:.6}");
    // Rotations are quantised to 16 bits and resampled (keys dropped where
    // interpolation stays within the encoder's tolerance).
    assert!(
        worst_deg <= 0.25,
        "{packed}: a joint turned {worst_deg}° off"
    );
    assert!(
        worst_move <= 1e-3 * extent,
        "{packed}: a joint moved {worst_move}"
    );
}

/// Each texture decodes to the original's size, and its colours stay
/// within what lossy WebP and ETC1S leave of them.
fn textures_agree(packed: &str, a: &Model, b: &Model) {
    assert_eq!(a.images.len(), b.images.len(), "{packed}: image count");
    for (i, (ia, ib)) in a.images.iter().zip(&b.images).enumerate() {
        let (ra, rb) = (
            footfall::image::decode(i, ia).unwrap_or_else(|e| panic!("{packed}: {e}")),
            footfall::image::decode(i, ib).unwrap(),
        );
        assert_eq!(
            (ra.width, ra.height),
            (rb.width, rb.height),
            "{packed}: image {i} size"
        );
        let n = ra.pixels.len() as f64;
        let mean_gap = ra
            .pixels
            .iter()
            .zip(&rb.pixels)
            .map(|(x, y)| x.abs_diff(*y) as f64)
            .sum::<f64>()
            / n;
        let mean = |p: &[u8], c: usize| {
            p.iter().skip(c).step_by(4).map(|&x| x as f64).sum::<f64>() / (n / 4.0)
        };
        let colour_gap = (0..4)
            .map(|c| (mean(&ra.pixels, c) - mean(&rb.pixels, c)).abs())
            .fold(0.0, f64::max);
        eprintln!("{packed}: image {i} {}×{}, mean channel gap {mean_gap:.2}, mean colour gap {colour_gap:.2}", ra.width, ra.height);
        // Of 255 levels: each pixel within a few levels on average, the
        // image's mean colour within about one (a flipped or channel-swapped
        // decode is off by tens).
        assert!(
            mean_gap <= 4.0,
            "{packed}: image {i} pixels off by {mean_gap} on average"
        );
        assert!(
            colour_gap <= 1.5,
            "{packed}: image {i} mean colour off by {colour_gap}"
        );
    }
}

/// The compressed files find the legs their originals find: the same
/// joints, names, and feet within a millimetre-scale quantisation step.
#[test]
fn compressed_files_have_their_originals_legs() {
    use footfall::rig::detect::detect;
    for (packed, plain) in PAIRS {
        let (a, b) = (load(packed), load(plain));
        let (ra, rb) = (detect(&a).unwrap(), detect(&b).unwrap());
        assert_eq!(ra.legs.len(), rb.legs.len(), "{packed}");
        for (la, lb) in ra.legs.iter().zip(&rb.legs) {
            assert_eq!(
                (&la.name, &la.chain, la.ankle, la.toe),
                (&lb.name, &lb.chain, lb.ankle, lb.toe),
                "{packed}"
            );
            let gap = (la.foot_length - lb.foot_length).abs() / lb.foot_length;
            assert!(
                gap < 0.01,
                "{packed} {}: foot {} vs {}",
                la.name,
                la.foot_length,
                lb.foot_length
            );
        }
        let foot = rb.legs[0].foot_length;
        let floor = (ra.ground_height - rb.ground_height).abs();
        assert!(
            floor < 0.01 * foot,
            "{packed}: ground {} vs {}",
            ra.ground_height,
            rb.ground_height
        );
    }
    // The Draco character floats: its limbs never reach a floor, and
    // detection says so rather than inventing legs.
    let pete = load("KayKit_PrototypePete_FloatingCharacter.draco.glb");
    let err = detect(&pete).unwrap_err().to_string();
    assert!(err.contains("leg"), "{err}");
}

/// The Draco file has no plain original beside it: its decoded meshes must
/// hold what the file's accessors declare, consistently.
#[test]
fn draco_meshes_decode_to_what_the_file_declares() {
    let file = "KayKit_PrototypePete_FloatingCharacter.draco.glb";
    let model = load(file);
    assert_eq!(model.skeleton.len(), 8, "{file}: joints");
    assert_eq!(model.clips.len(), 33, "{file}: clips");
    let declared = declared_vertex_counts(&read_data(file));
    let got: Vec<usize> = model.meshes.iter().map(|m| m.positions.len()).collect();
    assert_eq!(got, declared, "{file}: vertices per primitive");
    for m in &model.meshes {
        assert!(
            m.indices.len() >= 3 && m.indices.len() % 3 == 0,
            "{file}: triangles"
        );
        assert!(m.indices.iter().all(|&i| (i as usize) < m.positions.len()));
        assert!(m
            .positions
            .iter()
            .all(|p| p.is_finite() && p.abs().max_element() < 10.0));
        assert_eq!(m.normals.len(), m.positions.len());
        for n in &m.normals {
            assert!((n.length() - 1.0).abs() < 1e-3, "{file}: normal {n}");
        }
        for w in &m.weights {
            assert!(
                (w.iter().sum::<f32>() - 1.0).abs() < 1e-3,
                "{file}: weights {w:?}"
            );
        }
    }
    // Skinned at rest, the body stands where the skeleton is: its vertices
    // span the joints' height range, not a decoder's garbage.
    let verts = rest_vertices(&model);
    let top = verts.iter().map(|v| v.0.y).fold(f32::MIN, f32::max);
    let bottom = verts.iter().map(|v| v.0.y).fold(f32::MAX, f32::min);
    assert!(
        bottom > -0.1 && top > 0.5 && top < 2.0,
        "{file}: body spans {bottom}..{top}"
    );
}

/// Vertex count of every triangle primitive, in node order as the
/// importer reads them, from the file's own JSON.
fn declared_vertex_counts(glb: &[u8]) -> Vec<usize> {
    let len = u32::from_le_bytes(glb[12..16].try_into().unwrap()) as usize;
    let json: serde_json::Value = serde_json::from_slice(&glb[20..20 + len]).unwrap();
    let mut out = Vec::new();
    for node in json["nodes"].as_array().unwrap() {
        let Some(mesh) = node["mesh"].as_u64() else {
            continue;
        };
        for prim in json["meshes"][mesh as usize]["primitives"]
            .as_array()
            .unwrap()
        {
            let acc = prim["attributes"]["POSITION"].as_u64().unwrap();
            out.push(json["accessors"][acc as usize]["count"].as_u64().unwrap() as usize);
        }
    }
    out
}
