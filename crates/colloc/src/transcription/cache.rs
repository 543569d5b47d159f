//! The QP-structure cache, generic over what a transcription's structure depends on (its key)
//! and the structure itself.
//!
//! A *structure* is a Clarabel problem (pattern, solver workspace) with whatever a transcription
//! needs to write its values (slot maps, defect patterns) for one horizon shape. Within a
//! structure every SCP iteration only updates values. The full transcription keys its
//! structures by the per-knot force flags (its defect pattern leaves out the legs of force-free
//! feet); the torso transcription has one structure for every contact pattern (key `()`).
//!
//! The active structure is always present (a placeholder until the first selection), so a
//! transcription reads it without an `Option`. Inactive structures are kept for reuse, most
//! recently used last; beyond the capacity the least recently used is dropped.

/// Inactive QP structures kept at least (each holds a Clarabel workspace; for the default MPC
/// with the full transcription a KKT of ≈ 12k and an LDL factor of ≈ 21k nonzeros).
const STRUCTURE_CACHE_MIN: usize = 24;

/// Inactive structures kept for a problem with `intervals_per_period` knot intervals per gait
/// period: a horizon's contact pattern depends on its start knot modulo the period, so a periodic
/// schedule visits up to that many (plus off-grid start times); a cache smaller than the cycle
/// would miss on every tick under least-recently-used eviction.
pub(crate) fn cache_capacity(intervals_per_period: usize) -> usize {
    STRUCTURE_CACHE_MIN.max(2 * intervals_per_period + 2)
}

/// Counts of a [`StructureCache`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct CacheInfo {
    /// Structures built so far (each one a Clarabel set-up).
    pub(crate) built: u64,
    /// Whether building another would drop a kept one (or nothing is left to build).
    pub(crate) full: bool,
}

struct Kept<K, S> {
    key: K,
    structure: S,
    used: u64,
}

/// The active structure and the inactive ones kept for reuse.
pub(crate) struct StructureCache<K, S> {
    active_key: Option<K>,
    active: S,
    inactive: Vec<Kept<K, S>>,
    capacity: usize,
    uses: u64,
    built: u64,
}

impl<K: PartialEq + Clone, S> StructureCache<K, S> {
    /// An empty cache keeping up to `capacity` inactive structures; `placeholder` stands in for
    /// the active one until the first [`Self::select`].
    pub(crate) fn new(placeholder: S, capacity: usize) -> Self {
        Self {
            active_key: None,
            active: placeholder,
            // + 1: the outgoing active structure is pushed after the eviction check
            inactive: Vec::with_capacity(capacity + 1),
            capacity,
            uses: 0,
            built: 0,
        }
    }

    /// Makes the structure of `key` the active one: a no-op when it already is, a swap with a
    /// kept one, or `build(key)`. Returns whether it built one. Allocates only when it builds.
    pub(crate) fn select(&mut self, key: &K, build: impl FnOnce(&K) -> S) -> bool {
        self.uses += 1;
        if self.active_key.as_ref() == Some(key) {
            return false;
        }
        let (incoming_key, incoming, built) = match self.inactive.iter().position(|s| s.key == *key) {
            Some(i) => {
                let kept = self.inactive.remove(i);
                (kept.key, kept.structure, false)
            }
            None => {
                if !self.inactive.is_empty() && self.inactive.len() >= self.capacity {
                    let lru = (0..self.inactive.len()).min_by_key(|&i| self.inactive[i].used).unwrap_or(0);
                    self.inactive.remove(lru);
                }
                self.built += 1;
                (key.clone(), build(key), true)
            }
        };
        let outgoing = std::mem::replace(&mut self.active, incoming);
        if let Some(key) = self.active_key.replace(incoming_key) {
            self.inactive.push(Kept { key, structure: outgoing, used: self.uses });
        }
        built
    }

    /// The active structure (the placeholder before the first [`Self::select`]).
    pub(crate) fn active_mut(&mut self) -> &mut S {
        &mut self.active
    }

    /// Whether a structure has been selected (the active one is not the placeholder).
    pub(crate) fn has_active(&self) -> bool {
        self.active_key.is_some()
    }

    /// Counts.
    pub(crate) fn info(&self) -> CacheInfo {
        CacheInfo { built: self.built, full: self.inactive.len() >= self.capacity }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hits swap, misses build, the least recently used is dropped beyond the capacity.
    #[test]
    fn least_recently_used_is_dropped() {
        let mut c: StructureCache<u32, u32> = StructureCache::new(0, 2);
        let mut builds = 0;
        let mut sel = |c: &mut StructureCache<u32, u32>, k: u32| {
            c.select(&k, |&k| {
                builds += 1;
                10 * k
            })
        };
        assert!(sel(&mut c, 1) && sel(&mut c, 2) && sel(&mut c, 3));
        assert_eq!(*c.active_mut(), 30);
        assert!(!sel(&mut c, 3) && !sel(&mut c, 1) && !sel(&mut c, 2));
        // kept: 3 and 1 (2 active); 4 drops the least recently used, 3
        assert!(sel(&mut c, 4));
        assert!(!sel(&mut c, 1));
        assert!(sel(&mut c, 3));
        assert_eq!(c.info(), CacheInfo { built: 5, full: true });
        assert_eq!(builds, 5);
    }
}
