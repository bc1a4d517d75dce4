//! The demo characters checked against their own ground truth, through the
//! public API only: clips are sampled with `Clip::sample`, joints placed
//! with `model_space`, and the heel / toe-tip markers computed from the
//! truth's joint names and offsets.
//!
//! Tolerances:
//! - At key times the clip holds exactly what the generator solved, so
//!   markers must match the truth to float precision: [`AT_KEY`] = 0.1 mm
//!   (the error seen is ~1e-6 m; f32 positions near 1 m carry ~1e-7).
//! - Between keys, each joint's rotation is slerped on its own, so a chain
//!   of bones no longer ends exactly on the straight path the IK made. The
//!   error is second order in the per-key motion: one bone of length `L`
//!   turning by `Δθ` strays by its sagitta `L Δθ² / 8`, with `Δθ ≈ d / L`
//!   for a per-key travel `d = speed / fps`. So between keys the tolerance
//!   is `0.5 mm + K d²`, with `K` per character set to about 1.5 times the
//!   worst ratio measured over all gaits and key rates (biped 0.19,
//!   quadruped 0.49, hexapod 0.47). The largest errors seen are a few
//!   millimetres where keys are sparse (24 fps: biped run 4.0 mm, dog trot
//!   5.8 mm, 10–15 cm of travel per key), about a millimetre at 60 fps
//!   and a fraction of one at 120. Slides and wrong speeds are caught at
//!   the keys, where the check is tight.

use footfall::demo::{self, Demo, DemoOptions, GaitKind, GaitTruth, LegTiming};
use footfall::{model_space, Attachment, Clip, Pose, Property, Skeleton, Wrap};
use glam::{Affine3A, Mat4, Vec3};

const AT_KEY: f32 = 1e-4;

/// `K` of the between-key tolerance (see the module docs).
fn interpolation_k(character: &str) -> f32 {
    match character {
        "biped" => 0.3,
        "quadruped" => 0.75,
        _ => 0.7,
    }
}

/// Marker positions of every leg at a time.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Feet {
    heel: Vec3,
    tip: Vec3,
}

/// Samples one clip of a demo and places its markers.
struct Probe<'a> {
    skeleton: &'a Skeleton,
    clip: &'a Clip,
    truth: &'a GaitTruth,
    /// Per leg: ankle joint, heel offset, toe joint, toe-tip offset.
    legs: Vec<(usize, Vec3, usize, Vec3)>,
    keys: Vec<f32>,
    root_motion: bool,
    /// Marker tolerance between keys.
    loose: f32,
    pose: Pose,
    model: Vec<Affine3A>,
}

impl<'a> Probe<'a> {
    fn new(character: &str, demo: &'a Demo, clip: &str, root_motion: bool) -> Self {
        let skeleton = &demo.model.skeleton;
        let clip = demo.model.clip(clip).expect("clip exists");
        let truth = demo
            .gaits
            .iter()
            .find(|g| g.clip == clip.name)
            .expect("truth exists");
        let find = |n: &str| skeleton.find(n).expect("truth names a joint") as usize;
        let legs = demo
            .legs
            .iter()
            .map(|l| {
                (
                    find(&l.ankle),
                    l.heel_offset,
                    find(&l.toe),
                    l.toe_tip_offset,
                )
            })
            .collect();
        let keys = clip.key_times();
        let per_key = truth.speed_mps * (keys[1] - keys[0]);
        Self {
            skeleton,
            clip,
            truth,
            legs,
            keys,
            root_motion,
            loose: 5e-4 + interpolation_k(character) * per_key * per_key,
            pose: skeleton.rest_pose(),
            model: vec![Affine3A::IDENTITY; skeleton.len()],
        }
    }

    /// Keys in one loop (the last key repeats the first).
    fn n(&self) -> usize {
        self.keys.len() - 1
    }

    /// Markers at clip time `t` in [0, duration].
    fn at_time(&mut self, t: f32) -> Vec<Feet> {
        self.clip
            .sample(self.skeleton, t, Wrap::Clamp, &mut self.pose);
        model_space(self.skeleton, self.pose.locals(), &mut self.model);
        self.legs
            .iter()
            .map(|&(a, h, t, o)| Feet {
                heel: self.model[a].transform_point3(h),
                tip: self.model[t].transform_point3(o),
            })
            .collect()
    }

    /// Markers at unwrapped key position `j + f` (`j` may exceed one loop;
    /// with root motion, each whole loop adds the stride, as a player of
    /// root motion would).
    fn at(&mut self, j: usize, f: f32) -> Vec<Feet> {
        let (n, k) = (self.n(), j % self.n());
        let t = self.keys[k] + f * (self.keys[k + 1] - self.keys[k]);
        let loops = (j / n) as f32;
        let shift = if self.root_motion {
            Vec3::Z * (loops * self.truth.speed_mps * self.truth.duration_s)
        } else {
            Vec3::ZERO
        };
        self.at_time(t)
            .into_iter()
            .map(|m| Feet {
                heel: m.heel + shift,
                tip: m.tip + shift,
            })
            .collect()
    }

    /// The key index of a truth fraction; contact instants must be keys.
    fn key_of(&self, fraction: f32) -> usize {
        let x = fraction * self.n() as f32;
        assert!(
            (x - x.round()).abs() < 1e-3,
            "{}: event {fraction} is not on a key",
            self.clip.name
        );
        x.round() as usize % self.n()
    }

    /// Unwrapped `[from, to]` key range of a cyclic interval.
    fn span(&self, from: f32, to: f32) -> (usize, usize) {
        let (a, b) = (self.key_of(from), self.key_of(to));
        (a, if b < a { b + self.n() } else { b })
    }
}

fn build(name: &str, options: &DemoOptions) -> Demo {
    demo::build(name, options).unwrap_or_else(|e| panic!("{name} with {options:?}: {e}"))
}

/// The option sets every cycle is checked under.
fn variants() -> Vec<(String, DemoOptions)> {
    let base = DemoOptions::default();
    let mut v = vec![
        ("default".to_string(), base.clone()),
        (
            "root motion".into(),
            DemoOptions {
                root_motion: true,
                ..base.clone()
            },
        ),
        (
            "phase shift 0.5".into(),
            DemoOptions {
                phase_shift: 0.5,
                ..base.clone()
            },
        ),
    ];
    for fps in [24.0, 30.0, 60.0, 120.0] {
        v.push((
            format!("{fps} fps"),
            DemoOptions {
                fps,
                ..base.clone()
            },
        ));
    }
    v
}

/// Planted from the later strike to the earlier lift: both markers on the
/// ground, moving at exactly −speed along Z (or still with root motion),
/// at keys tightly and between keys within [`Probe::loose`].
fn check_planted(p: &mut Probe, leg: usize, timing: &LegTiming, fps: f32, what: &str) {
    let speed = if p.root_motion {
        0.0
    } else {
        p.truth.speed_mps
    };
    let (a, b) = p.span(timing.toe_strike, timing.heel_lift);
    assert!(b > a, "{what}: leg {leg} has no flat stance");
    let start = p.at(a, 0.0)[leg];
    let expect = |m: Vec3, s: Vec3, keys: f32| s - Vec3::Z * (speed * keys / fps) - m;
    for j in a..=b {
        for f in [0.0, 0.25, 0.5, 0.75] {
            if j == b && f > 0.0 {
                break;
            }
            let tol = AT_KEY + if f == 0.0 { 0.0 } else { p.loose };
            let m = p.at(j, f)[leg];
            let keys = (j - a) as f32 + f;
            for (name, got, s) in [("heel", m.heel, start.heel), ("toe tip", m.tip, start.tip)] {
                assert!(
                    got.y.abs() < tol,
                    "{what}: leg {leg} {name} at key {j}+{f}: height {}",
                    got.y
                );
                let err = expect(got, s, keys).length();
                assert!(
                    err < tol,
                    "{what}: leg {leg} {name} at key {j}+{f} is {err} m off its planted path"
                );
            }
        }
    }
}

/// Rolls (biped): between heel strike and toe strike only the heel is down;
/// between heel lift and toe lift only the toe tip.
fn check_rolls(p: &mut Probe, leg: usize, t: &LegTiming, what: &str) {
    let (hs, ts) = p.span(t.heel_strike, t.toe_strike);
    for j in hs..ts {
        let m = p.at(j, 0.0)[leg];
        assert!(
            m.heel.y.abs() < AT_KEY,
            "{what}: leg {leg} heel not down at key {j}"
        );
        assert!(
            m.tip.y > 1e-3,
            "{what}: leg {leg} toe tip already down at key {j}"
        );
    }
    let (hl, tl) = p.span(t.heel_lift, t.toe_lift);
    for j in hl + 1..=tl {
        let m = p.at(j, 0.0)[leg];
        assert!(
            m.tip.y.abs() < AT_KEY,
            "{what}: leg {leg} toe tip not down at key {j}"
        );
        assert!(
            m.heel.y > 1e-3,
            "{what}: leg {leg} heel still down at key {j}"
        );
    }
}

/// Swing from the later lift to the next strike: both markers above the
/// ground at every key inside, with clear clearance in the middle third.
fn check_swing(p: &mut Probe, leg: usize, t: &LegTiming, what: &str) {
    let (a, b) = p.span(t.toe_lift, t.heel_strike);
    assert!(b >= a + 2, "{what}: leg {leg} swing has no inside");
    for j in a + 1..b {
        let m = p.at(j, 0.0)[leg];
        let low = m.heel.y.min(m.tip.y);
        assert!(
            low > 5e-4,
            "{what}: leg {leg} touches the ground mid-swing at key {j} ({low})"
        );
        let s = (j - a) as f32 / (b - a) as f32;
        if (1.0 / 3.0..=2.0 / 3.0).contains(&s) {
            assert!(
                low > 0.01,
                "{what}: leg {leg} clears only {low} m at key {j}"
            );
        }
    }
}

#[test]
fn every_cycle_keeps_its_truth_under_every_option() {
    for name in demo::NAMES {
        for (label, options) in variants() {
            let demo = build(name, &options);
            for truth in demo.gaits.iter().filter(|g| g.kind == GaitKind::Cycle) {
                let what = format!("{name} {} ({label})", truth.clip);
                let mut p = Probe::new(name, &demo, &truth.clip, options.root_motion);
                assert_eq!(truth.duration_s, p.clip.duration(), "{what}");
                let keys = truth.duration_s * options.fps;
                assert!((keys - keys.round()).abs() < 1e-3, "{what}: not whole keys");
                assert_eq!(truth.direction, Vec3::Z);
                assert_eq!(truth.legs.len(), demo.legs.len());
                for (leg, timing) in truth.legs.iter().enumerate() {
                    check_planted(&mut p, leg, timing, options.fps, &what);
                    check_rolls(&mut p, leg, timing, &what);
                    check_swing(&mut p, leg, timing, &what);
                }
                // Never below the ground anywhere in the loop.
                for j in 0..p.n() {
                    for m in p.at(j, 0.0) {
                        assert!(
                            m.heel.y > -AT_KEY && m.tip.y > -AT_KEY,
                            "{what}: below ground at key {j}"
                        );
                    }
                }
            }
        }
    }
}

#[test]
fn idle_feet_stay_planted() {
    for name in demo::NAMES {
        for fps in [24.0, 30.0, 120.0] {
            let options = DemoOptions {
                fps,
                ..Default::default()
            };
            let demo = build(name, &options);
            let truth = &demo.gaits[0];
            assert_eq!(
                (truth.clip.as_str(), truth.kind),
                ("idle", GaitKind::Grounded)
            );
            assert!(
                truth.legs.is_empty() && truth.speed_mps == 0.0 && truth.direction == Vec3::ZERO
            );
            assert!(
                (2.0..=3.0).contains(&truth.duration_s),
                "{name}: idle lasts {}",
                truth.duration_s
            );
            let mut p = Probe::new(name, &demo, "idle", false);
            let start = p.at(0, 0.0);
            let mut body_moves = false;
            for j in 0..p.n() {
                for f in [0.0, 0.5] {
                    let tol = AT_KEY + if f == 0.0 { 0.0 } else { p.loose };
                    for (m, s) in p.at(j, f).iter().zip(&start) {
                        for (got, s) in [(m.heel, s.heel), (m.tip, s.tip)] {
                            assert!(
                                got.y.abs() < tol,
                                "{name} idle: marker height {} at key {j}+{f}",
                                got.y
                            );
                            assert!(
                                (got - s).length() < tol,
                                "{name} idle: marker drifts at key {j}+{f}"
                            );
                        }
                    }
                }
                // Not a single frame: the body does move.
                let body = p
                    .clip
                    .tracks()
                    .iter()
                    .find(|t| t.property() == Property::Translation)
                    .expect("body track")
                    .joint() as usize;
                let hips = &p.pose.locals()[body];
                body_moves |=
                    (hips.translation - p.skeleton.joints()[body].rest.translation).length() > 1e-3;
            }
            assert!(body_moves, "{name} idle is a still pose");
        }
    }
}

/// Cyclic distance from `a` forward to `b`, in [0, 1).
fn ahead(a: f32, b: f32) -> f32 {
    (b - a).rem_euclid(1.0)
}

#[test]
fn biped_rolls_heel_to_toe_and_alternates_feet() {
    let demo = build("biped", &DemoOptions::default());
    assert_eq!(
        demo.legs
            .iter()
            .map(|l| l.name.as_str())
            .collect::<Vec<_>>(),
        ["left", "right"]
    );
    for (clip, duty) in [("walk", 0.62), ("run", 0.38)] {
        let truth = demo.gaits.iter().find(|g| g.clip == clip).expect("gait");
        let n = truth.duration_s * 30.0;
        for t in &truth.legs {
            let roll_in = ahead(t.heel_strike, t.toe_strike);
            assert!(
                roll_in > 0.0 && roll_in < 0.15,
                "{clip}: heel then toe strike, got {t:?}"
            );
            assert!(
                ahead(t.heel_strike, t.heel_lift) < ahead(t.heel_strike, t.toe_lift),
                "{clip}: heel lifts first"
            );
            let stance = ahead(t.heel_strike, t.toe_lift);
            assert!(
                (stance - duty).abs() <= 0.5 / n + 1e-4,
                "{clip}: duty {stance}"
            );
        }
        let half = ahead(truth.legs[0].heel_strike, truth.legs[1].heel_strike);
        assert!(
            (half - 0.5).abs() <= 0.5 / n + 1e-4,
            "{clip}: feet {half} apart"
        );
        // Toes up at heel strike: the toe tip is centimetres above ground.
        let mut p = Probe::new("biped", &demo, clip, false);
        let hs = p.key_of(truth.legs[0].heel_strike);
        let at_strike = p.at(hs, 0.0)[0];
        assert!(
            at_strike.heel.y.abs() < AT_KEY && at_strike.tip.y > 0.03,
            "{clip}: {at_strike:?}"
        );
        // The run has a flight phase, the walk a double support.
        let down = |m: &Feet| m.heel.y.min(m.tip.y) < AT_KEY;
        let all: Vec<Vec<Feet>> = (0..p.n()).map(|j| p.at(j, 0.0)).collect();
        if clip == "run" {
            assert!(
                all.iter().any(|f| !f.iter().any(down)),
                "run without flight"
            );
        } else {
            assert!(
                all.iter().any(|f| f.iter().all(down)),
                "walk without double support"
            );
            assert!(
                all.iter().all(|f| f.iter().any(down)),
                "walk with a flight phase"
            );
        }
    }
}

#[test]
fn quadruped_walks_in_lateral_sequence_and_trots_in_diagonals() {
    let demo = build("quadruped", &DemoOptions::default());
    let leg = |name: &str| demo.legs.iter().position(|l| l.name == name).expect("leg");
    let (lf, rf, lh, rh) = (
        leg("front_left"),
        leg("front_right"),
        leg("hind_left"),
        leg("hind_right"),
    );
    let walk = demo.gaits.iter().find(|g| g.clip == "walk").expect("walk");
    let tol = 0.5 / (walk.duration_s * 30.0) + 1e-4;
    let strike = |i: usize| walk.legs[i].heel_strike;
    for (a, b) in [(lh, lf), (lf, rh), (rh, rf), (rf, lh)] {
        // Each footfall is rounded to a key: a gap is off by up to one.
        let gap = ahead(strike(a), strike(b));
        assert!(
            (gap - 0.25).abs() <= 2.0 * tol,
            "walk footfalls {a}→{b} are {gap} apart"
        );
    }
    for t in &walk.legs {
        assert!((ahead(t.heel_strike, t.toe_lift) - 0.65).abs() <= tol);
        // Flat landing; the heel of the pad peels off before the toes.
        assert_eq!(t.heel_strike, t.toe_strike);
        assert!(ahead(t.heel_strike, t.heel_lift) < ahead(t.heel_strike, t.toe_lift));
    }
    let trot = demo.gaits.iter().find(|g| g.clip == "run").expect("run");
    assert_eq!(trot.legs[lh], trot.legs[rf]);
    assert_eq!(trot.legs[rh], trot.legs[lf]);
    let tol = 0.5 / (trot.duration_s * 30.0) + 1e-4;
    assert!((ahead(trot.legs[lh].heel_strike, trot.legs[rh].heel_strike) - 0.5).abs() <= tol);
}

#[test]
fn hexapod_steps_in_alternating_tripods() {
    let demo = build("hexapod", &DemoOptions::default());
    let leg = |name: &str| demo.legs.iter().position(|l| l.name == name).expect("leg");
    let a = ["front_left", "mid_right", "hind_left"].map(leg);
    let b = ["front_right", "mid_left", "hind_right"].map(leg);
    for l in &demo.legs {
        assert_eq!(
            (l.ankle.as_str(), l.heel_offset),
            (l.toe.as_str(), l.toe_tip_offset),
            "point feet"
        );
    }
    for (clip, duty) in [("walk", 0.6), ("run", 0.5)] {
        let g = demo.gaits.iter().find(|g| g.clip == clip).expect("gait");
        for tripod in [a, b] {
            for i in tripod {
                assert_eq!(g.legs[i], g.legs[tripod[0]], "{clip}: tripod legs differ");
            }
        }
        let tol = 0.5 / (g.duration_s * 30.0) + 1e-4;
        assert!((ahead(g.legs[a[0]].heel_strike, g.legs[b[0]].heel_strike) - 0.5).abs() <= tol);
        for t in &g.legs {
            assert_eq!((t.heel_strike, t.heel_lift), (t.toe_strike, t.toe_lift));
            assert!(
                (ahead(t.heel_strike, t.toe_lift) - duty).abs() <= tol,
                "{clip}: duty"
            );
        }
    }
}

#[test]
fn phase_shift_renumbers_keys_and_root_motion_adds_travel() {
    for name in demo::NAMES {
        let base = build(name, &DemoOptions::default());
        let shifted = build(
            name,
            &DemoOptions {
                phase_shift: 0.5,
                ..Default::default()
            },
        );
        let moving = build(
            name,
            &DemoOptions {
                root_motion: true,
                ..Default::default()
            },
        );
        for g in &base.gaits {
            let mut p0 = Probe::new(name, &base, &g.clip, false);
            let mut p1 = Probe::new(name, &shifted, &g.clip, false);
            let mut p2 = Probe::new(name, &moving, &g.clip, true);
            let n = p0.n();
            let s = (0.5 * n as f32).round() as usize;
            let g1 = &shifted
                .gaits
                .iter()
                .find(|x| x.clip == g.clip)
                .expect("gait");
            for (t0, t1) in g.legs.iter().zip(&g1.legs) {
                let want = (t0.heel_strike - s as f32 / n as f32).rem_euclid(1.0);
                let d = ahead(want, t1.heel_strike);
                assert!(d.min(1.0 - d) < 1e-4, "{name} {}: shifted timing", g.clip);
            }
            for j in 0..n {
                let plain = p0.at(j, 0.0);
                // The shifted clip's key j is the plain clip's key j + s.
                for (a, b) in p0.at((j + s) % n, 0.0).iter().zip(p1.at(j, 0.0)) {
                    let d = (a.heel - b.heel).length().max((a.tip - b.tip).length());
                    assert!(d < 1e-5, "{name} {} shift: key {j} differs by {d}", g.clip);
                }
                // Root motion: the same feet, carried forward by speed × t.
                let travel = Vec3::Z * (g.speed_mps * p0.keys[j]);
                for (moved, still) in p2.at(j, 0.0).iter().zip(&plain) {
                    let d = (moved.heel - still.heel - travel)
                        .length()
                        .max((moved.tip - still.tip - travel).length());
                    assert!(
                        d < AT_KEY,
                        "{name} {} root motion: key {j} off by {d}",
                        g.clip
                    );
                }
            }
            // Root motion lives on the root joint and nowhere else.
            let root_track = moving
                .model
                .clip(&g.clip)
                .expect("clip")
                .tracks()
                .iter()
                .any(|t| t.joint() == 0);
            assert!(
                root_track,
                "{name} {}: no root track with root motion",
                g.clip
            );
            let no_root = base
                .model
                .clip(&g.clip)
                .expect("clip")
                .tracks()
                .iter()
                .all(|t| t.joint() != 0);
            assert!(no_root, "{name} {}: root track without root motion", g.clip);
        }
    }
}

#[test]
fn loops_are_seamless_and_keyed_at_fps() {
    for name in demo::NAMES {
        for fps in [24.0, 60.0] {
            let demo = build(
                name,
                &DemoOptions {
                    fps,
                    ..Default::default()
                },
            );
            for clip in &demo.model.clips {
                for track in clip.tracks() {
                    assert_eq!(track.interpolation(), footfall::Interpolation::Linear);
                    let times = track.times();
                    assert_eq!(*times.last().expect("keys"), clip.duration());
                    for (k, t) in times.iter().enumerate() {
                        assert!(
                            (t - k as f32 / fps).abs() < 1e-5,
                            "{name} {}: key {k} at {t}",
                            clip.name
                        );
                    }
                    let c = track.property().components();
                    let v = track.values();
                    assert_eq!(
                        &v[..c],
                        &v[v.len() - c..],
                        "{name} {}: loop does not close",
                        clip.name
                    );
                }
            }
        }
    }
}

#[test]
fn no_leg_locks_straight() {
    // The IK-solved knee (stifle, elbow, tibia joint) keeps at least 0.5 %
    // slack: a locked knee looks robotic and makes the IK ill-conditioned.
    // The other joints between hip and ankle (hock, carpus, coxa) are set
    // to animated angles, and a dog's carpus is nearly straight by nature.
    for name in demo::NAMES {
        // Position of the knee in the hip → ankle chain.
        let knee: usize = if *name == "hexapod" { 2 } else { 1 };
        let demo = build(name, &DemoOptions::default());
        let sk = &demo.model.skeleton;
        let mut pose = sk.rest_pose();
        let mut model = vec![Affine3A::IDENTITY; sk.len()];
        let at = |model: &[Affine3A], j: u16| Vec3::from(model[j as usize].translation);
        for clip in &demo.model.clips {
            for t in clip.key_times() {
                clip.sample(sk, t, Wrap::Clamp, &mut pose);
                model_space(sk, pose.locals(), &mut model);
                for leg in &demo.legs {
                    let hip = sk.find(&leg.hip).expect("hip");
                    let ankle = sk.find(&leg.ankle).expect("ankle");
                    let chain = sk.chain(hip, ankle).expect("hip above ankle");
                    let [a, b, c] = [knee - 1, knee, knee + 1].map(|i| at(&model, chain[i]));
                    let ratio = (c - a).length() / ((b - a).length() + (c - b).length());
                    assert!(
                        ratio < 0.995,
                        "{name} {} leg {}: knee straight ({ratio})",
                        clip.name,
                        leg.name
                    );
                }
            }
        }
    }
}

#[test]
fn every_key_rate_builds() {
    // Rounding the period and the contact events to whole keys changes
    // stride and duty a little at every rate; none may push a foot out of
    // reach, even with the largest jitter.
    for name in demo::NAMES {
        for step in 0..=440 {
            let fps = demo::MIN_FPS + 0.25 * step as f32;
            let options = DemoOptions {
                fps,
                jitter_m: demo::MAX_JITTER_M,
                seed: step,
                ..Default::default()
            };
            if let Err(e) = demo::build(name, &options) {
                panic!("{name} at {fps} fps: {e}");
            }
        }
    }
}

#[test]
fn building_is_deterministic_and_seeded() {
    for name in demo::NAMES {
        let o = DemoOptions {
            jitter_m: 0.002,
            seed: 11,
            ..Default::default()
        };
        assert_eq!(build(name, &o), build(name, &o), "{name}");
        let other = DemoOptions {
            seed: 12,
            ..o.clone()
        };
        assert_ne!(
            build(name, &o).model.clips,
            build(name, &other).model.clips,
            "{name}: seed ignored"
        );
    }
}

#[test]
fn jitter_moves_markers_by_at_most_its_amplitude() {
    let jitter = 0.002;
    for name in demo::NAMES {
        let clean = build(name, &DemoOptions::default());
        let noisy = build(
            name,
            &DemoOptions {
                jitter_m: jitter,
                seed: 3,
                ..Default::default()
            },
        );
        for g in &clean.gaits {
            let mut a = Probe::new(name, &clean, &g.clip, false);
            let mut b = Probe::new(name, &noisy, &g.clip, false);
            let mut largest: f32 = 0.0;
            for j in 0..a.n() {
                for f in [0.0, 0.5] {
                    // Per component, the two key-to-key chords differ by at
                    // most the jitter; each clip strays from its chord by at
                    // most its between-key tolerance.
                    let loose = if f == 0.0 { 0.0 } else { a.loose + b.loose };
                    let tol = jitter + AT_KEY + loose;
                    for (m, n) in a.at(j, f).iter().zip(b.at(j, f)) {
                        for d in [m.heel - n.heel, m.tip - n.tip] {
                            let d = d.abs().max_element();
                            assert!(
                                d <= tol,
                                "{name} {}: jitter moved a marker {d} m at key {j}+{f}",
                                g.clip
                            );
                            largest = largest.max(d);
                        }
                    }
                }
            }
            assert!(
                largest > jitter / 4.0,
                "{name} {}: jitter had no effect ({largest})",
                g.clip
            );
        }
    }
}

#[test]
fn bad_options_and_names_are_errors() {
    let bad = [
        DemoOptions {
            fps: 0.0,
            ..Default::default()
        },
        DemoOptions {
            fps: -30.0,
            ..Default::default()
        },
        DemoOptions {
            fps: 1000.5,
            ..Default::default()
        },
        DemoOptions {
            fps: f32::NAN,
            ..Default::default()
        },
        DemoOptions {
            fps: f32::INFINITY,
            ..Default::default()
        },
        DemoOptions {
            fps: demo::MIN_FPS - 0.1,
            ..Default::default()
        },
        DemoOptions {
            jitter_m: -0.001,
            ..Default::default()
        },
        DemoOptions {
            jitter_m: f32::NAN,
            ..Default::default()
        },
        DemoOptions {
            jitter_m: 0.5,
            ..Default::default()
        },
        DemoOptions {
            phase_shift: f32::INFINITY,
            ..Default::default()
        },
    ];
    for name in demo::NAMES {
        for o in &bad {
            let r = demo::build(name, o);
            assert!(
                matches!(r, Err(footfall::Error::Invalid(_))),
                "{name} accepted {o:?}"
            );
        }
    }
    let err = demo::build("octopus", &DemoOptions::default()).expect_err("unknown");
    let msg = err.to_string();
    assert!(matches!(err, footfall::Error::Invalid(_)));
    for name in demo::NAMES {
        assert!(msg.contains(name), "'{msg}' does not list {name}");
    }
    // The extremes of the valid range work.
    assert!(demo::build(
        "hexapod",
        &DemoOptions {
            fps: 1000.0,
            ..Default::default()
        }
    )
    .is_ok());
    assert!(demo::build(
        "biped",
        &DemoOptions {
            phase_shift: -3.25,
            jitter_m: demo::MAX_JITTER_M,
            ..Default::default()
        }
    )
    .is_ok());
}

#[test]
fn models_are_valid_skinned_characters() {
    for (name, joints) in [
        ("biped", 20..=24),
        ("quadruped", 20..=32),
        ("hexapod", 20..=32),
    ] {
        let demo = build(name, &DemoOptions::default());
        let m = &demo.model;
        let sk = &m.skeleton;
        assert!(joints.contains(&sk.len()), "{name} has {} joints", sk.len());
        assert_eq!(sk.joint(0).name, "root");
        assert_eq!(sk.joint(0).rest.translation, Vec3::ZERO);
        let names: Vec<&str> = m.clips.iter().map(|c| c.name.as_str()).collect();
        assert_eq!(names, ["idle", "walk", "run"]);
        assert_eq!(demo.gaits.len(), 3);
        let mut rest = vec![Affine3A::IDENTITY; sk.len()];
        model_space(sk, sk.rest_pose().locals(), &mut rest);
        assert_eq!(m.skins.len(), 1);
        let skin = &m.skins[0];
        assert_eq!(skin.joints.len(), skin.inverse_bind.len());
        for (&j, ib) in skin.joints.iter().zip(&skin.inverse_bind) {
            assert!((j as usize) < sk.len());
            let product = *ib * Mat4::from(rest[j as usize]);
            assert!(
                product.abs_diff_eq(Mat4::IDENTITY, 1e-5),
                "{name}: inverse bind of joint {j}"
            );
        }
        assert!(!m.meshes.is_empty());
        let mut lowest = f32::MAX;
        let mut lowest_joints = Vec::new();
        for mesh in &m.meshes {
            assert_eq!(mesh.attachment, Attachment::Skin(0));
            assert!(mesh.material.is_some_and(|i| i < m.materials.len()));
            let n = mesh.positions.len();
            assert!(
                n > 0
                    && mesh.normals.len() == n
                    && mesh.joints.len() == n
                    && mesh.weights.len() == n
            );
            assert!(mesh.indices.len() % 3 == 0 && mesh.indices.iter().all(|&i| (i as usize) < n));
            for v in 0..n {
                assert!((mesh.normals[v].length() - 1.0).abs() < 1e-5);
                assert!(mesh.joints[v]
                    .iter()
                    .all(|&j| (j as usize) < skin.joints.len()));
                assert!((mesh.weights[v].iter().sum::<f32>() - 1.0).abs() < 1e-6);
                let y = mesh.positions[v].y;
                if y < lowest - 1e-6 {
                    lowest = y;
                    lowest_joints.clear();
                }
                if (y - lowest).abs() <= 1e-6 {
                    lowest_joints.push(skin.joints[mesh.joints[v][0] as usize]);
                }
            }
        }
        // The lowest vertices are the feet, at the markers' height (the
        // ground at rest), and every heel and toe joint has some.
        assert!(lowest.abs() < 1e-6, "{name}: lowest vertex at {lowest}");
        for leg in &demo.legs {
            for joint in [&leg.ankle, &leg.toe] {
                let j = sk.find(joint).expect("joint");
                assert!(
                    lowest_joints.contains(&j),
                    "{name}: no lowest vertex on {joint}"
                );
            }
            let hip = sk.find(&leg.hip).expect("hip");
            let ankle = sk.find(&leg.ankle).expect("ankle");
            let toe = sk.find(&leg.toe).expect("toe");
            assert!(
                sk.chain(hip, ankle).expect("hip above ankle").len() >= 3,
                "{name} {}: fewer than two segments",
                leg.name
            );
            assert!(
                sk.chain(ankle, toe).is_some(),
                "{name} {}: toe not under ankle",
                leg.name
            );
            let heel = rest[ankle as usize].transform_point3(leg.heel_offset);
            let tip = rest[toe as usize].transform_point3(leg.toe_tip_offset);
            assert!(
                heel.y.abs() < 1e-6 && tip.y.abs() < 1e-6,
                "{name} {}: rest markers off the ground",
                leg.name
            );
            assert!(leg.foot_length > 0.0 && leg.foot_width > 0.0);
        }
        assert!(lowest_joints.iter().all(|j| demo
            .legs
            .iter()
            .any(|l| { sk.joint(*j).name == l.ankle || sk.joint(*j).name == l.toe })));
    }
}

#[test]
fn truth_serialises() {
    let demo = build("quadruped", &DemoOptions::default());
    let json = serde_json::to_string(&(&demo.legs, &demo.gaits)).expect("serialise");
    assert!(json.contains("\"kind\":\"grounded\"") && json.contains("hind_left"));
}
