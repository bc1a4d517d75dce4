//! BVH import: files written here from known values are read back exactly,
//! and hostile or broken input gives errors (with the right line), never a
//! panic.

use footfall::import::bvh::{import, BvhOptions};
use footfall::{Error, Model, Property, Wrap};
use glam::{EulerRot, Quat, Vec3};

/// xorshift64: deterministic, good enough to spread test cases.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        let mut x = self.0;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.0 = x;
        x
    }

    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }

    /// A float in `[lo, hi)` with a full 24-bit mantissa, so that writing
    /// it with `{}` exercises the shortest round-trip representation.
    fn float(&mut self, lo: f32, hi: f32) -> f32 {
        let u = (self.next() >> 40) as f32 / (1u64 << 24) as f32;
        lo + (hi - lo) * u
    }
}

/// A joint's channel names; `None` for an End Site.
type Channels = Option<&'static [&'static str]>;

/// One joint as the test writes it, in file (pre-)order.
struct Spec {
    name: &'static str,
    parent: Option<usize>,
    channels: Channels,
    offset: [f32; 3],
}

const ROOT6: &[&str] = &[
    "Xposition",
    "Yposition",
    "Zposition",
    "Zrotation",
    "Xrotation",
    "Yrotation",
];
const XYZ: &[&str] = &["Xrotation", "Yrotation", "Zrotation"];
const YXZ: &[&str] = &["Yrotation", "Xrotation", "Zrotation"];
const ZYX: &[&str] = &["Zrotation", "Yrotation", "Xrotation"];
const PARTIAL: &[&str] = &["Zposition", "Xrotation"];
const TRANSLATE_ONLY: &[&str] = &["yposition", "XPOSITION"];
const NONE: &[&str] = &[];

fn skeleton_specs(rng: &mut Rng) -> Vec<Spec> {
    let table: [(&str, Option<usize>, Channels); 14] = [
        ("Hips", None, Some(ROOT6)),
        ("Spine", Some(0), Some(XYZ)),
        ("Neck", Some(1), Some(YXZ)),
        ("Neck_End", Some(2), None),
        ("Left Arm", Some(1), Some(ZYX)),
        ("Left Arm_End", Some(4), None),
        ("LeftUpLeg", Some(0), Some(XYZ)),
        ("LeftLeg", Some(6), Some(YXZ)),
        ("LeftLeg_End", Some(7), None),
        ("RightUpLeg", Some(0), Some(PARTIAL)),
        ("RightUpLeg_End", Some(9), None),
        ("Prop", Some(0), Some(NONE)),
        ("Camera", None, Some(TRANSLATE_ONLY)),
        ("Camera_End", Some(12), None),
    ];
    table
        .into_iter()
        .map(|(name, parent, channels)| Spec {
            name,
            parent,
            channels,
            offset: [
                rng.float(-50.0, 50.0),
                rng.float(-50.0, 50.0),
                rng.float(-1e-3, 1e-3),
            ],
        })
        .collect()
}

/// Writes the hierarchy and `frames` (one value per channel, in order).
fn write_bvh(specs: &[Spec], frame_time: f32, frames: &[Vec<f32>]) -> String {
    let mut out = String::from("HIERARCHY\n");
    let mut open: Vec<usize> = Vec::new();
    let indent = |n: usize| "\t".repeat(n);
    for (i, s) in specs.iter().enumerate() {
        while open.last().copied() != s.parent {
            open.pop();
            out += &format!("{}}}\n", indent(open.len()));
        }
        let d = open.len();
        let [x, y, z] = s.offset;
        match s.channels {
            None => {
                out += &format!(
                    "{0}End Site\n{0}{{\n{0}\tOFFSET {x} {y} {z}\n{0}}}\n",
                    indent(d)
                );
            }
            Some(channels) => {
                let keyword = if s.parent.is_none() { "ROOT" } else { "JOINT" };
                out += &format!("{0}{keyword} {1}\n{0}{{\n", indent(d), s.name);
                out += &format!("{}OFFSET {x} {y} {z}\n", indent(d + 1));
                if !channels.is_empty() {
                    out += &format!(
                        "{}CHANNELS {} {}\n",
                        indent(d + 1),
                        channels.len(),
                        channels.join(" ")
                    );
                }
                open.push(i);
            }
        }
    }
    while open.pop().is_some() {
        out += &format!("{}}}\n", indent(open.len()));
    }
    out += &format!(
        "MOTION\nFrames: {}\nFrame Time: {frame_time}\n",
        frames.len()
    );
    for f in frames {
        let line: Vec<String> = f.iter().map(|v| format!("{v}")).collect();
        out += &line.join(" ");
        out.push('\n');
    }
    out
}

fn channel_total(specs: &[Spec]) -> usize {
    specs.iter().map(|s| s.channels.map_or(0, <[_]>::len)).sum()
}

fn random_frames(rng: &mut Rng, channels: usize, count: usize) -> Vec<Vec<f32>> {
    (0..count)
        .map(|_| {
            (0..channels)
                .map(|_| match rng.below(8) {
                    0 => 0.0,
                    1 => rng.float(-720.0, 720.0),
                    _ => rng.float(-180.0, 180.0),
                })
                .collect()
        })
        .collect()
}

/// The rotation the test expects for one joint's channel values, computed
/// with glam's own Euler conversion where a three-axis order applies.
fn expected_rotation(channels: &[&str], values: &[f32]) -> Quat {
    let rot: Vec<(char, f32)> = channels
        .iter()
        .zip(values)
        .filter(|(c, _)| c.to_ascii_lowercase().ends_with("rotation"))
        .map(|(c, v)| {
            (
                c.to_ascii_uppercase().chars().next().unwrap(),
                v.to_radians(),
            )
        })
        .collect();
    let order: String = rot.iter().map(|(c, _)| *c).collect();
    let a = |i: usize| rot[i].1;
    match order.as_str() {
        "ZXY" => Quat::from_euler(EulerRot::ZXY, a(0), a(1), a(2)),
        "XYZ" => Quat::from_euler(EulerRot::XYZ, a(0), a(1), a(2)),
        "YXZ" => Quat::from_euler(EulerRot::YXZ, a(0), a(1), a(2)),
        "ZYX" => Quat::from_euler(EulerRot::ZYX, a(0), a(1), a(2)),
        "X" => Quat::from_rotation_x(a(0)),
        other => panic!("test has no expectation for order {other}"),
    }
}

fn same_rotation(a: Quat, b: Quat, tol: f32) -> bool {
    a.abs_diff_eq(b, tol) || a.abs_diff_eq(-b, tol)
}

/// Checks `model` against what `write_bvh` was given, at every frame.
fn check_round_trip(
    model: &Model,
    specs: &[Spec],
    frame_time: f32,
    frames: &[Vec<f32>],
    scale: f32,
) {
    let skeleton = &model.skeleton;
    assert_eq!(skeleton.len(), specs.len());
    for (i, s) in specs.iter().enumerate() {
        let j = skeleton.joint(i as u16);
        assert_eq!(j.name, s.name, "joint {i}");
        assert_eq!(j.parent, s.parent.map(|p| p as u16), "parent of {}", s.name);
        let offset = Vec3::from_array(s.offset) * scale;
        // Bit-for-bit: `{}` round-trips f32 and the parser multiplies the
        // same way.
        assert_eq!(
            j.rest.translation.to_array().map(f32::to_bits),
            offset.to_array().map(f32::to_bits),
            "{}",
            s.name
        );
        assert_eq!(j.rest.rotation, Quat::IDENTITY);
        assert_eq!(j.rest.scale, Vec3::ONE);
    }
    assert!(model.skins.is_empty() && model.meshes.is_empty());
    assert!(model.materials.is_empty() && model.images.is_empty());
    assert_eq!(model.clips.len(), 1);
    let clip = &model.clips[0];
    let n = frames.len();
    assert_eq!(clip.duration(), (n - 1) as f32 * frame_time);

    // Which tracks exist: a translation track for joints with a position
    // channel, a rotation track for joints with a rotation channel.
    let has = |channels: &[&str], kind: &str| {
        channels
            .iter()
            .any(|c| c.to_ascii_lowercase().ends_with(kind))
    };
    let mut expected_tracks = 0;
    for (i, s) in specs.iter().enumerate() {
        let channels = s.channels.unwrap_or(NONE);
        for (property, kind) in [
            (Property::Translation, "position"),
            (Property::Rotation, "rotation"),
        ] {
            let track = clip
                .tracks()
                .iter()
                .find(|t| t.joint() as usize == i && t.property() == property);
            assert_eq!(
                track.is_some(),
                has(channels, kind),
                "{} {property:?}",
                s.name
            );
            if let Some(t) = track {
                expected_tracks += 1;
                assert_eq!(t.key_count(), n);
                for (k, &time) in t.times().iter().enumerate() {
                    assert_eq!(time.to_bits(), (k as f32 * frame_time).to_bits());
                }
            }
        }
    }
    assert_eq!(clip.tracks().len(), expected_tracks);

    let mut pose = skeleton.rest_pose();
    for (k, frame) in frames.iter().enumerate() {
        let t = k as f32 * frame_time;
        clip.sample(skeleton, t, Wrap::Clamp, &mut pose);
        let mut first = 0;
        for (i, s) in specs.iter().enumerate() {
            let channels = s.channels.unwrap_or(NONE);
            let values = &frame[first..first + channels.len()];
            first += channels.len();
            let local = pose[i];
            let mut translation = Vec3::from_array(s.offset) * scale;
            for (c, &v) in channels.iter().zip(values) {
                match c.to_ascii_lowercase().as_str() {
                    "xposition" => translation.x = v * scale,
                    "yposition" => translation.y = v * scale,
                    "zposition" => translation.z = v * scale,
                    _ => {}
                }
            }
            assert_eq!(
                local.translation.to_array().map(f32::to_bits),
                translation.to_array().map(f32::to_bits),
                "frame {k} joint {}: {} vs {translation}",
                s.name,
                local.translation
            );
            let rotation = if has(channels, "rotation") {
                expected_rotation(channels, values)
            } else {
                Quat::IDENTITY
            };
            assert!(
                same_rotation(local.rotation, rotation, 1e-6),
                "frame {k} joint {}: {:?} vs {rotation:?}",
                s.name,
                local.rotation
            );
        }
    }
}

#[test]
fn written_file_reads_back_exactly() {
    let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
    let specs = skeleton_specs(&mut rng);
    let frame_time = 1.0f32 / 120.0;
    let frames = random_frames(&mut rng, channel_total(&specs), 40);
    let text = write_bvh(&specs, frame_time, &frames);
    let model = import(text.as_bytes(), &BvhOptions::default()).expect("valid file");
    assert_eq!(model.clips[0].name, "motion");
    check_round_trip(&model, &specs, frame_time, &frames, 1.0);
}

#[test]
fn written_file_reads_back_scaled() {
    let mut rng = Rng(0xDEAD_BEEF_1234_5678);
    let specs = skeleton_specs(&mut rng);
    let frame_time = 0.0333333f32;
    let frames = random_frames(&mut rng, channel_total(&specs), 25);
    let text = write_bvh(&specs, frame_time, &frames);
    let options = BvhOptions {
        scale: 0.01,
        clip_name: "run".to_string(),
    };
    let model = import(text.as_bytes(), &options).expect("valid file");
    assert_eq!(model.clips[0].name, "run");
    check_round_trip(&model, &specs, frame_time, &frames, 0.01);
}

#[test]
fn single_frame_clip_has_zero_duration() {
    let mut rng = Rng(77);
    let specs = skeleton_specs(&mut rng);
    let frames = random_frames(&mut rng, channel_total(&specs), 1);
    let text = write_bvh(&specs, 0.5, &frames);
    let model = import(text.as_bytes(), &BvhOptions::default()).unwrap();
    assert_eq!(model.clips[0].duration(), 0.0);
    check_round_trip(&model, &specs, 0.5, &frames, 1.0);
}

#[test]
fn long_file_reads_back() {
    // 30 joints of three rotations under a six-channel root.
    let mut rng = Rng(5);
    let mut text = String::from("HIERARCHY\nROOT Root\n{\nOFFSET 0 0 0\nCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n");
    for i in 0..29 {
        text +=
            &format!("JOINT J{i}\n{{\nOFFSET 0 1 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n");
    }
    text += &"}\n".repeat(30);
    let frames = 5000;
    text += &format!("MOTION\nFrames: {frames}\nFrame Time: 0.01\n");
    let mut last = Vec::new();
    for _ in 0..frames {
        last = (0..93)
            .map(|_| rng.float(-90.0, 90.0))
            .collect::<Vec<f32>>();
        let line: Vec<String> = last.iter().map(|v| v.to_string()).collect();
        text += &line.join(" ");
        text += "\n";
    }
    let model = import(text.as_bytes(), &BvhOptions::default()).unwrap();
    assert_eq!(model.skeleton.len(), 30);
    assert_eq!(model.skeleton.depth(29), 29);
    let clip = &model.clips[0];
    assert_eq!(clip.tracks().len(), 31);
    assert_eq!(clip.duration(), 4999.0 * 0.01);
    let mut pose = model.skeleton.rest_pose();
    clip.sample(&model.skeleton, clip.duration(), Wrap::Clamp, &mut pose);
    assert_eq!(pose[0].translation, Vec3::new(last[0], last[1], last[2]));
    let q = Quat::from_euler(
        EulerRot::ZXY,
        last[90].to_radians(),
        last[91].to_radians(),
        last[92].to_radians(),
    );
    assert!(same_rotation(pose[29].rotation, q, 1e-6));
}

/// A small valid file used by the hostile-input tests.
fn sample_file() -> String {
    let mut rng = Rng(1234);
    let specs = skeleton_specs(&mut rng);
    let frames = random_frames(&mut rng, channel_total(&specs), 3);
    write_bvh(&specs, 0.04, &frames)
}

fn bvh_error(text: &[u8]) -> (usize, String) {
    match import(text, &BvhOptions::default()) {
        Err(Error::Bvh { line, reason }) => (line, reason),
        other => panic!("expected a BVH error, got {other:?}"),
    }
}

#[test]
fn random_bytes_never_panic() {
    let mut rng = Rng(0x0123_4567_89AB_CDEF);
    let mut buf = Vec::new();
    for case in 0..4000 {
        let len = match case % 4 {
            0 => rng.below(16),
            1 => rng.below(256),
            2 => rng.below(4096),
            _ => rng.below(64),
        };
        buf.clear();
        buf.extend((0..len).map(|_| rng.next() as u8));
        if case % 2 == 0 && len > 0 {
            // Start like a BVH so the parser gets past the first keyword.
            buf.splice(0..0, b"HIERARCHY\nROOT ".iter().copied());
        }
        let r = import(&buf, &BvhOptions::default());
        assert!(r.is_err(), "random bytes parsed: {buf:?}");
    }
}

#[test]
fn random_token_soup_never_panics() {
    const WORDS: &[&str] = &[
        "HIERARCHY",
        "ROOT",
        "JOINT",
        "End",
        "Site",
        "{",
        "}",
        "OFFSET",
        "CHANNELS",
        "MOTION",
        "Frames:",
        "Frame",
        "Time:",
        "Xposition",
        "Yposition",
        "Zposition",
        "Xrotation",
        "Yrotation",
        "Zrotation",
        "0",
        "1",
        "3",
        "6",
        "7",
        "-1",
        "0.5",
        "1e39",
        "nan",
        "inf",
        "99999999999999999999",
        "A",
        "\n",
        "\n",
        "\n",
        "\r\n",
        "\t",
        "\u{0}",
        "é",
    ];
    let mut rng = Rng(42);
    let mut ok = 0;
    for _ in 0..20_000 {
        let n = rng.below(60);
        let mut text = String::new();
        // Often start from a valid prefix to reach the deeper states.
        if rng.below(2) == 0 {
            text += "HIERARCHY\nROOT A\n{\nOFFSET 0 0 0\nCHANNELS 1 Xrotation\n";
        }
        for _ in 0..n {
            text += WORDS[rng.below(WORDS.len())];
            text.push(' ');
        }
        if import(text.as_bytes(), &BvhOptions::default()).is_ok() {
            ok += 1;
        }
    }
    // Random soup is essentially never a valid file.
    assert!(ok < 20, "{ok} random token sequences parsed");
}

#[test]
fn every_truncation_is_handled() {
    let text = sample_file();
    let bytes = text.as_bytes();
    assert!(import(bytes, &BvhOptions::default()).is_ok());
    // Start of the last frame line: every shorter prefix misses a frame.
    let last_line = bytes[..bytes.len() - 1]
        .iter()
        .rposition(|&b| b == b'\n')
        .unwrap()
        + 1;
    for cut in 0..bytes.len() {
        let r = import(&bytes[..cut], &BvhOptions::default());
        if cut < last_line {
            assert!(
                matches!(r, Err(Error::Bvh { .. })),
                "prefix of {cut} bytes: {r:?}"
            );
        }
    }
}

/// The file as lines of tokens, rejoined one line per line.
fn join_lines(lines: &[Vec<&str>]) -> String {
    let mut out = String::new();
    for l in lines {
        out += &l.join(" ");
        out.push('\n');
    }
    out
}

#[test]
fn token_mutations_never_panic() {
    const GARBAGE: &[&str] = &[
        "NaN",
        "inf",
        "-inf",
        "1e39",
        "-1e39",
        "3.4e38",
        "99999999999999999999",
        "99999999999999",
        "-0",
        "0x10",
        "1,5",
        "{",
        "}",
        "JOINT",
        "End",
        "MOTION",
        "Xrotation",
        "\u{7f}",
        "ÿ",
        "",
    ];
    let text = sample_file();
    let lines: Vec<Vec<&str>> = text
        .lines()
        .map(|l| l.split_whitespace().collect())
        .collect();
    let mut rng = Rng(99);
    let mut errors = 0;
    for _ in 0..5000 {
        let mut mutated = lines.clone();
        for _ in 0..1 + rng.below(3) {
            let line = &mut mutated[rng.below(lines.len())];
            let at = rng.below(line.len());
            line[at] = GARBAGE[rng.below(GARBAGE.len())];
        }
        if import(join_lines(&mutated).as_bytes(), &BvhOptions::default()).is_err() {
            errors += 1;
        }
    }
    // Some garbage is harmless ("-0" for a value, "JOINT" for a name), most
    // is not.
    assert!(
        (2500..5000).contains(&errors),
        "{errors} of 5000 mutations refused"
    );

    // A non-finite number in a frame is always refused, wherever it is.
    let frames = lines.len() - 3;
    for bad in ["NaN", "inf", "-inf", "1e39", "-1e39"] {
        for _ in 0..50 {
            let mut mutated = lines.clone();
            let line = frames + rng.below(3);
            let at = rng.below(mutated[line].len());
            mutated[line][at] = bad;
            let (got, reason) = bvh_error(join_lines(&mutated).as_bytes());
            assert_eq!(got, line + 1, "{bad}: {reason}");
            assert!(reason.contains("non-finite value"), "{bad}: {reason}");
        }
    }
}

#[test]
fn broken_files_point_at_the_right_line() {
    let good = "HIERARCHY\nROOT Hips\n{\n\tOFFSET 0 0 0\n\tCHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\
                \tJOINT Leg\n\t{\n\t\tOFFSET 0 -1 0\n\t\tCHANNELS 3 Zrotation Xrotation Yrotation\n\
                \t\tEnd Site\n\t\t{\n\t\t\tOFFSET 0 -1 0\n\t\t}\n\t}\n}\n\
                MOTION\nFrames: 3\nFrame Time: 0.1\n\
                0 1 0 0 0 0 10 0 0\n0 1 0 0 0 0 20 0 0\n0 1 0 0 0 0 30 0 0\n";
    assert!(import(good.as_bytes(), &BvhOptions::default()).is_ok());
    let lines: Vec<&str> = good.lines().collect();
    let with = |line: usize, replacement: &str| {
        let mut l = lines.clone();
        l[line - 1] = replacement;
        l.join("\n")
    };
    let cases: Vec<(String, usize, &str)> = vec![
        (
            with(20, "0 1 0 0 0 0 20 0"),
            20,
            "frame 1 has 8 values, expected 9",
        ),
        (
            with(21, "0 1 0 0 0 0 30 0 0 5"),
            21,
            "frame 2 has 10 values, expected 9",
        ),
        (
            with(19, "0 1 0 0 x 0 10 0 0"),
            19,
            "expected a number, found 'x'",
        ),
        (with(21, "0 1 0 0 0 nan 30 0 0"), 21, "non-finite value"),
        (
            with(17, "Frames: 4"),
            17,
            "Frames: says 4 but file has 3 frame lines",
        ),
        (
            with(17, "Frames: 2"),
            21,
            "Frames: says 2 but file has 3 frame lines",
        ),
        (
            with(17, "Frames: 99999999999999"),
            17,
            "says 99999999999999 but file has 3",
        ),
        (with(17, "Frames: -3"), 17, "expected a frame count"),
        (with(18, "Frame Time: 0"), 18, "negative or zero frame time"),
        (with(18, "Frame Time: inf"), 18, "non-finite"),
        (with(18, "Rate: 0.1"), 18, "expected 'Frame Time:'"),
        (with(8, "\t\tFOO 0 -1 0"), 8, "expected OFFSET, found 'FOO'"),
        (
            with(8, "\t\tOFFSET 0 -1"),
            9,
            "expected a number after OFFSET, found 'CHANNELS'",
        ),
        (
            with(9, "\t\tCHANNELS 3 Zrotation Xrotation Wrotation"),
            9,
            "unknown channel name 'Wrotation'",
        ),
        (
            with(9, "\t\tCHANNELS 4 Zrotation Xrotation Yrotation"),
            10,
            "CHANNELS says 4 but lists 3",
        ),
        (
            with(9, "\t\tCHANNELS 2 Zrotation Xrotation Yrotation"),
            9,
            "outside a CHANNELS list",
        ),
        (
            with(9, "\t\tCHANNELS 3 Zrotation Xrotation Xrotation"),
            9,
            "listed twice",
        ),
        (with(6, "\tJOINT"), 6, "joint name missing"),
        (with(14, "\t"), 16, "not closed"),
        (with(14, "\t}\n}"), 16, "unbalanced '}'"),
        (with(16, "MOTIONS"), 16, "expected ROOT or MOTION"),
        (with(1, "HIERARCHIES"), 1, "expected HIERARCHY"),
        (lines[..15].join("\n"), 15, "missing MOTION"),
    ];
    for (text, line, reason) in cases {
        let (got_line, got_reason) = bvh_error(text.as_bytes());
        assert!(
            got_line == line && got_reason.contains(reason),
            "got line {got_line} '{got_reason}', expected line {line} '{reason}' in\n{text}"
        );
    }
    // Any UTF-8 is a name, spaces included; invalid UTF-8 is an error on
    // its line.
    let odd = good.replace("JOINT Leg", "JOINT Left \u{7f}Leg é");
    let m = import(odd.as_bytes(), &BvhOptions::default()).unwrap();
    assert_eq!(m.skeleton.joint(1).name, "Left \u{7f}Leg é");
    assert_eq!(m.skeleton.joint(2).name, "Left \u{7f}Leg é_End");
    let mut bytes = good.as_bytes().to_vec();
    let at = good.find("Leg").unwrap();
    bytes[at] = 0xff;
    let (line, reason) = bvh_error(&bytes);
    assert_eq!(line, 6);
    assert!(reason.contains("UTF-8"), "{reason}");
}
