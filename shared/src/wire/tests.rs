//! Whole frames: encode → decode reproduces the quantised states exactly
//! (keyframes and deltas), and hostile bytes get an error, never a panic.

use super::test_support::{layout, random_frame, skeleton, step, Rng};
use super::*;
use crate::Error;
use glam::Vec3;

fn header(tick: u64, baseline: Option<u64>) -> Header {
    Header {
        world: 3,
        tick,
        server_time_us: tick * 16_667,
        baseline,
    }
}

/// A second model: another skeleton, four legs, one motion.
fn other_layout() -> Layout {
    Layout::from_parts(&skeleton(1.0), 4, 1, 0.002).unwrap()
}

fn no_baseline(_: u64, _: u32) -> Option<&'static Quantized> {
    None
}

#[test]
fn keyframes_round_trip_exactly() {
    let (a, b) = (layout(), other_layout());
    let mut rng = Rng(41);
    let mut w = FrameWriter::new();
    for tick in 0..50 {
        let qs: Vec<(u32, u32, Quantized)> = (0..4u32)
            .map(|id| {
                let l = if id % 2 == 0 { &a } else { &b };
                (
                    id * 1000,
                    id % 2,
                    Quantized::from_frame(&random_frame(l, &mut rng), l),
                )
            })
            .collect();
        w.begin(&header(tick, None));
        for (id, model, q) in &qs {
            let l = if *model == 0 { &a } else { &b };
            w.character(*id, *model, q, l, None).unwrap();
        }
        w.removed(77).unwrap();
        w.removed(u32::MAX).unwrap();
        let bytes = w.finish().to_vec();
        let layouts = |m: u32| match m {
            0 => Some(&a),
            1 => Some(&b),
            _ => None,
        };
        let f = decode(&bytes, &layouts, &no_baseline).unwrap();
        assert_eq!(f.header, header(tick, None));
        assert_eq!(f.removed, vec![77, u32::MAX]);
        assert_eq!(f.characters.len(), 4);
        for (c, (id, model, q)) in f.characters.iter().zip(&qs) {
            assert_eq!((c.id, c.model, c.keyframe), (*id, *model, true));
            assert_eq!(&c.q, q);
        }
    }
}

/// A client and a server walking `ticks` ticks: the server codes each
/// tick against the state `lag` ticks back, the client decodes with its
/// ring. Returns the mean delta entry size.
fn walk(ticks: u64, lag: u64, turn: f32) -> f64 {
    let layout = layout();
    let mut rng = Rng(42 + lag);
    let mut frames = vec![
        random_frame(&layout, &mut rng),
        random_frame(&layout, &mut rng),
    ];
    let mut server = Baselines::new(16);
    let mut client = Baselines::new(16);
    let mut w = FrameWriter::new();
    let mut decoded = DecodedFrame::default();
    let mut sizes = Vec::new();
    for tick in 0..ticks {
        for f in &mut frames {
            *f = step(f, &mut rng, turn);
        }
        for (id, f) in frames.iter().enumerate() {
            server.insert_from(tick, id as u32, &Quantized::from_frame(f, &layout));
        }
        let baseline = (lag > 0 && tick >= lag).then(|| tick - lag);
        w.begin(&header(tick, baseline));
        for id in 0..frames.len() as u32 {
            let q = server.get(tick, id).unwrap();
            let base = baseline.and_then(|b| server.get(b, id));
            if base.is_some() {
                let mut one = Vec::new();
                encode_entry(&mut one, id, 0, q, &layout, base);
                sizes.push(one.len());
            }
            w.character(id, 0, q, &layout, base).unwrap();
        }
        let bytes = w.finish();
        decode_into(
            bytes,
            &|m| (m == 0).then_some(&layout),
            &|t, id| client.get(t, id),
            &mut decoded,
        )
        .unwrap();
        for c in &decoded.characters {
            assert_eq!(
                Some(&c.q),
                server.get(tick, c.id),
                "tick {tick} id {}",
                c.id
            );
            assert_eq!(c.keyframe, baseline.is_none());
        }
        assert!(client.record(&decoded));
    }
    sizes.iter().sum::<usize>() as f64 / sizes.len().max(1) as f64
}

#[test]
fn deltas_round_trip_exactly_and_are_smaller_than_keyframes() {
    let layout = layout();
    let mut rng = Rng(5);
    let q = Quantized::from_frame(&random_frame(&layout, &mut rng), &layout);
    let mut key = Vec::new();
    encode_entry(&mut key, 1, 0, &q, &layout, None);
    let one = walk(120, 1, 0.05);
    let six = walk(120, 6, 0.05);
    assert!(one < six, "{one} {six}");
    assert!(six < key.len() as f64, "{six} vs keyframe {}", key.len());
    // Unchanged: a few bytes whatever the model's size.
    let mut same = Vec::new();
    encode_entry(&mut same, 1, 0, &q, &layout, Some(&q));
    assert!(same.len() <= 6, "{}", same.len());
    // Unrelated states and extreme values still round trip.
    let mut far = random_frame(&layout, &mut rng);
    far.root_position = Vec3::new(1e30, -1e30, 0.0);
    far.legs[0].footprint.heel = Vec3::splat(-1e30);
    let far = Quantized::from_frame(&far, &layout);
    let mut other = random_frame(&layout, &mut rng);
    other.root_position = Vec3::new(-1e30, 1e30, 3.0);
    let other = Quantized::from_frame(&other, &layout);
    for (q, base) in [(&far, &other), (&other, &far), (&far, &q), (&q, &far)] {
        let mut w = FrameWriter::new();
        w.begin(&header(9, Some(8)));
        w.character(5, 0, q, &layout, Some(base)).unwrap();
        let bytes = w.finish();
        let f = decode(bytes, &|_| Some(&layout), &|_, _| Some(base)).unwrap();
        assert_eq!(&f.characters[0].q, q);
        assert!(!f.characters[0].keyframe);
    }
}

#[test]
fn shared_entries_are_the_same_bytes() {
    let layout = layout();
    let mut rng = Rng(6);
    let f0 = random_frame(&layout, &mut rng);
    let f1 = step(&f0, &mut rng, 0.1);
    let (q0, q1) = (
        Quantized::from_frame(&f0, &layout),
        Quantized::from_frame(&f1, &layout),
    );
    let mut entry = Vec::new();
    encode_entry(&mut entry, 12, 0, &q1, &layout, Some(&q0));
    let mut a = FrameWriter::new();
    a.begin(&header(2, Some(1)));
    a.character(12, 0, &q1, &layout, Some(&q0)).unwrap();
    let mut b = FrameWriter::new();
    b.begin(&header(2, Some(1)));
    b.raw_entry(&entry).unwrap();
    assert_eq!(a.finish(), b.finish());
    // A raw delta entry needs a baseline tick in the header; a truncated
    // or padded entry is refused.
    b.begin(&header(2, None));
    assert!(b.raw_entry(&entry).is_err());
    b.begin(&header(2, Some(1)));
    assert!(b.raw_entry(&entry[..entry.len() - 1]).is_err());
    let mut longer = entry.clone();
    longer.push(0);
    assert!(b.raw_entry(&longer).is_err());
    // Without a baseline tick, `character` writes a keyframe.
    b.begin(&header(2, None));
    b.character(12, 0, &q1, &layout, Some(&q0)).unwrap();
    let f = decode(b.finish(), &|_| Some(&layout), &no_baseline).unwrap();
    assert!(f.characters[0].keyframe);
    assert_eq!(f.characters[0].q, q1);
}

#[test]
fn the_writer_refuses_misuse() {
    let layout = layout();
    let q = Quantized::rest(&layout);
    let mut w = FrameWriter::new();
    assert!(w.character(1, 0, &q, &layout, None).is_err());
    assert!(w.removed(1).is_err());
    assert_eq!(w.finish(), &[] as &[u8]);
    w.begin(&header(1, None));
    for id in 0..MAX_CHARACTERS as u32 {
        w.character(id, 0, &q, &layout, None).unwrap();
    }
    let e = w.character(9999, 0, &q, &layout, None).unwrap_err();
    assert!(e.to_string().contains("full"), "{e}");
    let first = w.finish().to_vec();
    assert_eq!(w.finish(), &first[..]);
    assert!(w.character(9999, 0, &q, &layout, None).is_err());
    let f = decode(&first, &|_| Some(&layout), &no_baseline).unwrap();
    assert_eq!(f.characters.len(), MAX_CHARACTERS);
}

/// A frame with a bit of everything: keyframes of two models, deltas,
/// removed ids.
fn sample_frame() -> (Vec<u8>, Layout, Layout, Vec<Quantized>) {
    let (a, b) = (layout(), other_layout());
    let mut rng = Rng(7);
    let fa = random_frame(&a, &mut rng);
    let base = Quantized::from_frame(&fa, &a);
    let now = Quantized::from_frame(&step(&fa, &mut rng, 0.1), &a);
    let other = Quantized::from_frame(&random_frame(&b, &mut rng), &b);
    let mut w = FrameWriter::new();
    w.begin(&header(100, Some(94)));
    w.character(1, 0, &now, &a, Some(&base)).unwrap();
    w.character(2, 1, &other, &b, None).unwrap();
    w.character(300, 0, &now, &a, None).unwrap();
    w.removed(5).unwrap();
    w.removed(70_000).unwrap();
    let bytes = w.finish().to_vec();
    (bytes, a, b, vec![base, now, other])
}

fn decode_sample(
    bytes: &[u8],
    a: &Layout,
    b: &Layout,
    base: &Quantized,
) -> Result<DecodedFrame, Error> {
    decode(
        bytes,
        &|m| match m {
            0 => Some(a),
            1 => Some(b),
            _ => None,
        },
        &|t, id| (t == 94 && id == 1).then_some(base),
    )
}

fn wire_error(r: Result<DecodedFrame, Error>) -> (usize, String) {
    match r {
        Err(Error::Wire { at, reason }) => (at, reason),
        other => panic!("expected a wire error, got {other:?}"),
    }
}

#[test]
fn the_sample_frame_decodes() {
    let (bytes, a, b, qs) = sample_frame();
    let f = decode_sample(&bytes, &a, &b, &qs[0]).unwrap();
    let got: Vec<_> = f
        .characters
        .iter()
        .map(|c| (c.id, c.model, c.keyframe))
        .collect();
    assert_eq!(got, vec![(1, 0, false), (2, 1, true), (300, 0, true)]);
    assert_eq!(f.characters[0].q, qs[1]);
    assert_eq!(f.characters[1].q, qs[2]);
    assert_eq!(f.removed, vec![5, 70_000]);
    assert_eq!(decode_header(&bytes).unwrap(), header(100, Some(94)));
}

#[test]
fn every_truncation_is_an_error() {
    let (bytes, a, b, qs) = sample_frame();
    for k in 0..bytes.len() {
        let (at, _) = wire_error(decode_sample(&bytes[..k], &a, &b, &qs[0]));
        assert!(at <= k, "cut at {k}, error at {at}");
    }
    let mut longer = bytes.clone();
    longer.push(0);
    let (at, reason) = wire_error(decode_sample(&longer, &a, &b, &qs[0]));
    assert_eq!(at, bytes.len());
    assert!(reason.contains("after the frame's end"), "{reason}");
}

#[test]
fn garbled_bytes_never_panic() {
    let (bytes, a, b, qs) = sample_frame();
    // Every single-bit flip: Ok or Err, never a panic. Most are caught.
    let mut caught = 0;
    let mut total = 0;
    for k in 0..bytes.len() {
        for bit in 0..8 {
            let mut g = bytes.clone();
            g[k] ^= 1 << bit;
            total += 1;
            if decode_sample(&g, &a, &b, &qs[0]).is_err() {
                caught += 1;
            }
        }
    }
    assert!(caught * 3 > total, "{caught} of {total} flips caught");
    // Random bytes after a valid header prefix, and random bytes alone.
    let mut rng = Rng(8);
    for n in 0..3000 {
        let len = (rng.next() % 400) as usize;
        let mut g: Vec<u8> = if n % 2 == 0 {
            bytes[..32].to_vec()
        } else {
            Vec::new()
        };
        g.extend((0..len).map(|_| rng.next() as u8));
        let _ = decode_sample(&g, &a, &b, &qs[0]);
        // And random bytes spliced into the real frame.
        let mut h = bytes.clone();
        let at = (rng.next() as usize) % h.len();
        for x in h.iter_mut().skip(at).take(1 + (rng.next() % 8) as usize) {
            *x = rng.next() as u8;
        }
        let _ = decode_sample(&h, &a, &b, &qs[0]);
    }
}

#[test]
fn hostile_headers_and_counts_are_refused_with_context() {
    let (bytes, a, b, qs) = sample_frame();
    let run = |g: &[u8]| wire_error(decode_sample(g, &a, &b, &qs[0]));
    let with = |k: usize, v: &[u8]| {
        let mut g = bytes.clone();
        g[k..k + v.len()].copy_from_slice(v);
        g
    };
    let (at, r) = run(&with(0, &[2]));
    assert!(at == 0 && r.contains("version 2"), "{r}");
    let (at, r) = run(&with(1, &[0x81]));
    assert!(at == 1 && r.contains("flags"), "{r}");
    // Baseline tick not before the tick.
    let (at, r) = run(&with(22, &100u64.to_le_bytes()));
    assert!(at == 22 && r.contains("not before"), "{r}");
    // Huge counts fail before anything is allocated for them.
    let (at, r) = run(&with(30, &u16::MAX.to_le_bytes()));
    assert!(at == 30 && r.contains("at most 1024"), "{r}");
    let (at, r) = run(&with(30, &1000u16.to_le_bytes()));
    assert!(at == 30 && r.contains("cannot fit"), "{r}");
    let n = bytes.len();
    // The removed count is the u16 before the two removed ids (1 + 3 bytes).
    let (at, r) = run(&with(n - 6, &u16::MAX.to_le_bytes()));
    assert!(at == n - 6 && r.contains("removed"), "{r}");
    // An entry length beyond the frame.
    let (at, r) = run(&with(32, &[0xff, 0x7f]));
    assert!(at == 32 && r.contains("entry 0"), "{r}");
}

#[test]
fn unknown_models_and_missing_baselines_are_refused() {
    let (bytes, a, b, qs) = sample_frame();
    // Model 1 unknown.
    let (_, r) = wire_error(decode(&bytes, &|m| (m == 0).then_some(&a), &|_, _| {
        Some(&qs[0])
    }));
    assert!(
        r.contains("entry 1 (character 2, model 1): unknown model"),
        "{r}"
    );
    // No baseline for character 1 at tick 94.
    let (_, r) = wire_error(decode(
        &bytes,
        &|m| [Some(&a), Some(&b)].get(m as usize).copied().flatten(),
        &no_baseline,
    ));
    assert!(
        r.contains("character 1") && r.contains("no baseline state at tick 94"),
        "{r}"
    );
    // A baseline of another model's shape.
    let wrong = Quantized::rest(&b);
    let (_, r) = wire_error(decode(
        &bytes,
        &|m| [Some(&a), Some(&b)].get(m as usize).copied().flatten(),
        &|_, _| Some(&wrong),
    ));
    assert!(r.contains("another model's shape"), "{r}");
    // A delta entry in a frame whose header has no baseline: clear the
    // flag and drop the 8 baseline bytes.
    let mut g = bytes.clone();
    g[1] = 0;
    g.drain(22..30);
    let (_, r) = wire_error(decode_sample(&g, &a, &b, &qs[0]));
    assert!(r.contains("without a baseline tick"), "{r}");
}

#[test]
fn duplicate_ids_are_refused() {
    let layout = layout();
    let q = Quantized::rest(&layout);
    let mut w = FrameWriter::new();
    w.begin(&header(1, None));
    w.character(4, 0, &q, &layout, None).unwrap();
    w.character(4, 0, &q, &layout, None).unwrap();
    let (_, r) = wire_error(decode(w.finish(), &|_| Some(&layout), &no_baseline));
    assert!(r.contains("character 4 is listed twice"), "{r}");
    w.begin(&header(1, None));
    w.character(4, 0, &q, &layout, None).unwrap();
    w.removed(4).unwrap();
    assert!(decode(w.finish(), &|_| Some(&layout), &no_baseline).is_err());
}

#[test]
fn decode_into_reuses_its_states() {
    let (bytes, a, b, qs) = sample_frame();
    let mut out = DecodedFrame::default();
    let layouts = |m: u32| [Some(&a), Some(&b)].get(m as usize).copied().flatten();
    let base = |t: u64, id: u32| (t == 94 && id == 1).then_some(&qs[0]);
    decode_into(&bytes, &layouts, &base, &mut out).unwrap();
    let first = out.clone();
    let ptr = out.characters[0].q.rotations.as_ptr();
    decode_into(&bytes, &layouts, &base, &mut out).unwrap();
    assert_eq!(out, first);
    // The first entry's state came back out of the spare pool (last in,
    // first out: the third entry's buffers go to the first entry).
    let ptrs: Vec<_> = out
        .characters
        .iter()
        .map(|c| c.q.rotations.as_ptr())
        .collect();
    assert!(ptrs.contains(&ptr));
}

/// The worked example of docs/PROTOCOL.md, byte for byte: a delta frame
/// in which character 1000 (model 0, two legs) did not change, and
/// character 5 left.
#[test]
fn the_protocol_document_example() {
    let layout = layout();
    let mut rng = Rng(9);
    let q = Quantized::from_frame(&random_frame(&layout, &mut rng), &layout);
    let mut w = FrameWriter::new();
    w.begin(&Header {
        world: 1,
        tick: 100,
        server_time_us: 1_666_700,
        baseline: Some(99),
    });
    w.character(1000, 0, &q, &layout, Some(&q)).unwrap();
    w.removed(5).unwrap();
    let expected: &[u8] = &[
        0x01, 0x01, // version 1, flags: baseline
        0x01, 0x00, 0x00, 0x00, // world 1
        0x64, 0, 0, 0, 0, 0, 0, 0, // tick 100
        0x8c, 0x6e, 0x19, 0, 0, 0, 0, 0, // server time 1 666 700 µs
        0x63, 0, 0, 0, 0, 0, 0, 0, // baseline tick 99
        0x01, 0x00, // one character
        0x05, 0xe8, 0x07, 0x00, 0x80, 0x22, // length 5, id 1000, model 0, body
        0x01, 0x00, // one removed id
        0x05, // id 5
    ];
    assert_eq!(w.finish(), expected);
}
