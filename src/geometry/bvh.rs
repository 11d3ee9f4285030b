//! A bounding-volume hierarchy of boxed items (triangles, edges) for nearest-point queries:
//! branch and bound, nearer child first, so a query costs about `log N` boxes wherever the point
//! is (a uniform grid searched ring by ring costs the cube of the distance in cells).

use glam::DVec3;

/// A binary tree of boxes over items, leaves of a few items.
#[derive(Clone, PartialEq)]
pub(super) struct Bvh {
    nodes: Vec<Node>,
    /// Item indices, each leaf a range of them.
    items: Vec<u32>,
}

#[derive(Copy, Clone, PartialEq)]
struct Node {
    min: DVec3,
    max: DVec3,
    /// A leaf: `items[first..first + count]`; an inner node (`count == 0`): children at
    /// `first` and `first + 1`.
    first: u32,
    count: u32,
}

const LEAF: usize = 4;

impl Bvh {
    /// A tree over items by their boxes, split at the median of the longest axis.
    pub(super) fn new(boxes: &[(DVec3, DVec3)]) -> Bvh {
        let mut items: Vec<u32> = (0..boxes.len() as u32).collect();
        let mut nodes = vec![Node { min: DVec3::ZERO, max: DVec3::ZERO, first: 0, count: 0 }];
        // (node, range of items) still to build.
        let mut todo = vec![(0usize, 0usize, items.len())];
        while let Some((n, lo, hi)) = todo.pop() {
            let (mut min, mut max) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for &i in &items[lo..hi] {
                min = min.min(boxes[i as usize].0);
                max = max.max(boxes[i as usize].1);
            }
            nodes[n].min = min;
            nodes[n].max = max;
            if hi - lo <= LEAF {
                nodes[n].first = lo as u32;
                nodes[n].count = (hi - lo) as u32;
                continue;
            }
            let ext = max - min;
            let axis = if ext.x >= ext.y && ext.x >= ext.z {
                0
            } else if ext.y >= ext.z {
                1
            } else {
                2
            };
            let mid = (lo + hi) / 2;
            let centre = |i: &u32| boxes[*i as usize].0[axis] + boxes[*i as usize].1[axis];
            items[lo..hi].select_nth_unstable_by(mid - lo, |a, b| centre(a).total_cmp(&centre(b)));
            let first = nodes.len();
            nodes.push(Node { min, max, first: 0, count: 0 });
            nodes.push(Node { min, max, first: 0, count: 0 });
            nodes[n].first = first as u32;
            nodes[n].count = 0;
            todo.push((first, lo, mid));
            todo.push((first + 1, mid, hi));
        }
        Bvh { nodes, items }
    }

    /// The item nearest to `p` by `dist2` (a squared distance no less than that to the item's
    /// box) and that distance; `None` without items.
    pub(super) fn nearest(&self, p: DVec3, dist2: impl Fn(u32) -> f64) -> Option<(f64, u32)> {
        if self.items.is_empty() {
            return None;
        }
        let to_box = |n: &Node| (n.min - p).max(p - n.max).max(DVec3::ZERO).length_squared();
        let mut best: Option<(f64, u32)> = None;
        let mut stack = vec![0usize];
        while let Some(k) = stack.pop() {
            let n = &self.nodes[k];
            if best.is_some_and(|(b, _)| to_box(n) >= b) {
                continue;
            }
            if n.count > 0 {
                for &i in &self.items[n.first as usize..(n.first + n.count) as usize] {
                    let d = dist2(i);
                    if best.is_none_or(|(b, _)| d < b) {
                        best = Some((d, i));
                    }
                }
                continue;
            }
            let (a, b) = (n.first as usize, n.first as usize + 1);
            // The nearer child last, so it is searched first.
            if to_box(&self.nodes[a]) < to_box(&self.nodes[b]) {
                stack.extend([b, a]);
            } else {
                stack.extend([a, b]);
            }
        }
        best
    }
}
