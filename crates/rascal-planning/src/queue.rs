//! A radix heap: a monotone priority queue for non-negative f64 keys.
//!
//! A* with a consistent heuristic pops `f` values in non-decreasing order, which is
//! what a radix heap needs (Ahuja, Mehlhorn, Orlin & Tarjan 1990). Keys are f64 bit
//! patterns, which order like the numbers they encode for non-negative values.
//! Bucket 0 holds the keys equal to the last popped one and pops last-in first-out,
//! so ties on `f` go to the most recently pushed node: the deepest one.

/// Keys pushed below the last popped key (by float rounding, never by more than a
/// few ulps with a consistent heuristic) are raised to it.
#[derive(Debug)]
pub struct RadixHeap {
    last: u64,
    len: usize,
    /// Bit i set when bucket i + 1 is non-empty (bucket 0 is checked directly).
    occupied: u64,
    buckets: Vec<Vec<(u64, u32)>>,
}

impl Default for RadixHeap {
    fn default() -> Self {
        Self { last: 0, len: 0, occupied: 0, buckets: (0..65).map(|_| Vec::new()).collect() }
    }
}

#[inline]
fn bucket(key: u64, last: u64) -> usize {
    (64 - (key ^ last).leading_zeros()) as usize
}

impl RadixHeap {
    pub fn clear(&mut self) {
        self.last = 0;
        self.len = 0;
        self.occupied = 0;
        self.buckets.iter_mut().for_each(Vec::clear);
    }

    pub fn len(&self) -> usize {
        self.len
    }

    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Pushes `item` with priority `key` (>= 0, finite).
    #[inline]
    pub fn push(&mut self, key: f64, item: u32) {
        debug_assert!(key >= 0.0 && key.is_finite(), "radix heap key {key}");
        let key = key.to_bits().max(self.last);
        self.put(key, item);
        self.len += 1;
    }

    #[inline]
    fn put(&mut self, key: u64, item: u32) {
        let b = bucket(key, self.last);
        if b > 0 {
            self.occupied |= 1 << (b - 1);
        }
        self.buckets[b].push((key, item));
    }

    /// The item with the least key, and that key.
    #[inline]
    pub fn pop(&mut self) -> Option<(f64, u32)> {
        if self.buckets[0].is_empty() {
            if self.occupied == 0 {
                return None;
            }
            let i = self.occupied.trailing_zeros() as usize + 1;
            self.occupied &= !(1 << (i - 1));
            let moved = std::mem::take(&mut self.buckets[i]);
            self.last = moved.iter().map(|&(k, _)| k).min().expect("non-empty bucket");
            // Every moved key shares its bits above i with the new `last`: each lands in a lower bucket.
            for &(k, item) in &moved {
                self.put(k, item);
            }
            // Give the emptied bucket its allocation back.
            let mut moved = moved;
            moved.clear();
            self.buckets[i] = moved;
        }
        let (key, item) = self.buckets[0].pop()?;
        self.len -= 1;
        Some((f64::from_bits(key), item))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn pops_in_order_under_monotone_use(ops in proptest::collection::vec((0.0f64..10.0, any::<bool>()), 1..300)) {
            let mut heap = RadixHeap::default();
            let mut reference: Vec<f64> = Vec::new();
            let mut last = 0.0;
            for (i, &(delta, pop)) in ops.iter().enumerate() {
                if pop && !reference.is_empty() {
                    let (k, _) = heap.pop().unwrap();
                    reference.sort_by(|a, b| b.total_cmp(a));
                    prop_assert_eq!(k, reference.pop().unwrap());
                    last = k;
                } else {
                    let key = last + delta;
                    heap.push(key, i as u32);
                    reference.push(key);
                }
            }
            prop_assert_eq!(heap.len(), reference.len());
        }
    }

    #[test]
    fn ties_pop_last_in_first_out() {
        let mut heap = RadixHeap::default();
        heap.push(1.0, 1);
        heap.push(1.0, 2);
        heap.push(0.5, 3);
        assert_eq!(heap.pop(), Some((0.5, 3)));
        assert_eq!(heap.pop(), Some((1.0, 2)));
        assert_eq!(heap.pop(), Some((1.0, 1)));
        assert_eq!(heap.pop(), None);
    }
}

/// An entry of [`BucketQueue`]: priority `f`, tie-break `g` (larger first), the item
/// and a tag the caller may use (A* keeps the cell's row there: it fills the entry's
/// padding and spares a 64-bit division per expansion).
#[derive(Debug, Clone, Copy)]
pub struct Entry {
    pub f: f64,
    pub g: f64,
    pub item: u32,
    pub tag: u32,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == std::cmp::Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    /// Max-heap order: the "greatest" entry has the least `f`, then the greatest `g`.
    #[inline]
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        other.f.total_cmp(&self.f).then_with(|| self.g.total_cmp(&other.g))
    }
}

/// A two-level monotone priority queue, exact in its order.
///
/// Keys are split into buckets of width `delta`. Future buckets are plain vectors
/// (O(1) push); only the current bucket is a binary heap, small enough to stay in L1.
/// It relies on the A* invariant that every key pushed lies in
/// `[last popped, last popped + spread]`: with a consistent heuristic
/// `f(v) - f(u) = c(u, v) + h(v) - h(u) <= 2 c(u, v)`, so `spread = 2 * max edge cost`.
/// The buckets form a ring just long enough to hold that spread.
#[derive(Debug, Default)]
pub struct BucketQueue {
    inverse_delta: f64,
    /// Absolute index of the current bucket (the one in `current`).
    base: u64,
    ring: Vec<Vec<Entry>>,
    /// Entries in the ring (not counting `current`).
    in_ring: usize,
    current: std::collections::BinaryHeap<Entry>,
}

impl BucketQueue {
    /// Empties the queue and sizes it for keys spread over at most `spread`, in
    /// buckets of width `delta` (widened if the ring would exceed 2^16 buckets).
    pub fn reset(&mut self, delta: f64, spread: f64) {
        let delta = delta.max(spread / 65_536.0);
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

    #[inline]
    pub fn push(&mut self, entry: Entry) {
        let b = (entry.f * self.inverse_delta) as u64;
        if self.is_empty() {
            // Anchor the ring at the first key (and at any key pushed into an empty queue).
            self.base = b;
        }
        if b <= self.base {
            // The current bucket, or (by float rounding) a hair below it.
            self.current.push(entry);
        } else {
            debug_assert!(((b - self.base) as usize) < self.ring.len(), "key outside the queue's spread");
            let mask = self.ring.len() as u64 - 1;
            self.ring[(b & mask) as usize].push(entry);
            self.in_ring += 1;
        }
    }

    #[inline]
    pub fn pop(&mut self) -> Option<Entry> {
        loop {
            if let Some(e) = self.current.pop() {
                return Some(e);
            }
            if self.in_ring == 0 {
                return None;
            }
            let mask = self.ring.len() as u64 - 1;
            loop {
                self.base += 1;
                if !self.ring[(self.base & mask) as usize].is_empty() {
                    break;
                }
            }
            let slot = (self.base & mask) as usize;
            if self.ring[slot].len() == 1 {
                // Most buckets hold one entry: skip the heap.
                self.in_ring -= 1;
                return self.ring[slot].pop();
            }
            let entries = std::mem::take(&mut self.ring[slot]);
            self.in_ring -= entries.len();
            // Heapify in O(n), then hand the emptied heap's buffer back to the ring slot.
            let spent = std::mem::replace(&mut self.current, std::collections::BinaryHeap::from(entries));
            let mut spent = spent.into_vec();
            spent.clear();
            self.ring[slot] = spent;
        }
    }
}

#[cfg(test)]
mod bucket_tests {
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
            }
            while let Some(e) = q.pop() {
                prop_assert!(e.f >= last);
                last = e.f;
            }
            prop_assert!(q.is_empty());
        }
    }
}
