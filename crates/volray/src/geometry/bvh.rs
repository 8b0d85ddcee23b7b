//! A bounding volume hierarchy over boxed primitives, built by the surface area heuristic over
//! binned centroids (Wald 2007; the build of pbrt-v4's `BVHAggregate`), flattened depth first
//! so that a node's first child follows it and only the second child's index is stored.
//!
//! The hierarchy knows primitives only by index and bounds: what a primitive is and how a ray
//! meets it is the caller's closure, so one hierarchy holds the triangles of every mesh, the
//! spheres and the boxes of a scene.

use crate::math::{Aabb, Interval, Ray, Vec3};

/// Bins of centroids per axis that the surface area heuristic tries splits between.
const BINS: usize = 16;
/// The most primitives a leaf holds, unless the hierarchy reaches [`MAX_DEPTH`].
const MAX_LEAF: usize = 4;
/// The deepest a node may sit: traversal keeps a fixed stack of this many entries. Clustered
/// input that would go deeper ends in larger leaves instead.
const MAX_DEPTH: usize = 48;
/// The cost of visiting a node relative to testing one primitive, in the heuristic.
const TRAVERSAL_COST: f32 = 0.5;

/// One node: its bounds and either a leaf's primitives (`count > 0`: `count` entries of the
/// hierarchy's order from `offset`) or an interior node's second child (`offset`; the first
/// child is the next node) and its split axis.
#[derive(Clone, Copy, Debug)]
struct Node {
    bounds: Aabb,
    offset: u32,
    count: u32,
    axis: u8,
}

/// The hierarchy: nodes depth first from the root, and the primitive indices in leaf order.
///
/// ```
/// use volray::geometry::Bvh;
/// use volray::math::{Aabb, Interval, Ray, Vec3};
///
/// // Unit cubes along x; a ray down the x axis meets cube 0 first.
/// let cubes: Vec<Aabb> = (0..100)
///     .map(|i| Aabb::new(Vec3::new(2.0 * i as f32, 0.0, 0.0), Vec3::new(2.0 * i as f32 + 1.0, 1.0, 1.0)))
///     .collect();
/// let bvh = Bvh::build(&cubes);
/// let ray = Ray::new(Vec3::new(-5.0, 0.5, 0.5), Vec3::X);
/// let hit = bvh.closest(&ray, Interval::POSITIVE, |i, range| {
///     let t = cubes[i as usize].clip(&ray, range);
///     (!t.is_empty()).then_some(t.min)
/// });
/// assert_eq!(hit, Some((0, 5.0)));
/// ```
#[derive(Clone, Debug, Default)]
pub struct Bvh {
    nodes: Vec<Node>,
    order: Vec<u32>,
}

/// A primitive while building: its index, bounds and centroid.
#[derive(Clone, Copy)]
struct Item {
    index: u32,
    bounds: Aabb,
    centroid: Vec3,
}

/// The bounds of nothing: the union with any box is that box.
const EMPTY: Aabb = Aabb {
    min: Vec3::INFINITY,
    max: Vec3::NEG_INFINITY,
};

fn union(a: Aabb, b: Aabb) -> Aabb {
    Aabb {
        min: a.min.min(b.min),
        max: a.max.max(b.max),
    }
}

/// Half the surface area (the heuristic only compares areas); 0 for the empty box.
fn half_area(b: &Aabb) -> f32 {
    let e = (b.max - b.min).max(Vec3::ZERO);
    e.x * e.y + e.y * e.z + e.z * e.x
}

impl Bvh {
    /// The hierarchy over primitives with `bounds` (index `i` is primitive `i`). Primitives
    /// whose bounds are not finite (empty or NaN) are left out: no ray can be tested against
    /// them. The build keeps an explicit stack, so its depth does not grow the call stack.
    #[must_use]
    pub fn build(bounds: &[Aabb]) -> Self {
        let mut items: Vec<Item> = bounds
            .iter()
            .enumerate()
            .filter(|(_, b)| b.min.is_finite() && b.max.is_finite() && b.min.cmple(b.max).all())
            .map(|(i, b)| Item {
                index: i as u32,
                bounds: *b,
                centroid: 0.5 * (b.min + b.max),
            })
            .collect();
        let mut nodes = Vec::with_capacity(2 * items.len());
        // Work: the item range, the interior node whose second child this is, the depth.
        let mut work: Vec<(usize, usize, Option<usize>, usize)> = Vec::new();
        if !items.is_empty() {
            work.push((0, items.len(), None, 0));
        }
        while let Some((start, end, parent, depth)) = work.pop() {
            let index = nodes.len();
            if let Some(p) = parent {
                let p: &mut Node = &mut nodes[p];
                p.offset = index as u32;
            }
            let slice = &mut items[start..end];
            let bounds = slice.iter().fold(EMPTY, |b, it| union(b, it.bounds));
            let split = if slice.len() <= 1 || depth + 1 >= MAX_DEPTH {
                None
            } else {
                best_split(slice, &bounds)
            };
            let Some((axis, mid)) = split else {
                nodes.push(Node {
                    bounds,
                    offset: start as u32,
                    count: slice.len() as u32,
                    axis: 0,
                });
                continue;
            };
            nodes.push(Node {
                bounds,
                offset: 0,
                count: 0,
                axis: axis as u8,
            });
            // The second child is built after the whole first subtree (a stack), which
            // therefore follows this node.
            work.push((start + mid, end, Some(index), depth + 1));
            work.push((start, start + mid, None, depth + 1));
        }
        Bvh {
            nodes,
            order: items.iter().map(|it| it.index).collect(),
        }
    }

    /// True when the hierarchy holds no primitive.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The bounds of every primitive held, if any.
    #[must_use]
    pub fn bounds(&self) -> Option<Aabb> {
        self.nodes.first().map(|n| n.bounds)
    }

    /// The nearest primitive along `ray` within `range`: `hit(index, range)` tests primitive
    /// `index` and returns its hit distance if the ray meets it strictly inside `range` (the
    /// range shrinks to the nearest hit so far). Returns the primitive and its distance.
    /// Children are visited nearest first (by the split axis and the ray's sign), so most
    /// primitives behind a hit are never tested.
    pub fn closest(
        &self,
        ray: &Ray,
        range: Interval,
        mut hit: impl FnMut(u32, Interval) -> Option<f32>,
    ) -> Option<(u32, f32)> {
        let mut best = None;
        let mut range = range;
        self.traverse(ray, &mut range, |index, range| {
            if let Some(t) = hit(index, *range) {
                range.max = t;
                best = Some((index, t));
            }
            false
        });
        best
    }

    /// True when `hit(index, range)` is true for any primitive along `ray` within `range`
    /// (shadow rays: any hit ends the search).
    pub fn any(
        &self,
        ray: &Ray,
        range: Interval,
        mut hit: impl FnMut(u32, Interval) -> bool,
    ) -> bool {
        let mut range = range;
        self.traverse(ray, &mut range, |index, range| hit(index, *range))
    }

    /// Visits the primitives of every leaf whose box the ray enters within `range`, nearest
    /// child first; `visit` may shrink `range` and returns true to stop. Returns true when it
    /// stopped.
    fn traverse(
        &self,
        ray: &Ray,
        range: &mut Interval,
        mut visit: impl FnMut(u32, &mut Interval) -> bool,
    ) -> bool {
        if self.nodes.is_empty() {
            return false;
        }
        let inv = Vec3::ONE / ray.dir;
        let negative = [inv.x < 0.0, inv.y < 0.0, inv.z < 0.0];
        let mut stack = [0u32; MAX_DEPTH + 1];
        let mut top = 0;
        let mut node = 0usize;
        loop {
            let n = &self.nodes[node];
            if enters(&n.bounds, ray.origin, inv, *range) {
                if n.count > 0 {
                    let first = n.offset as usize;
                    for &index in &self.order[first..first + n.count as usize] {
                        if visit(index, range) {
                            return true;
                        }
                    }
                } else {
                    // Nearest child first: the first child lies on the low side of the axis.
                    let (near, far) = if negative[n.axis as usize] {
                        (n.offset as usize, node + 1)
                    } else {
                        (node + 1, n.offset as usize)
                    };
                    stack[top] = far as u32;
                    top += 1;
                    node = near;
                    continue;
                }
            }
            if top == 0 {
                return false;
            }
            top -= 1;
            node = stack[top] as usize;
        }
    }
}

/// True when the ray (origin `o`, reciprocal direction `inv`) is inside `b` for some `t` in
/// `range`. A direction component of zero makes `inv` infinite; an origin on that slab's face
/// then gives `0 * inf = NaN`, which `f32::max`/`min` ignore, so such a slab never excludes
/// the box (a wasted visit, never a missed hit).
#[inline]
fn enters(b: &Aabb, o: Vec3, inv: Vec3, range: Interval) -> bool {
    let t0 = (b.min - o) * inv;
    let t1 = (b.max - o) * inv;
    let near = t0.min(t1);
    let far = t0.max(t1);
    let t_min = range.min.max(near.x).max(near.y).max(near.z);
    let t_max = range.max.min(far.x).min(far.y).min(far.z);
    t_min <= t_max
}

/// The split of `items` (bounded by `bounds`) that the binned surface area heuristic finds
/// cheapest, as (axis, number of items on the low side) with the items partitioned, or `None`
/// when a leaf costs less (and holds at most [`MAX_LEAF`] items) or the centroids coincide.
fn best_split(items: &mut [Item], bounds: &Aabb) -> Option<(usize, usize)> {
    let centroids = items.iter().fold(EMPTY, |b, it| Aabb {
        min: b.min.min(it.centroid),
        max: b.max.max(it.centroid),
    });
    let extent = centroids.max - centroids.min;
    let axis = if extent.x >= extent.y && extent.x >= extent.z {
        0
    } else if extent.y >= extent.z {
        1
    } else {
        2
    };
    if extent[axis] <= 0.0 || extent[axis].is_nan() {
        // Every centroid at one point: no plane separates them.
        return (items.len() > MAX_LEAF).then(|| {
            let mid = items.len() / 2;
            (axis, mid)
        });
    }
    let lo = centroids.min[axis];
    let scale = BINS as f32 / extent[axis];
    let bin_of = |c: Vec3| (((c[axis] - lo) * scale) as usize).min(BINS - 1);
    let mut counts = [0usize; BINS];
    let mut boxes = [EMPTY; BINS];
    for it in items.iter() {
        let b = bin_of(it.centroid);
        counts[b] += 1;
        boxes[b] = union(boxes[b], it.bounds);
    }
    // Costs of splitting after bin i: sweep from the low side, then from the high side.
    let mut below = [0.0f32; BINS - 1];
    let (mut count, mut acc) = (0, EMPTY);
    for i in 0..BINS - 1 {
        count += counts[i];
        acc = union(acc, boxes[i]);
        below[i] = count as f32 * half_area(&acc);
    }
    let (mut count, mut acc) = (0, EMPTY);
    let mut best = (f32::INFINITY, 0);
    for i in (0..BINS - 1).rev() {
        count += counts[i + 1];
        acc = union(acc, boxes[i + 1]);
        let cost = below[i] + count as f32 * half_area(&acc);
        if cost < best.0 {
            best = (cost, i);
        }
    }
    let total = half_area(bounds);
    let split_cost = TRAVERSAL_COST + if total > 0.0 { best.0 / total } else { 0.0 };
    if items.len() <= MAX_LEAF && split_cost >= items.len() as f32 {
        return None;
    }
    let mut mid = 0;
    for i in 0..items.len() {
        if bin_of(items[i].centroid) <= best.1 {
            items.swap(i, mid);
            mid += 1;
        }
    }
    // The bins were chosen from nonempty ends, so both sides hold items; guard anyway.
    if mid == 0 || mid == items.len() {
        mid = items.len() / 2;
    }
    Some((axis, mid))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Boxes scattered by a fixed hash, some of them thin or clustered.
    fn boxes(n: usize) -> Vec<Aabb> {
        let f = |i: usize, k: u64| {
            let h = (i as u64)
                .wrapping_mul(0x9e37_79b9_7f4a_7c15)
                .wrapping_add(k * 0xbf58_476d);
            ((h >> 40) as f32) / (1u64 << 24) as f32
        };
        (0..n)
            .map(|i| {
                let c = Vec3::new(f(i, 1), f(i, 2), f(i, 3)) * 10.0;
                let e = Vec3::new(f(i, 4), f(i, 5), f(i, 6)) * if i % 7 == 0 { 0.0 } else { 0.3 };
                Aabb::new(c - e, c + e)
            })
            .collect()
    }

    #[test]
    fn closest_and_any_agree_with_testing_every_primitive() {
        for n in [1, 2, 5, 17, 300, 3000] {
            let prims = boxes(n);
            let bvh = Bvh::build(&prims);
            for r in 0..200 {
                let o = Vec3::new(-1.0, (r % 13) as f32 * 0.8, (r % 7) as f32 * 1.4);
                let d = Vec3::new(
                    1.0,
                    ((r * 37) % 11) as f32 / 11.0 - 0.5,
                    ((r * 17) % 5) as f32 / 5.0 - 0.4,
                );
                let ray = Ray::new(o, d);
                let test = |i: u32, range: Interval| {
                    let t = prims[i as usize].clip(&ray, range);
                    (!t.is_empty() && range.surrounds(t.min)).then_some(t.min)
                };
                let brute = (0..n as u32)
                    .filter_map(|i| test(i, Interval::POSITIVE).map(|t| (i, t)))
                    .min_by(|a, b| a.1.total_cmp(&b.1));
                let got = bvh.closest(&ray, Interval::POSITIVE, test);
                assert_eq!(got.map(|g| g.1), brute.map(|b| b.1), "n {n}, ray {r}");
                assert_eq!(
                    bvh.any(&ray, Interval::POSITIVE, |i, range| test(i, range)
                        .is_some()),
                    brute.is_some()
                );
            }
        }
    }

    #[test]
    fn coincident_and_degenerate_primitives_build_a_bounded_tree() {
        // A million-fold pile at one point ends in leaves, not a degenerate list.
        let same = vec![Aabb::new(Vec3::ZERO, Vec3::ONE); 10_000];
        let bvh = Bvh::build(&same);
        assert_eq!(bvh.order.len(), 10_000);
        let ray = Ray::new(Vec3::new(0.5, 0.5, -1.0), Vec3::Z);
        let mut tested = 0;
        assert!(bvh.any(&ray, Interval::POSITIVE, |_, _| {
            tested += 1;
            tested == 10_000
        }));
        // Non-finite bounds are left out.
        let bad = vec![
            Aabb {
                min: Vec3::NAN,
                max: Vec3::ONE,
            },
            EMPTY,
            Aabb::new(Vec3::ZERO, Vec3::ONE),
        ];
        let bvh = Bvh::build(&bad);
        assert_eq!(bvh.order, [2]);
        assert!(Bvh::build(&[]).is_empty());
    }

    #[test]
    fn every_primitive_is_in_one_leaf_and_inside_its_nodes() {
        let prims = boxes(5000);
        let bvh = Bvh::build(&prims);
        let mut seen = vec![0; prims.len()];
        for &i in &bvh.order {
            seen[i as usize] += 1;
        }
        assert!(seen.iter().all(|&s| s == 1));
        for n in bvh.nodes.iter().filter(|n| n.count > 0) {
            for &i in &bvh.order[n.offset as usize..(n.offset + n.count) as usize] {
                let b = prims[i as usize];
                assert!(n.bounds.min.cmple(b.min).all() && b.max.cmple(n.bounds.max).all());
            }
        }
        assert!(bvh.nodes.len() < 2 * prims.len());
    }
}
