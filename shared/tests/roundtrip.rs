//! Export → re-import gives the same model and the same sampled poses.

mod common;

use footfall::{export::to_glb, import::gltf::import_slice, Model, Pose, Wrap};

/// Samples every clip of both models at many times (including between
/// keys and past the end, looping) and compares every joint's transform.
fn assert_same_poses(a: &Model, b: &Model) {
    assert_eq!(a.skeleton.len(), b.skeleton.len());
    for (ja, jb) in a.skeleton.joints().iter().zip(b.skeleton.joints()) {
        assert_eq!(ja, jb);
    }
    assert_eq!(a.clips.len(), b.clips.len());
    let mut pa = a.skeleton.rest_pose();
    let mut pb = b.skeleton.rest_pose();
    for (ca, cb) in a.clips.iter().zip(&b.clips) {
        assert_eq!(ca.name, cb.name);
        assert_eq!(ca.duration(), cb.duration());
        for k in 0..=97 {
            let t = ca.duration() * 1.3 * k as f32 / 97.0;
            ca.sample(&a.skeleton, t, Wrap::Loop, &mut pa);
            cb.sample(&b.skeleton, t, Wrap::Loop, &mut pb);
            assert_poses_equal(&pa, &pb, &ca.name, t);
        }
    }
}

fn assert_poses_equal(pa: &Pose, pb: &Pose, clip: &str, t: f32) {
    for (i, (x, y)) in pa.locals().iter().zip(pb.locals()).enumerate() {
        // Keys are written as the same f32 bits, so sampling is identical.
        assert_eq!(x, y, "clip {clip} t={t} joint {i}");
    }
}

fn roundtrip(m: &Model) -> Model {
    let bytes = to_glb(m).expect("export");
    import_slice(&bytes).expect("re-import")
}

#[test]
fn real_files_survive_export_and_reimport() {
    for f in ["Fox.glb", "RobotExpressive.glb"] {
        let a = import_slice(&common::read_data(f)).unwrap();
        let b = roundtrip(&a);
        assert_same_poses(&a, &b);
        assert_eq!(a.skins, b.skins, "{f} skins");
        assert_eq!(a.materials.len(), b.materials.len());
        assert_eq!(a.images, b.images, "{f} images");
        assert_eq!(a.meshes.len(), b.meshes.len(), "{f} meshes");
        // Export groups rigid meshes by joint; compare in a canonical order.
        let key = |m: &footfall::Mesh| {
            format!(
                "{:?} {:?} {}",
                m.attachment,
                m.positions.first(),
                m.positions.len()
            )
        };
        let mut ams: Vec<_> = a.meshes.iter().collect();
        let mut bms: Vec<_> = b.meshes.iter().collect();
        ams.sort_by_key(|m| key(m));
        bms.sort_by_key(|m| key(m));
        for (ma, mb) in ams.iter().zip(&bms) {
            assert_eq!(ma.positions, mb.positions);
            assert_eq!(ma.indices, mb.indices);
            assert_eq!(ma.joints, mb.joints);
            assert_eq!(ma.weights, mb.weights);
            assert_eq!(ma.attachment, mb.attachment);
        }
    }
}

#[test]
fn builtins_survive_export_and_reimport() {
    for name in footfall::demo::NAMES {
        for fps in [24.0, 30.0, 60.0] {
            let options = footfall::demo::DemoOptions {
                fps,
                ..Default::default()
            };
            let a = footfall::demo::build(name, &options).unwrap().model;
            let b = roundtrip(&a);
            assert_same_poses(&a, &b);
            assert_eq!(a.skins, b.skins, "{name} skins");
            assert_eq!(a.materials, b.materials, "{name} materials");
            assert_eq!(a.meshes.len(), b.meshes.len());
            for (ma, mb) in a.meshes.iter().zip(&b.meshes) {
                assert_eq!(ma.positions, mb.positions, "{name} positions");
                assert_eq!(ma.indices, mb.indices, "{name} indices");
                assert_eq!(ma.joints, mb.joints, "{name} joints");
                assert_eq!(ma.weights, mb.weights, "{name} weights");
                assert_eq!(ma.uvs, mb.uvs, "{name} uvs");
                assert_eq!(ma.normals, mb.normals, "{name} normals");
                assert_eq!(ma, mb, "{name}");
            }
        }
    }
}
