//! The ECS-free core: bodies in, contacts out, through a sort-and-sweep broad phase.
use super::{CollisionLayers, narrow_phase::swept_spheres};
use glam::Vec3;
use std::cmp::Ordering;

/// One collider for one step: a sphere whose centre moves in a straight line from `start` to
/// `end` over the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Body {
    /// Orders the output: contacts are sorted by the ids of their bodies (the ECS uses
    /// `Entity::to_bits`). Ids need not be unique; equal ids fall back to the slice index.
    pub id: u64,
    /// World-space centre at the start of the step.
    pub start: Vec3,
    /// World-space centre at the end of the step (equal to `start` for a body at rest).
    pub end: Vec3,
    /// World-space radius.
    pub radius: f32,
    /// Which pairs are tested.
    pub layers: CollisionLayers,
}

impl Body {
    /// A body at rest.
    pub fn at_rest(id: u64, position: Vec3, radius: f32, layers: CollisionLayers) -> Self {
        Self::swept(id, position, position, radius, layers)
    }

    /// A body moving from `start` to `end` over the step.
    pub fn swept(id: u64, start: Vec3, end: Vec3, radius: f32, layers: CollisionLayers) -> Self {
        Self {
            id,
            start,
            end,
            radius,
            layers,
        }
    }

    /// Whether the body takes part: finite positions and a finite, non-negative radius.
    fn is_valid(&self) -> bool {
        self.start.is_finite()
            && self.end.is_finite()
            && self.radius.is_finite()
            && self.radius >= 0.0
    }
}

/// Two bodies touched during the step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Contact {
    /// Index in the input slice of the body with the lower `(id, index)`.
    pub a: usize,
    /// Index of the other body.
    pub b: usize,
    /// World-space point between the two surfaces at first contact.
    pub point: Vec3,
    /// Unit vector from `a`'s centre towards `b`'s at first contact.
    pub normal: Vec3,
    /// First contact as a fraction of the step, `0.0..=1.0`.
    pub time_of_impact: f32,
}

/// More distinct [`CollisionLayers`] values than this and the sweep stops grouping bodies by
/// layers (it then runs once over everyone and checks the masks pair by pair).
const MAX_LAYER_GROUPS: usize = 16;

/// The sorted bodies, structure-of-arrays: the sweep reads `lo` in order and the rest only for
/// candidates.
#[derive(Debug, Default)]
struct Sorted {
    /// Start of each body's bounds on the sweep axis, ascending within each group.
    lo: Vec<f32>,
    /// End of the bounds on the sweep axis.
    hi: Vec<f32>,
    /// `[min a, min b, max a, max b]` on the two other axes.
    rest: Vec<[f32; 4]>,
    /// Index of the body in the input slice.
    index: Vec<u32>,
}

impl Sorted {
    fn clear(&mut self) {
        self.lo.clear();
        self.hi.clear();
        self.rest.clear();
        self.index.clear();
    }
}

/// The broad and narrow phase with buffers kept between steps, so a step allocates nothing
/// once the buffers have grown.
///
/// [`find_pairs`] is the one-shot form.
#[derive(Debug, Default)]
pub struct PairFinder {
    /// Distinct layer values, ascending; empty when there are too many to group by.
    groups: Vec<CollisionLayers>,
    /// Per group: `(sortable bits of lo) << 32 | index`, sorted.
    keys: Vec<Vec<u64>>,
    /// Per group: its range in `sorted`.
    ranges: Vec<(usize, usize)>,
    sorted: Sorted,
}

/// A body's swept bounds, padded by a margin far above f32 rounding, so that no pair the
/// narrow phase accepts can be dropped by the broad phase over a rounding difference.
#[inline]
fn bounds(body: &Body) -> (Vec3, Vec3) {
    let lo = body.start.min(body.end);
    let hi = body.start.max(body.end);
    let margin = body.radius * (1.0 + 1e-5) + hi.abs().max(lo.abs()).max_element() * 1e-6;
    (lo - Vec3::splat(margin), hi + Vec3::splat(margin))
}

/// Maps an f32 to a u32 with the same order (for finite values).
#[inline]
fn sortable_bits(x: f32) -> u32 {
    let bits = x.to_bits();
    if bits >> 31 == 1 {
        !bits
    } else {
        bits | 0x8000_0000
    }
}

impl PairFinder {
    /// Empty buffers.
    pub fn new() -> Self {
        Self::default()
    }

    /// Replaces `contacts` with every touching pair of `bodies` whose layers accept each
    /// other, sorted by `(id, index)` of `a`, then of `b`. Bodies with a non-finite position or
    /// a negative or non-finite radius are skipped.
    ///
    /// The result is exactly [`find_pairs_brute_force`]'s, in the same order.
    pub fn find_pairs_into(&mut self, bodies: &[Body], contacts: &mut Vec<Contact>) {
        contacts.clear();
        self.sort_bodies(bodies);
        let grouped = !self.groups.is_empty();
        for (g, &(g_start, g_end)) in self.ranges.iter().enumerate() {
            for (h, &(h_start, h_end)) in self.ranges.iter().enumerate().skip(g) {
                if grouped && !self.groups[g].interacts_with(self.groups[h]) {
                    continue;
                }
                // Within groups that accept each other every pair does: no mask to check.
                let sweep = Sweep {
                    sorted: &self.sorted,
                    bodies,
                    check_layers: !grouped,
                };
                if g == h {
                    sweep.one(g_start, g_end, contacts);
                } else {
                    sweep.two((g_start, g_end), (h_start, h_end), contacts);
                }
            }
        }
        sort_contacts(bodies, contacts);
    }

    /// Picks the sweep axis, groups the valid bodies by layers and sorts each group by (start
    /// on the axis, index) into `sorted`.
    fn sort_bodies(&mut self, bodies: &[Body]) {
        self.groups.clear();
        self.ranges.clear();
        self.sorted.clear();
        // The axis along which the bodies' centres spread most: fewest overlaps on it.
        let mut sum = [0f64; 3];
        let mut sum_sq = [0f64; 3];
        let mut count = 0usize;
        for body in bodies.iter().filter(|b| b.is_valid()) {
            let c = (body.start + body.end) * 0.5;
            for (axis, value) in c.to_array().into_iter().enumerate() {
                sum[axis] += f64::from(value);
                sum_sq[axis] += f64::from(value) * f64::from(value);
            }
            count += 1;
            if self.groups.len() <= MAX_LAYER_GROUPS && !self.groups.contains(&body.layers) {
                self.groups.push(body.layers);
            }
        }
        if count == 0 {
            return;
        }
        let n = count as f64;
        let variance = |axis: usize| sum_sq[axis] / n - (sum[axis] / n).powi(2);
        let axis = (0..3)
            .max_by(|&i, &j| variance(i).total_cmp(&variance(j)).then(j.cmp(&i)))
            .unwrap_or(0);
        let (o1, o2) = ((axis + 1) % 3, (axis + 2) % 3);

        self.groups.sort_unstable();
        if self.groups.len() > MAX_LAYER_GROUPS {
            self.groups.clear();
        }
        let group_count = self.groups.len().max(1);
        if self.keys.len() < group_count {
            self.keys.resize_with(group_count, Vec::new);
        }
        for keys in &mut self.keys {
            keys.clear();
        }
        for (index, body) in bodies.iter().enumerate() {
            if !body.is_valid() {
                continue;
            }
            let group = if self.groups.is_empty() {
                0
            } else {
                self.groups.binary_search(&body.layers).unwrap_or(0)
            };
            let lo = bounds(body).0.to_array()[axis];
            self.keys[group].push(u64::from(sortable_bits(lo)) << 32 | index as u64);
        }
        for keys in &mut self.keys[..group_count] {
            keys.sort_unstable();
            let start = self.sorted.lo.len();
            for &key in keys.iter() {
                let index = key as u32;
                let (lo, hi) = bounds(&bodies[index as usize]);
                let (lo, hi) = (lo.to_array(), hi.to_array());
                self.sorted.lo.push(lo[axis]);
                self.sorted.hi.push(hi[axis]);
                self.sorted.rest.push([lo[o1], lo[o2], hi[o1], hi[o2]]);
                self.sorted.index.push(index);
            }
            self.ranges.push((start, self.sorted.lo.len()));
        }
    }
}

/// One sweep over sorted groups.
struct Sweep<'a> {
    sorted: &'a Sorted,
    bodies: &'a [Body],
    check_layers: bool,
}

impl Sweep<'_> {
    /// All pairs within the sorted range `start..end`.
    fn one(&self, start: usize, end: usize, contacts: &mut Vec<Contact>) {
        let lo = &self.sorted.lo[..end];
        for i in start..end {
            let hi = self.sorted.hi[i];
            for (j, &other_lo) in lo.iter().enumerate().skip(i + 1) {
                if other_lo > hi {
                    break;
                }
                self.candidate(i, j, contacts);
            }
        }
    }

    /// All pairs with one body in each of two sorted ranges: a merge of the two, each body
    /// scanning the bodies of the other range that start within its interval.
    fn two(&self, first: (usize, usize), second: (usize, usize), contacts: &mut Vec<Contact>) {
        let lo = &self.sorted.lo;
        let hi = &self.sorted.hi;
        let (mut i, mut j) = (first.0, second.0);
        while i < first.1 && j < second.1 {
            let (e, from, to) = if lo[i] <= lo[j] {
                i += 1;
                (i - 1, j, second.1)
            } else {
                j += 1;
                (j - 1, i, first.1)
            };
            let e_hi = hi[e];
            for (k, &other_lo) in lo[..to].iter().enumerate().skip(from) {
                if other_lo > e_hi {
                    break;
                }
                self.candidate(e, k, contacts);
            }
        }
    }

    #[inline]
    fn candidate(&self, i: usize, j: usize, contacts: &mut Vec<Contact>) {
        let (p, q) = (&self.sorted.rest[i], &self.sorted.rest[j]);
        let overlap = p[0] <= q[2] && q[0] <= p[2] && p[1] <= q[3] && q[1] <= p[3];
        if !overlap {
            return;
        }
        let (a, b) = (self.sorted.index[i] as usize, self.sorted.index[j] as usize);
        if !self.check_layers || self.bodies[a].layers.interacts_with(self.bodies[b].layers) {
            test_pair(self.bodies, a, b, contacts);
        }
    }
}

/// Every touching pair of `bodies` (see [`PairFinder::find_pairs_into`]), with fresh buffers.
pub fn find_pairs(bodies: &[Body]) -> Vec<Contact> {
    let mut contacts = Vec::new();
    PairFinder::new().find_pairs_into(bodies, &mut contacts);
    contacts
}

/// The reference: the narrow phase on every pair whose layers accept each other, O(n²).
/// Same contacts, same order as [`find_pairs`]; for tests and benchmarks.
pub fn find_pairs_brute_force(bodies: &[Body]) -> Vec<Contact> {
    let mut contacts = Vec::new();
    for i in 0..bodies.len() {
        if !bodies[i].is_valid() {
            continue;
        }
        for j in i + 1..bodies.len() {
            if bodies[j].is_valid() && bodies[i].layers.interacts_with(bodies[j].layers) {
                test_pair(bodies, i, j, &mut contacts);
            }
        }
    }
    sort_contacts(bodies, &mut contacts);
    contacts
}

/// `(id, index)` order of two bodies.
fn order(bodies: &[Body], i: usize, j: usize) -> Ordering {
    bodies[i].id.cmp(&bodies[j].id).then(i.cmp(&j))
}

/// The narrow phase, always with the lower body first so every caller gets identical floats.
#[inline]
fn test_pair(bodies: &[Body], i: usize, j: usize, contacts: &mut Vec<Contact>) {
    let (a, b) = if order(bodies, i, j).is_le() {
        (i, j)
    } else {
        (j, i)
    };
    let (p, q) = (&bodies[a], &bodies[b]);
    if let Some(hit) = swept_spheres(p.start, p.end, p.radius, q.start, q.end, q.radius) {
        contacts.push(Contact {
            a,
            b,
            point: hit.point,
            normal: hit.normal,
            time_of_impact: hit.time_of_impact,
        });
    }
}

fn sort_contacts(bodies: &[Body], contacts: &mut [Contact]) {
    // Each pair appears once, so the order is total and the unstable sort deterministic.
    contacts.sort_unstable_by(|x, y| order(bodies, x.a, y.a).then(order(bodies, x.b, y.b)));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    /// SplitMix64 drawn directly: a fixed-seed generator, so every run tests the same sets.
    struct Rng(SplitMix64);

    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0.next_u64()
        }

        /// Uniform in `0..1`.
        fn unit(&mut self) -> f32 {
            (self.next_u64() >> 40) as f32 / (1u64 << 24) as f32
        }

        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.unit()
        }

        fn vec3(&mut self, half_extent: f32) -> Vec3 {
            Vec3::new(
                self.range(-half_extent, half_extent),
                self.range(-half_extent, half_extent),
                self.range(-half_extent, half_extent),
            )
        }
    }

    /// `n` bodies in a cube of `half_extent`, radii log-uniform over 0.05..5 (two orders of
    /// magnitude), a third of them moving up to `max_motion` in the step, on `layer_kinds`
    /// distinct layer combinations.
    fn random_bodies(
        rng: &mut Rng,
        n: usize,
        half_extent: f32,
        max_motion: f32,
        layer_kinds: u32,
    ) -> Vec<Body> {
        (0..n)
            .map(|i| {
                let start = rng.vec3(half_extent);
                let end = if rng.unit() < 0.33 {
                    start + rng.vec3(max_motion)
                } else {
                    start
                };
                let radius = 0.05 * 100f32.powf(rng.unit());
                let kind = (rng.next_u64() % u64::from(layer_kinds)) as u32;
                // Kind k is on layer k and accepts the layers of a pattern that varies by kind.
                let layers = CollisionLayers::new(1 << kind, !(1 << ((kind + 1) % 32)));
                // Ids in a different order from the indices, as entity bits are.
                let id = (i as u64).wrapping_mul(0x9E37_79B9) % 1_000_003;
                Body::swept(id, start, end, radius, layers)
            })
            .collect()
    }

    fn pair_ids(bodies: &[Body], contacts: &[Contact]) -> Vec<(u64, u64)> {
        contacts
            .iter()
            .map(|c| (bodies[c.a].id, bodies[c.b].id))
            .collect()
    }

    #[test]
    fn broad_phase_finds_exactly_the_all_pairs_contacts() {
        let mut rng = Rng(SplitMix64::new(0x5EED_0001));
        let mut finder = PairFinder::new();
        let mut contacts = Vec::new();
        let mut total = 0;
        // (bodies, half extent, motion, layer kinds): empty and tiny sets, sparse and dense
        // sets, fast movers, and more layer kinds than the sweep groups by.
        let cases = [
            (0, 10.0, 0.0, 1),
            (1, 10.0, 0.0, 1),
            (2, 1.0, 0.5, 1),
            (10, 3.0, 1.0, 2),
            (100, 5.0, 2.0, 3),
            (100, 200.0, 50.0, 3),
            (500, 20.0, 5.0, 4),
            (1000, 300.0, 40.0, 2),
            (1000, 15.0, 0.0, 1),
            (800, 30.0, 10.0, 24),
        ];
        for (n, extent, motion, kinds) in cases {
            for _ in 0..3 {
                let bodies = random_bodies(&mut rng, n, extent, motion, kinds);
                let expected = find_pairs_brute_force(&bodies);
                finder.find_pairs_into(&bodies, &mut contacts);
                assert_eq!(
                    contacts, expected,
                    "{n} bodies in ±{extent}, motion {motion}, {kinds} layer kinds: the broad \
                     phase must find exactly the all-pairs contacts, in the same order"
                );
                total += expected.len();
            }
        }
        assert!(
            total > 1000,
            "the sets must collide often: {total} contacts"
        );
    }

    #[test]
    fn invalid_bodies_never_collide_and_do_not_panic() {
        let l = CollisionLayers::ALL;
        let bodies = [
            Body::at_rest(0, Vec3::ZERO, 1.0, l),
            Body::at_rest(1, Vec3::new(f32::NAN, 0.0, 0.0), 1.0, l),
            Body::at_rest(2, Vec3::ZERO, f32::INFINITY, l),
            Body::at_rest(3, Vec3::ZERO, -1.0, l),
            Body::swept(4, Vec3::ZERO, Vec3::splat(f32::INFINITY), 1.0, l),
            Body::at_rest(5, Vec3::new(0.5, 0.0, 0.0), 0.0, l),
        ];
        let contacts = find_pairs(&bodies);
        assert_eq!(pair_ids(&bodies, &contacts), [(0, 5)]);
        assert_eq!(contacts, find_pairs_brute_force(&bodies));
    }

    #[test]
    fn same_input_gives_identical_output_in_id_order() {
        let mut rng = Rng(SplitMix64::new(0xD1CE));
        let bodies = random_bodies(&mut rng, 600, 25.0, 8.0, 3);
        let first = find_pairs(&bodies);
        let second = find_pairs(&bodies);
        assert_eq!(first, second, "same input, same contacts in the same order");
        let ids = pair_ids(&bodies, &first);
        assert!(
            ids.len() > 50,
            "the set must collide: {} contacts",
            ids.len()
        );
        assert!(
            ids.windows(2).all(|w| w[0] < w[1]),
            "contacts are sorted by (a id, b id) without duplicates"
        );
        assert!(ids.iter().all(|(a, b)| a < b), "a has the lower id");

        // The same bodies in reverse order: the same pairs, in the same order, same floats.
        let reversed: Vec<Body> = bodies.iter().rev().copied().collect();
        let again = find_pairs(&reversed);
        assert_eq!(pair_ids(&reversed, &again), ids);
        for (x, y) in first.iter().zip(&again) {
            assert_eq!(
                (x.point, x.normal, x.time_of_impact),
                (y.point, y.normal, y.time_of_impact)
            );
        }
    }

    const PROJECTILE: CollisionLayers = CollisionLayers::new(1 << 2, 1 << 1);
    const ENEMY: CollisionLayers = CollisionLayers::new(1 << 1, u32::MAX);
    const PLAYER: CollisionLayers = CollisionLayers::new(1 << 0, u32::MAX);

    #[test]
    fn projectile_hits_the_enemy_and_not_its_shooter() {
        // The projectile starts inside its shooter and flies through an enemy; the shooter
        // accepts every layer, but the projectile does not accept the shooter's.
        let bodies = [
            Body::at_rest(10, Vec3::ZERO, 1.0, PLAYER),
            Body::swept(11, Vec3::ZERO, Vec3::new(0.0, 0.0, 16.0), 0.05, PROJECTILE),
            Body::at_rest(12, Vec3::new(0.0, 0.0, 8.0), 0.5, ENEMY),
            // A second projectile flying beside the first one: projectiles don't hit each other.
            Body::swept(
                13,
                Vec3::X * 0.05,
                Vec3::new(0.05, 0.0, 16.0),
                0.05,
                PROJECTILE,
            ),
        ];
        let contacts = find_pairs(&bodies);
        assert_eq!(pair_ids(&bodies, &contacts), [(11, 12), (12, 13)]);
        assert_eq!(find_pairs_brute_force(&bodies), contacts);
        // Without the layers, the projectile would hit its shooter too.
        let unfiltered: Vec<Body> = bodies
            .iter()
            .map(|b| Body {
                layers: CollisionLayers::ALL,
                ..*b
            })
            .collect();
        assert!(pair_ids(&unfiltered, &find_pairs(&unfiltered)).contains(&(10, 11)));
    }

    /// Steps a 0.05-radius projectile at 1,000 units/s past a 0.5-radius target at rest at the
    /// origin in 1/60 s steps, on the line `offset + s·direction`, the first step starting at
    /// `phase` of a step's travel before 30 units out; returns how many steps reported a hit.
    fn steps_hitting(direction: Vec3, offset: Vec3, phase: f32) -> usize {
        let step = 1000.0 / 60.0;
        let mut start = offset - direction * (30.0 + phase * step);
        let mut hits = 0;
        while (start - offset).dot(direction) < 30.0 {
            let end = start + direction * step;
            let bodies = [
                Body::at_rest(0, Vec3::ZERO, 0.5, ENEMY),
                Body::swept(1, start, end, 0.05, PROJECTILE),
            ];
            hits += find_pairs(&bodies).len();
            start = end;
        }
        hits
    }

    /// Directions spread over the sphere, and a unit vector perpendicular to each.
    fn directions(n: usize) -> Vec<(Vec3, Vec3)> {
        (0..n)
            .map(|i| {
                // Fibonacci sphere.
                let y = 1.0 - 2.0 * (i as f32 + 0.5) / n as f32;
                let ring = (1.0 - y * y).sqrt();
                let angle = i as f32 * 2.399_963;
                let d = Vec3::new(ring * angle.cos(), y, ring * angle.sin());
                (d, d.any_orthonormal_vector())
            })
            .collect()
    }

    #[test]
    fn fast_projectile_never_tunnels_through_a_target() {
        let mut cases = 0;
        for (direction, perpendicular) in directions(40) {
            for k in 0..12 {
                let around =
                    Quat::from_axis_angle(direction, k as f32 * std::f32::consts::FRAC_PI_6);
                let side = around * perpendicular;
                // Centre-on up to just inside the combined radius of 0.55.
                for offset in [0.0, 0.1, 0.25, 0.4, 0.5, 0.53, 0.545] {
                    for phase in [0.0, 0.13, 0.37, 0.5, 0.71, 0.999] {
                        let hits = steps_hitting(direction, side * offset, phase);
                        assert!(
                            hits >= 1,
                            "direction {direction}, offset {offset}, phase {phase}: the \
                             projectile passed through the target"
                        );
                        assert!(
                            hits <= 2,
                            "one pass is reported once (twice at a step edge)"
                        );
                        cases += 1;
                    }
                }
            }
        }
        assert_eq!(cases, 40 * 12 * 7 * 6);
    }

    #[test]
    fn fast_projectile_passing_beside_a_target_does_not_hit() {
        for (direction, perpendicular) in directions(40) {
            for k in 0..12 {
                let side = Quat::from_axis_angle(direction, k as f32 * std::f32::consts::FRAC_PI_6)
                    * perpendicular;
                for offset in [0.556, 0.6, 1.0, 3.0] {
                    for phase in [0.0, 0.37, 0.71] {
                        assert_eq!(
                            steps_hitting(direction, side * offset, phase),
                            0,
                            "direction {direction}, offset {offset}: passes beside, no hit"
                        );
                    }
                }
            }
        }
    }

    use glam::Quat;
}
