//! A bounding-volume hierarchy over primitives given by their boxes.
//!
//! Median split on the longest axis of the centroids' box, leaves of at
//! most [`LEAF`] primitives, nodes in one flat array in depth-first order
//! (left child right after its parent). Median splits are not the fastest
//! trees (SAH would be), but they are deterministic (ties broken by index),
//! O(n log n) to build and their depth is bounded by log2(n): with at most
//! 2^24 primitives the depth never exceeds 24, so traversal is iterative
//! with a fixed stack of [`STACK`] entries and never allocates.

use super::Aabb;
use glam::Vec3;

/// Most primitives per leaf.
pub const LEAF: usize = 4;
/// Traversal stack size; larger than any depth a median split of at most
/// 2^24 primitives can reach.
pub const STACK: usize = 64;

#[derive(Clone, Copy, Debug, PartialEq)]
struct Node {
    bounds: Aabb,
    /// Leaf: first primitive in `order`. Inner: index of the right child
    /// (the left one is the next node).
    start_or_right: u32,
    /// Leaf: number of primitives (> 0). Inner: 0.
    count: u32,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Bvh {
    nodes: Vec<Node>,
    /// Primitive indices in leaf order.
    order: Vec<u32>,
}

impl Bvh {
    /// Builds over `boxes` (one per primitive). At most 2^24 primitives
    /// (callers check; more would break the depth bound).
    pub fn build(boxes: &[Aabb]) -> Self {
        let mut order: Vec<u32> = (0..boxes.len() as u32).collect();
        let centres: Vec<Vec3> = boxes.iter().map(Aabb::centre).collect();
        let mut nodes = Vec::with_capacity(boxes.len() / LEAF * 2 + 1);
        if !boxes.is_empty() {
            build_node(boxes, &centres, &mut order, 0, &mut nodes);
        }
        Self { nodes, order }
    }

    /// Primitive indices in leaf order: storing primitives in this order
    /// makes every leaf a contiguous run.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    pub fn bounds(&self) -> Aabb {
        self.nodes.first().map_or(Aabb::EMPTY, |n| n.bounds)
    }

    pub fn depth(&self) -> usize {
        fn d(nodes: &[Node], i: usize) -> usize {
            let n = &nodes[i];
            if n.count > 0 {
                1
            } else {
                1 + d(nodes, i + 1).max(d(nodes, n.start_or_right as usize))
            }
        }
        if self.nodes.is_empty() {
            0
        } else {
            d(&self.nodes, 0)
        }
    }

    /// Visits leaves front to back along the ray, calling `test(slot,
    /// best)` for each primitive slot (a position in [`Bvh::order`]) whose
    /// leaf the ray reaches before the current best distance; `test`
    /// returns the primitive's hit distance if it is a new best. Returns
    /// the best distance and slot.
    pub fn nearest(
        &self,
        origin: Vec3,
        inv_dir: Vec3,
        tmax: f32,
        mut test: impl FnMut(usize, f32) -> Option<f32>,
    ) -> Option<(f32, usize)> {
        let mut best: Option<(f32, usize)> = None;
        if self.nodes.is_empty() {
            return None;
        }
        // Boxes are culled against the best distance plus a relative
        // slack: a primitive at exactly the best distance (a tie, broken by
        // the caller) must still be visited despite the slab test's
        // rounding.
        let limit = |best: &Option<(f32, usize)>| best.map_or(tmax, |b| b.0 + b.0.abs() * 1e-5);
        self.nodes[0].bounds.ray_interval(origin, inv_dir, tmax)?;
        let mut stack = [0u32; STACK];
        let mut sp = 0usize;
        let mut at = 0usize;
        loop {
            let node = &self.nodes[at];
            if node.count > 0 {
                let s = node.start_or_right as usize;
                for slot in s..s + node.count as usize {
                    if let Some(t) = test(slot, limit(&best)) {
                        best = Some((t, slot));
                    }
                }
            } else {
                let (l, r) = (at + 1, node.start_or_right as usize);
                let lim = limit(&best);
                let tl = self.nodes[l].bounds.ray_interval(origin, inv_dir, lim);
                let tr = self.nodes[r].bounds.ray_interval(origin, inv_dir, lim);
                match (tl, tr) {
                    (Some(a), Some(b)) => {
                        let (near, far) = if a.0 <= b.0 { (l, r) } else { (r, l) };
                        stack[sp] = far as u32;
                        sp += 1;
                        at = near;
                        continue;
                    }
                    (Some(_), None) => {
                        at = l;
                        continue;
                    }
                    (None, Some(_)) => {
                        at = r;
                        continue;
                    }
                    (None, None) => {}
                }
            }
            // Pop the next subtree still worth visiting.
            loop {
                if sp == 0 {
                    return best;
                }
                sp -= 1;
                let n = stack[sp] as usize;
                if self.nodes[n]
                    .bounds
                    .ray_interval(origin, inv_dir, limit(&best))
                    .is_some()
                {
                    at = n;
                    break;
                }
            }
        }
    }
}

fn build_node(
    boxes: &[Aabb],
    centres: &[Vec3],
    order: &mut [u32],
    start: usize,
    nodes: &mut Vec<Node>,
) {
    let bounds = order
        .iter()
        .fold(Aabb::EMPTY, |b, &i| b.union(&boxes[i as usize]));
    let me = nodes.len();
    nodes.push(Node {
        bounds,
        start_or_right: start as u32,
        count: order.len() as u32,
    });
    if order.len() <= LEAF {
        return;
    }
    let mut cb = Aabb::EMPTY;
    for &i in order.iter() {
        cb.grow(centres[i as usize]);
    }
    let ext = cb.max - cb.min;
    let axis = if ext.x >= ext.y && ext.x >= ext.z {
        0
    } else if ext.y >= ext.z {
        1
    } else {
        2
    };
    let mid = order.len() / 2;
    order.select_nth_unstable_by(mid, |&a, &b| {
        centres[a as usize][axis]
            .total_cmp(&centres[b as usize][axis])
            .then(a.cmp(&b))
    });
    let (left, right) = order.split_at_mut(mid);
    build_node(boxes, centres, left, start, nodes);
    let r = nodes.len();
    build_node(boxes, centres, right, start + mid, nodes);
    nodes[me].start_or_right = r as u32;
    nodes[me].count = 0;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::terrain::safe_inverse;

    #[test]
    fn bvh_visits_the_nearest_box() {
        // 100 unit boxes along x; a ray along +x from x = -5.
        let boxes: Vec<Aabb> = (0..100)
            .map(|i| {
                let x = (99 - i) as f32 * 2.0; // reversed, so order matters
                Aabb::new(Vec3::new(x, 0.0, 0.0), Vec3::new(x + 1.0, 1.0, 1.0))
            })
            .collect();
        let bvh = Bvh::build(&boxes);
        assert!(bvh.depth() <= 7, "{}", bvh.depth());
        let mut tested = 0;
        let origin = Vec3::new(-5.0, 0.5, 0.5);
        let inv = safe_inverse(Vec3::X);
        let best = bvh.nearest(origin, inv, 1e9, |slot, best| {
            tested += 1;
            let b = &boxes[bvh.order()[slot] as usize];
            let t = b.ray_interval(origin, inv, best)?.0;
            (t < best).then_some(t)
        });
        let (t, slot) = best.unwrap();
        assert_eq!(t, 5.0);
        assert_eq!(bvh.order()[slot], 99);
        assert!(tested < 20, "front-to-back pruning tested {tested}");
        assert!(Bvh::build(&[])
            .nearest(origin, inv, 1.0, |_, _| None)
            .is_none());
    }
}
