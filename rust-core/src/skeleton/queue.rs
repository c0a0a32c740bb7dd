//! The swap queue: a binary max-heap with one entry per edge slot, whose
//! entries are updated in place when an edge's priority changes. A
//! lazy-deletion heap pops the same sequence — its valid entries are exactly
//! these — but carries about twenty superseded entries per swap and pops
//! them all; here there is one entry per slot.
//!
//! A raised priority is sifted up at once; a lowered one is only recorded
//! (`want`) and the entry keeps its old, higher key until it reaches the top,
//! where it is lowered and sifted down. Every entry's key is at least its
//! slot's current priority, so the first top whose key is current is the
//! true maximum: pops give the same sequence as updating every change at
//! once, and a priority lowered several times before it surfaces is sifted
//! down once, if ever.

/// A max-heap of `(key, slot)` with at most one entry per slot.
#[derive(Default)]
pub struct SlotHeap<K> {
    heap: Vec<(K, u32)>,
    /// Index in `heap` of each slot's entry, `u32::MAX` when it has none.
    at: Vec<u32>,
    /// Each slot's current priority (its entry's key may be higher).
    want: Vec<K>,
}

const NONE: u32 = u32::MAX;

impl<K: Ord + Copy + Default> SlotHeap<K> {
    pub fn new() -> Self {
        SlotHeap {
            heap: Vec::new(),
            at: Vec::new(),
            want: Vec::new(),
        }
    }

    pub fn len(&self) -> usize {
        self.heap.len()
    }

    pub fn is_empty(&self) -> bool {
        self.heap.is_empty()
    }

    pub fn clear(&mut self) {
        for &(_, s) in &self.heap {
            self.at[s as usize] = NONE;
        }
        self.heap.clear();
    }

    /// Inserts `slot` with `key`, or moves its entry to `key`.
    pub fn set(&mut self, slot: u32, key: K) {
        if self.at.len() <= slot as usize {
            self.at.resize(slot as usize + 1, NONE);
            self.want.resize(slot as usize + 1, K::default());
        }
        self.want[slot as usize] = key;
        match self.at[slot as usize] {
            NONE => {
                self.heap.push((key, slot));
                let i = self.heap.len() - 1;
                self.at[slot as usize] = i as u32;
                self.up(i);
            }
            i => {
                let i = i as usize;
                if key > self.heap[i].0 {
                    self.heap[i].0 = key;
                    self.up(i);
                }
            }
        }
    }

    /// Removes and returns the largest entry.
    pub fn pop(&mut self) -> Option<(K, u32)> {
        loop {
            let top = *self.heap.first()?;
            let want = self.want[top.1 as usize];
            if top.0 != want {
                // Lowered since it was sifted: lower it now.
                self.heap[0].0 = want;
                self.down(0);
                continue;
            }
            let last = self.heap.pop()?;
            self.at[top.1 as usize] = NONE;
            if !self.heap.is_empty() {
                self.heap[0] = last;
                self.at[last.1 as usize] = 0;
                self.down(0);
            }
            return Some(top);
        }
    }

    fn place(&mut self, i: usize, e: (K, u32)) {
        self.heap[i] = e;
        self.at[e.1 as usize] = i as u32;
    }

    fn up(&mut self, mut i: usize) {
        let e = self.heap[i];
        while i > 0 {
            let p = (i - 1) / 2;
            if self.heap[p].0 >= e.0 {
                break;
            }
            self.place(i, self.heap[p]);
            i = p;
        }
        self.place(i, e);
    }

    fn down(&mut self, mut i: usize) {
        let n = self.heap.len();
        let e = self.heap[i];
        loop {
            let l = 2 * i + 1;
            if l >= n {
                break;
            }
            let c = if l + 1 < n && self.heap[l + 1].0 > self.heap[l].0 {
                l + 1
            } else {
                l
            };
            if self.heap[c].0 <= e.0 {
                break;
            }
            self.place(i, self.heap[c]);
            i = c;
        }
        self.place(i, e);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type Reference = std::collections::BTreeMap<u32, (u64, u32)>;

    /// Pops one entry and checks it is the reference's largest.
    fn pop_checked(h: &mut SlotHeap<(u64, u32)>, reference: &mut Reference) {
        let (k, s) = h.pop().unwrap();
        let best = reference
            .iter()
            .max_by_key(|(_, &k)| k)
            .map(|(&s, &k)| (k, s));
        assert_eq!(Some((k, s)), best);
        reference.remove(&s);
    }

    /// Random sets, updates and pops against a reference map.
    #[test]
    fn pops_in_key_order_after_updates() {
        let mut h = SlotHeap::new();
        let mut reference = Reference::new();
        let mut rnd = crate::xorshift(12345);
        for round in 0..20_000 {
            let slot = (rnd() % 500) as u32;
            let key = (rnd() % 1000, slot);
            h.set(slot, key);
            reference.insert(slot, key);
            if round % 3 == 0 {
                pop_checked(&mut h, &mut reference);
            }
            assert_eq!(h.len(), reference.len());
        }
        while !h.is_empty() {
            pop_checked(&mut h, &mut reference);
        }
        assert!(reference.is_empty());
    }
}
