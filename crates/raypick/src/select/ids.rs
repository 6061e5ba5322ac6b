//! A set of instance indices as one bit each: a selection of tens of
//! thousands of instances is collected and listed in ascending order in
//! time linear in the scene's size, with no sort.

use crate::scene::InstanceId;

/// Instance indices below a bound fixed at creation, one bit each.
pub(crate) struct IdSet {
    words: Vec<u64>,
}

impl IdSet {
    /// The empty set of indices below `len`.
    pub fn new(len: usize) -> Self {
        Self {
            words: vec![0; len.div_ceil(64)],
        }
    }

    /// Adds `index` (below the set's bound).
    pub fn insert(&mut self, index: u32) {
        self.words[index as usize / 64] |= 1 << (index % 64);
    }

    /// Whether `index` is in the set (false for one beyond its bound).
    pub fn contains(&self, index: u32) -> bool {
        self.words
            .get(index as usize / 64)
            .is_some_and(|w| w & (1 << (index % 64)) != 0)
    }

    /// How many indices it holds.
    pub fn len(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// The indices, ascending, as instance ids (allocated once, at size).
    pub fn ids(&self) -> Vec<InstanceId> {
        let mut out = Vec::with_capacity(self.len());
        out.extend(self.iter().map(InstanceId));
        out
    }

    /// The indices, ascending.
    pub fn iter(&self) -> impl Iterator<Item = u32> + '_ {
        self.words.iter().enumerate().flat_map(|(w, &bits)| {
            let mut bits = bits;
            std::iter::from_fn(move || {
                (bits != 0).then(|| {
                    let b = bits.trailing_zeros();
                    bits &= bits - 1;
                    w as u32 * 64 + b
                })
            })
        })
    }
}

#[cfg(test)]
mod tests {
    use super::IdSet;

    /// Against a sorted, deduplicated list, with indices at word edges.
    #[test]
    fn lists_what_was_inserted_ascending_once() {
        let mut rng = 0x9e37_79b9_7f4a_7c15u64;
        for len in [0usize, 1, 63, 64, 65, 200, 1000] {
            let mut set = IdSet::new(len);
            let mut want = Vec::new();
            for k in 0..len.min(300) {
                rng ^= rng << 13;
                rng ^= rng >> 7;
                rng ^= rng << 17;
                let i = if k < 3 {
                    [0, len - 1, len / 2][k]
                } else {
                    (rng % len as u64) as usize
                } as u32;
                set.insert(i);
                want.push(i);
            }
            want.sort_unstable();
            want.dedup();
            assert_eq!(set.iter().collect::<Vec<_>>(), want, "len {len}");
            assert_eq!(set.len(), want.len());
            assert!(set.ids().iter().map(|i| i.0).eq(want.iter().copied()));
            for i in 0..len as u32 + 70 {
                assert_eq!(
                    set.contains(i),
                    want.binary_search(&i).is_ok(),
                    "len {len}, {i}"
                );
            }
        }
    }
}
