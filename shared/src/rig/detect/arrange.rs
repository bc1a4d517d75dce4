//! Step 8 of detection: ordering and naming the legs. A leg's side comes
//! from its bones' own side words when every leg has one and they split
//! evenly (see [`side_words`]); else from geometry, in the character's
//! facing frame. Rows (front to back) come from the hips' row words when
//! every hip has one, else from geometry.
//!
//! The facing frame: forward is the mean horizontal heel → toe-tip
//! direction of the feet at rest when the feet agree on it (+Z, glTF's
//! forward, otherwise); the character's left is up × forward (+X when it
//! faces +Z). Exporters do not all turn a character to face +Z, and feet
//! point where their character faces.

use super::{Placed, CENTRE_BAND};
use crate::rig::side_words::{self, RowWord, SideWord};
use crate::{Leg, Skeleton};
use glam::{Affine3A, Vec3};

/// The feet agree on forward when their mean heel → toe-tip direction is
/// at least this long against the mean of their lengths (1: all parallel;
/// two feet splayed 60° each way still agree).
pub const FACING_AGREEMENT: f32 = 0.5;

/// The character's horizontal facing frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) struct Facing {
    pub forward: Vec3,
    pub left: Vec3,
}

/// The facing frame from the legs' markers at rest (see the module docs).
pub(super) fn facing(legs: &[Leg], rest: &[Affine3A]) -> Facing {
    let (mut sum, mut lengths) = (Vec3::ZERO, 0.0f32);
    for leg in legs {
        let (Some(ankle), Some(toe)) = (rest.get(leg.ankle as usize), rest.get(leg.toe as usize))
        else {
            continue;
        };
        let along =
            toe.transform_point3(leg.toe_tip_offset) - ankle.transform_point3(leg.heel_offset);
        let h = along.with_y(0.0);
        if h.is_finite() {
            sum += h;
            lengths += h.length();
        }
    }
    let forward = if lengths > 0.0 && sum.length() >= FACING_AGREEMENT * lengths {
        sum.normalize_or(Vec3::Z)
    } else {
        Vec3::Z
    };
    Facing {
        forward,
        left: Vec3::Y.cross(forward),
    }
}

/// Which side of the character a foot is on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Side {
    Left,
    Right,
    Middle,
}

/// Where a leg is in the facing frame, and its place front to back: row
/// rank first (from the hips' row words, 0 without), then how far ahead.
#[derive(Clone, Copy, Debug)]
struct Spot {
    across: f32,
    ahead: f32,
    rank: u8,
}

impl Spot {
    /// Front first.
    fn before(&self, other: &Spot) -> std::cmp::Ordering {
        self.rank
            .cmp(&other.rank)
            .then(other.ahead.total_cmp(&self.ahead))
    }
}

/// A left/right pair (either may be missing), front to back.
struct Group {
    left: Option<usize>,
    right: Option<usize>,
    spot: Spot,
}

/// A leg's side by its bones' words: the hip, the chain, the ankle; the
/// side most of them name (`None` without words or on a tie).
fn worded_side(sk: &Skeleton, leg: &Leg) -> Option<SideWord> {
    let (mut left, mut right) = (0usize, 0usize);
    let joints = leg.chain.iter().chain(std::iter::once(&leg.ankle));
    for &j in joints {
        match sk
            .joints()
            .get(j as usize)
            .and_then(|x| side_words::side(&x.name))
        {
            Some(SideWord::Left) => left += 1,
            Some(SideWord::Right) => right += 1,
            None => {}
        }
    }
    match left.cmp(&right) {
        std::cmp::Ordering::Greater => Some(SideWord::Left),
        std::cmp::Ordering::Less => Some(SideWord::Right),
        std::cmp::Ordering::Equal => None,
    }
}

/// Sides from the words when every leg has one and they split evenly.
fn sides_from_words(sk: &Skeleton, placed: &[Placed]) -> Option<Vec<Side>> {
    let words: Option<Vec<SideWord>> = placed.iter().map(|p| worded_side(sk, &p.leg)).collect();
    let words = words?;
    let lefts = words.iter().filter(|&&w| w == SideWord::Left).count();
    (2 * lefts == words.len()).then(|| {
        words
            .iter()
            .map(|w| match w {
                SideWord::Left => Side::Left,
                SideWord::Right => Side::Right,
            })
            .collect()
    })
}

/// Row ranks from the hips' words when every hip has one and there are at
/// least two rows; else all 0 (geometry orders them).
fn ranks_from_words(sk: &Skeleton, placed: &[Placed]) -> Vec<u8> {
    let rows: Option<Vec<RowWord>> = placed
        .iter()
        .map(|p| side_words::row(&sk.joints().get(p.leg.hip as usize)?.name))
        .collect();
    match rows {
        Some(r) if r.iter().any(|&x| x != r[0]) => r.iter().map(|&x| x as u8 + 1).collect(),
        _ => vec![0; placed.len()],
    }
}

/// Orders legs front to back, left before right, and names them `left` /
/// `right`, `front_*` / `hind_*`, `front_*` / `mid_*` / `hind_*` (or the
/// hips' own row words), `leg{k}_left` / `leg{k}_right`, `leg{k}` unpaired.
pub(super) fn arrange(placed: Vec<Placed>, height: f32, facing: Facing, sk: &Skeleton) -> Vec<Leg> {
    let n = placed.len();
    if n == 0 {
        return Vec::new();
    }
    let ranks = ranks_from_words(sk, &placed);
    let spots: Vec<Spot> = placed
        .iter()
        .zip(&ranks)
        .map(|(p, &rank)| Spot {
            across: p.position.dot(facing.left),
            ahead: p.position.dot(facing.forward),
            rank,
        })
        .collect();
    let centre = spots.iter().map(|s| s.across).sum::<f32>() / n as f32;
    let sides = sides_from_words(sk, &placed).unwrap_or_else(|| {
        spots
            .iter()
            .map(|s| {
                let d = s.across - centre;
                if d > CENTRE_BAND * height {
                    Side::Left
                } else if d < -CENTRE_BAND * height {
                    Side::Right
                } else {
                    Side::Middle
                }
            })
            .collect()
    });
    let pick = |s: Side| {
        let mut v: Vec<usize> = (0..n).filter(|&i| sides[i] == s).collect();
        v.sort_by(|&a, &b| spots[a].before(&spots[b]).then(a.cmp(&b)));
        v
    };
    let (left, right, middle) = (pick(Side::Left), pick(Side::Right), pick(Side::Middle));
    let mut groups = pair_up(&spots, &left, &right, centre);
    groups.extend(middle.iter().map(|&i| Group {
        left: Some(i),
        right: None,
        spot: spots[i],
    }));
    groups.sort_by(|a, b| a.spot.before(&b.spot));
    name(placed, &groups, ranks.iter().any(|&r| r > 0))
}

/// Names the legs group by group (see [`arrange`]).
fn name(placed: Vec<Placed>, groups: &[Group], worded_rows: bool) -> Vec<Leg> {
    let pairs_only = groups.iter().all(|g| g.left.is_some() && g.right.is_some());
    let distinct = groups.windows(2).all(|w| w[0].spot.rank != w[1].spot.rank);
    let by_count: &[&str] = match (pairs_only, groups.len()) {
        (true, 1) => &[""],
        (true, 2) => &["front_", "hind_"],
        (true, 3) => &["front_", "mid_", "hind_"],
        _ => &[],
    };
    let row = |k: usize, g: &Group| -> String {
        if worded_rows && pairs_only && distinct {
            return ["", "front_", "mid_", "hind_"][g.spot.rank.min(3) as usize].to_string();
        }
        by_count
            .get(k)
            .map_or_else(|| format!("leg{}_", k + 1), |r| r.to_string())
    };
    let n = placed.len();
    let mut slots: Vec<Option<Leg>> = placed.into_iter().map(|p| Some(p.leg)).collect();
    let mut legs = Vec::with_capacity(n);
    for (k, g) in groups.iter().enumerate() {
        let row = row(k, g);
        let mut take = |i: Option<usize>, name: String| {
            if let Some(mut leg) = i.and_then(|i| slots[i].take()) {
                leg.name = name;
                legs.push(leg);
            }
        };
        match (g.left, g.right) {
            (Some(l), Some(r)) => {
                take(Some(l), format!("{row}left"));
                take(Some(r), format!("{row}right"));
            }
            (one, other) => take(one.or(other), format!("leg{}", k + 1)),
        }
    }
    legs
}

/// Left and right legs paired front to back: by rank when the counts
/// match, else nearest mirror images first; leftovers stay single.
fn pair_up(spots: &[Spot], left: &[usize], right: &[usize], centre: f32) -> Vec<Group> {
    let group = |l: Option<usize>, r: Option<usize>| {
        let members: Vec<&Spot> = [l, r].iter().flatten().map(|&i| &spots[i]).collect();
        let k = members.len().max(1) as f32;
        Group {
            left: l,
            right: r,
            spot: Spot {
                across: members.iter().map(|s| s.across).sum::<f32>() / k,
                ahead: members.iter().map(|s| s.ahead).sum::<f32>() / k,
                rank: members.iter().map(|s| s.rank).min().unwrap_or(0),
            },
        }
    };
    if left.len() == right.len() {
        return left
            .iter()
            .zip(right)
            .map(|(&l, &r)| group(Some(l), Some(r)))
            .collect();
    }
    let mut options: Vec<(f32, usize, usize)> = Vec::new();
    for &l in left {
        for &r in right {
            let (a, b) = (spots[l], spots[r]);
            let mirror =
                ((a.across - centre) + (b.across - centre)).abs() + (a.ahead - b.ahead).abs();
            options.push((mirror, l, r));
        }
    }
    options.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    let mut used = vec![false; spots.len()];
    let mut groups = Vec::new();
    for (_, l, r) in options {
        if !used[l] && !used[r] {
            used[l] = true;
            used[r] = true;
            groups.push(group(Some(l), Some(r)));
        }
    }
    for &i in left.iter().chain(right) {
        if !used[i] {
            groups.push(group(Some(i), None));
        }
    }
    groups
}
