//! The planner's priority queue: a two-level bucket queue, exact in its order.

/// A queue entry: priority `f` (least first), tie-break `g` (larger first: the
/// deeper node), the item, and a tag the caller may use (A* keeps the cell's row
/// there: it fills the entry's padding and spares a division per expansion).
/// `f` and `g` are finite and non-negative, so their bit patterns order like them.
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    pub f: f64,
    pub g: f64,
    pub item: u32,
    pub tag: u32,
}

impl Entry {
    /// True when `self` is popped after `other`.
    #[inline(always)]
    fn after(&self, other: &Entry) -> bool {
        let (a, b) = (self.f.to_bits(), other.f.to_bits());
        a > b || (a == b && self.g.to_bits() < other.g.to_bits())
    }
}

/// A two-level monotone priority queue, exact in its order.
///
/// Keys are split into buckets of width `delta`. Future buckets are plain vectors
/// (O(1) push); only the current bucket is ordered, as a vector sorted so that the
/// next entry is last. It relies on the A* invariant that every key pushed lies in
/// `[last popped, last popped + spread]`: with consistent potentials
/// `key(v) - key(u) = c(u, v) - p(u) + p(v) <= 2 c(u, v)`, so `spread = 2 * max edge cost`.
/// The buckets form a ring just long enough to hold that spread.
#[derive(Debug, Default)]
pub struct BucketQueue {
    inverse_delta: f64,
    /// Absolute index of the current bucket (the one in `current`).
    base: u64,
    ring: Vec<Vec<Entry>>,
    /// Entries in the ring (not counting `current`).
    in_ring: usize,
    /// The current bucket, sorted so that the next entry to pop is last.
    current: Vec<Entry>,
}

impl BucketQueue {
    /// Empties the queue and sizes it for keys spread over at most `spread`, in
    /// buckets of width `delta` (widened if the ring would exceed 2^16 buckets).
    pub fn reset(&mut self, delta: f64, spread: f64) {
        let delta = delta.max(spread / 65_536.0).max(f64::MIN_POSITIVE);
        // A power of two, so that the ring index is a mask, not a division.
        let buckets = ((spread / delta).ceil() as usize + 2).next_power_of_two();
        self.inverse_delta = 1.0 / delta;
        self.base = 0;
        self.in_ring = 0;
        self.current.clear();
        self.ring.iter_mut().for_each(Vec::clear);
        self.ring.resize_with(buckets, Vec::new);
        self.ring.truncate(buckets);
    }

    pub fn is_empty(&self) -> bool {
        self.in_ring == 0 && self.current.is_empty()
    }

    pub fn len(&self) -> usize {
        self.in_ring + self.current.len()
    }

    #[inline(always)]
    pub fn push(&mut self, entry: Entry) {
        debug_assert!(entry.f >= 0.0 && entry.f.is_finite() && entry.g >= 0.0, "bad queue entry {entry:?}");
        // Via i64: one cvttsd2si, where a saturating f64 -> u64 cast costs a dozen instructions.
        let b = (entry.f * self.inverse_delta) as i64 as u64;
        if self.is_empty() {
            // Anchor the ring at the first key (and at any key pushed into an empty queue).
            self.base = b;
        }
        if b <= self.base {
            // The current bucket, or (by float rounding) a hair below it.
            let at = self.current.partition_point(|e| e.after(&entry));
            self.current.insert(at, entry);
        } else {
            debug_assert!(((b - self.base) as usize) < self.ring.len(), "key outside the queue's spread");
            let mask = self.ring.len() as u64 - 1;
            self.ring[(b & mask) as usize].push(entry);
            self.in_ring += 1;
        }
    }

    /// Makes sure `current` holds the next entries; false when the queue is empty.
    #[inline(always)]
    fn fill(&mut self) -> bool {
        !self.current.is_empty() || self.advance()
    }

    /// Moves the next non-empty bucket into `current`; false when there is none.
    #[inline(never)]
    fn advance(&mut self) -> bool {
        if self.in_ring == 0 {
            return false;
        }
        let mask = self.ring.len() as u64 - 1;
        loop {
            self.base += 1;
            if !self.ring[(self.base & mask) as usize].is_empty() {
                break;
            }
        }
        // Swap buffers with the ring slot: no allocation once warmed up.
        let slot = (self.base & mask) as usize;
        std::mem::swap(&mut self.current, &mut self.ring[slot]);
        self.in_ring -= self.current.len();
        if self.current.len() > 1 {
            self.current.sort_unstable_by(|a, b| {
                if a.after(b) {
                    std::cmp::Ordering::Less
                } else if b.after(a) {
                    std::cmp::Ordering::Greater
                } else {
                    std::cmp::Ordering::Equal
                }
            });
        }
        true
    }

    /// The entry with the least `f` (then the greatest `g`).
    #[inline(always)]
    pub fn pop(&mut self) -> Option<Entry> {
        if self.fill() { self.current.pop() } else { None }
    }

    /// The least key, if any.
    #[inline(always)]
    pub fn peek_key(&mut self) -> Option<f64> {
        if self.fill() { self.current.last().map(|e| e.f) } else { None }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn pops_in_exact_order_under_monotone_use(ops in proptest::collection::vec((0.0f64..4.0, any::<bool>(), 0.0f64..5.0), 1..400)) {
            let mut q = BucketQueue::default();
            q.reset(0.3, 4.0);
            let mut reference: Vec<(f64, f64)> = Vec::new();
            let mut last = 0.0;
            for (i, &(delta, pop, g)) in ops.iter().enumerate() {
                if pop && !reference.is_empty() {
                    prop_assert_eq!(q.peek_key(), reference.iter().map(|r| r.0).reduce(f64::min));
                    let e = q.pop().unwrap();
                    // Least f, then greatest g.
                    reference.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.total_cmp(&b.1)));
                    let want = reference.pop().unwrap();
                    prop_assert_eq!((e.f, e.g), want);
                    last = e.f;
                } else {
                    q.push(Entry { f: last + delta, g, item: i as u32, tag: 0 });
                    reference.push((last + delta, g));
                }
                prop_assert_eq!(q.len(), reference.len());
            }
            while let Some(e) = q.pop() {
                prop_assert!(e.f >= last);
                last = e.f;
            }
            prop_assert!(q.is_empty());
        }
    }

    #[test]
    fn ties_go_to_the_larger_g() {
        let mut q = BucketQueue::default();
        q.reset(0.5, 10.0);
        q.push(Entry { f: 1.0, g: 0.2, item: 1, tag: 0 });
        q.push(Entry { f: 1.0, g: 0.7, item: 2, tag: 0 });
        q.push(Entry { f: 0.9, g: 0.1, item: 3, tag: 0 });
        let order: Vec<u32> = std::iter::from_fn(|| q.pop().map(|e| e.item)).collect();
        assert_eq!(order, vec![3, 2, 1]);
    }
}
