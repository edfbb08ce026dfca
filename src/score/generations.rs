//! [`Generations`]: a hash map from keys to `f64` values with a byte budget, evicting the
//! least recently used entries approximately.
//!
//! Entries live in two tables, *young* and *old*. New entries go into young; a hit in old
//! moves the entry to young. When young would grow past the budget, old is dropped (its
//! entries are evicted), young becomes old and a new, empty young begins. So an entry
//! survives as long as it is used at least once per generation, lookups and inserts are
//! O(1), keys are stored once, and the two tables together never hold more than the budget
//! (counted from their allocated capacity, not their length). The values of a score cache
//! are pure functions of their keys, so what is evicted only changes what is recomputed.

use std::hash::Hash;

use hashbrown::HashTable;

/// A key that may own heap memory, which counts against the budget.
pub trait Keyed: Eq + Hash {
    /// Heap bytes owned by the key (0 for inline keys).
    fn heap_bytes(&self) -> usize;
}

/// One table and the heap bytes its keys own.
struct Table<K> {
    map: HashTable<(K, f64)>,
    heap: usize,
}

impl<K: Keyed> Table<K> {
    fn new() -> Self {
        Table {
            map: HashTable::new(),
            heap: 0,
        }
    }

    /// Allocated bytes: buckets × (entry + control byte), plus the keys' heap.
    fn bytes(&self) -> usize {
        table_bytes::<K>(self.map.capacity()) + self.heap
    }
}

/// Bytes of a table of capacity `cap` (hashbrown keeps 1/8 of its buckets free, and fewer
/// than 8 buckets hold one entry less than their count; one control byte per bucket plus a
/// group of 16).
fn table_bytes<K>(cap: usize) -> usize {
    if cap == 0 {
        return 0;
    }
    let buckets = if cap < 7 { cap + 1 } else { cap / 7 * 8 };
    buckets * (std::mem::size_of::<(K, f64)>() + 1) + 16
}

/// Bytes of the table a full one of capacity `cap` grows into on the next insert.
fn grown_bytes<K>(cap: usize) -> usize {
    let buckets = if cap == 0 {
        4
    } else if cap < 7 {
        (cap + 1) * 2
    } else {
        cap / 7 * 16
    };
    buckets * (std::mem::size_of::<(K, f64)>() + 1) + 16
}

/// The bounded two-generation map (see the module docs).
pub struct Generations<K> {
    young: Table<K>,
    old: Table<K>,
    evicted: u64,
}

impl<K: Keyed> Default for Generations<K> {
    fn default() -> Self {
        Generations {
            young: Table::new(),
            old: Table::new(),
            evicted: 0,
        }
    }
}

impl<K: Keyed> Generations<K> {
    /// The value of `key` (whose hash is `hash`), moving it to the young table if it was
    /// old. `budget` and `others` are as for [`Generations::insert`]; if the move does not
    /// fit, the value is returned and the entry dropped.
    pub fn get(
        &mut self,
        hash: u64,
        key: &K,
        budget: usize,
        others: usize,
        hasher: impl Fn(&K) -> u64,
    ) -> Option<f64> {
        if let Some((_, v)) = self.young.map.find(hash, |(k, _)| k == key) {
            return Some(*v);
        }
        let entry = self.old.map.find_entry(hash, |(k, _)| k == key).ok()?;
        let ((k, v), _) = entry.remove();
        self.old.heap -= k.heap_bytes();
        if !self.make_room(k.heap_bytes(), budget, others) {
            self.evicted += 1;
            return Some(v);
        }
        self.young.heap += k.heap_bytes();
        self.young
            .map
            .insert_unique(hash, (k, v), |(k, _)| hasher(k));
        Some(v)
    }

    /// Inserts `key → value` (the key must not be present). `others` are bytes held by other
    /// tables that share `budget`. Returns `false` when even an empty table could not take
    /// it within the budget (nothing is stored then).
    pub fn insert(
        &mut self,
        hash: u64,
        key: K,
        value: f64,
        budget: usize,
        others: usize,
        hasher: impl Fn(&K) -> u64,
    ) -> bool {
        let heap = key.heap_bytes();
        if !self.make_room(heap, budget, others) {
            return false;
        }
        self.young.heap += heap;
        self.young
            .map
            .insert_unique(hash, (key, value), |(k, _)| hasher(k));
        true
    }

    /// Whether one more entry owning `heap` bytes fits young within the budget, rotating the
    /// generations once if it does not.
    fn make_room(&mut self, heap: usize, budget: usize, others: usize) -> bool {
        let need = |g: &Self| {
            let t = &g.young;
            let table = if t.map.len() < t.map.capacity() {
                table_bytes::<K>(t.map.capacity())
            } else {
                grown_bytes::<K>(t.map.capacity())
            };
            others + g.old.bytes() + table + t.heap + heap
        };
        if need(self) <= budget {
            return true;
        }
        self.rotate();
        need(self) <= budget
    }

    /// Drops old, makes young old, starts a new young; returns the entries evicted.
    pub fn rotate(&mut self) -> u64 {
        let dropped = self.old.map.len() as u64;
        self.evicted += dropped;
        self.old = std::mem::replace(&mut self.young, Table::new());
        dropped
    }

    /// Entries held.
    pub fn len(&self) -> usize {
        self.young.map.len() + self.old.map.len()
    }

    /// Whether no entry is held.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Allocated bytes of both tables and their keys.
    pub fn bytes(&self) -> usize {
        self.young.bytes() + self.old.bytes()
    }

    /// Entries evicted so far.
    pub fn evicted(&self) -> u64 {
        self.evicted
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::hash::BuildHasher;

    impl Keyed for u64 {
        fn heap_bytes(&self) -> usize {
            0
        }
    }

    #[test]
    fn stays_within_its_budget_and_keeps_recently_used_entries() {
        let state = foldhash::fast::FixedState::with_seed(1);
        let h = |k: &u64| state.hash_one(k);
        let budget = 4096;
        let mut g = Generations::<u64>::default();
        let mut stored = 0;
        for k in 0..10_000u64 {
            // Key 0 is used after every insert, so it must survive every rotation.
            if k > 0 {
                assert_eq!(
                    g.get(h(&0), &0, budget, 0, h),
                    Some(0.5),
                    "key 0 lost at {k}"
                );
            }
            if g.insert(h(&k), k, k as f64 + 0.5, budget, 0, h) {
                stored += 1;
            }
            assert!(g.bytes() <= budget, "{} bytes at {k}", g.bytes());
        }
        assert_eq!(stored, 10_000);
        assert!(g.evicted() > 0);
        assert_eq!(g.len() as u64 + g.evicted(), 10_000);
        // Recent keys are present with their values; long-unused early keys are gone.
        assert_eq!(g.get(h(&9_999), &9_999, budget, 0, h), Some(9_999.5));
        assert_eq!(g.get(h(&1), &1, budget, 0, h), None);
        // A budget smaller than one table stores nothing and reports it.
        let mut tiny = Generations::<u64>::default();
        assert!(!tiny.insert(h(&1), 1, 1.0, 8, 0, h));
        assert!(tiny.is_empty() && tiny.bytes() == 0);
    }
}
