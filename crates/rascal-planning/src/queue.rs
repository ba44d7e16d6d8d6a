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
