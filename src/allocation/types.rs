//! Sets of letter types as bit rows: which types a bucket holds, which types
//! a station requests. Intersecting two rows (a few machine words) answers
//! "the lowest type this bucket could deliver to that station".

/// One bit set of letter types per item (bucket or station), in one block.
#[derive(Debug, Clone)]
pub struct TypeRows {
    /// Machine words per row: enough for every letter type.
    words: usize,
    bits: Vec<u64>,
}

impl TypeRows {
    /// `rows` empty sets over `n_types` letter types.
    pub fn new(rows: usize, n_types: usize) -> Self {
        let words = n_types.div_ceil(64).max(1);
        TypeRows {
            words,
            bits: vec![0; rows * words],
        }
    }

    /// The set of item `i`.
    #[inline]
    pub fn row(&self, i: usize) -> &[u64] {
        &self.bits[i * self.words..(i + 1) * self.words]
    }

    /// Replaces the set of item `i` with the given types.
    pub fn set_row(&mut self, i: usize, types: impl IntoIterator<Item = u16>) {
        let row = &mut self.bits[i * self.words..(i + 1) * self.words];
        row.fill(0);
        for t in types {
            row[t as usize / 64] |= 1 << (t % 64);
        }
    }

    pub fn insert(&mut self, i: usize, t: u16) {
        self.bits[i * self.words + t as usize / 64] |= 1 << (t % 64);
    }

    pub fn remove(&mut self, i: usize, t: u16) {
        self.bits[i * self.words + t as usize / 64] &= !(1 << (t % 64));
    }

    pub fn is_empty(&self, i: usize) -> bool {
        self.row(i).iter().all(|&w| w == 0)
    }
}

/// The lowest type in both sets, if any.
#[inline]
pub fn first_common(a: &[u64], b: &[u64]) -> Option<u16> {
    a.iter()
        .zip(b)
        .position(|(x, y)| x & y != 0)
        .map(|i| (i * 64) as u16 + (a[i] & b[i]).trailing_zeros() as u16)
}

/// Do the sets share a type?
#[inline]
pub fn meet(a: &[u64], b: &[u64]) -> bool {
    a.iter().zip(b).any(|(x, y)| x & y != 0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_are_independent_and_first_common_is_the_lowest_shared_type() {
        let mut t = TypeRows::new(3, 130);
        t.set_row(0, [3, 70, 129]);
        t.set_row(1, [70, 129]);
        t.insert(2, 5);
        assert_eq!(first_common(t.row(0), t.row(1)), Some(70));
        assert_eq!(first_common(t.row(0), t.row(2)), None);
        assert!(!meet(t.row(1), t.row(2)));
        t.remove(1, 70);
        assert_eq!(first_common(t.row(0), t.row(1)), Some(129));
        t.remove(1, 129);
        assert!(t.is_empty(1));
        assert!(!t.is_empty(0));
        t.set_row(0, []);
        assert!(t.is_empty(0));
        assert!(!t.is_empty(2));
    }
}
