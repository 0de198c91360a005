//! A stack of bindings where an inner one shadows an outer one of the same key, with the
//! innermost binding of a key found in constant time: a block of ten thousand `let`s (a model
//! exported from another tool) is resolved and evaluated in linear time.
//!
//! Invariant: `index[k]` lists, in order, the positions in `stack` whose key is `k`.

use rustc_hash::FxHashMap;
use std::hash::Hash;

#[derive(Clone, Debug)]
pub(crate) struct Shadowing<K, V> {
    stack: Vec<(K, V)>,
    index: FxHashMap<K, Vec<usize>>,
}

impl<K, V> Default for Shadowing<K, V> {
    fn default() -> Self {
        Shadowing { stack: vec![], index: FxHashMap::default() }
    }
}

impl<K: Copy + Eq + Hash, V> Shadowing<K, V> {
    pub fn push(&mut self, key: K, value: V) {
        self.index.entry(key).or_default().push(self.stack.len());
        self.stack.push((key, value));
    }

    pub fn pop(&mut self) {
        if let Some((k, _)) = self.stack.pop() {
            self.forget(k);
        }
    }

    pub fn len(&self) -> usize {
        self.stack.len()
    }

    /// Drops the bindings made since the stack was `len` long.
    pub fn truncate(&mut self, len: usize) {
        while self.stack.len() > len {
            self.pop();
        }
    }

    pub fn clear(&mut self) {
        self.stack.clear();
        self.index.clear();
    }

    /// The innermost binding of `key`.
    pub fn find(&self, key: &K) -> Option<&V> {
        let &at = self.index.get(key)?.last()?;
        Some(&self.stack[at].1)
    }

    /// Every binding's key, outermost first.
    pub fn keys(&self) -> impl Iterator<Item = &K> {
        self.stack.iter().map(|(k, _)| k)
    }

    fn forget(&mut self, key: K) {
        if let Some(v) = self.index.get_mut(&key) {
            v.pop();
            if v.is_empty() {
                self.index.remove(&key);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn inner_bindings_shadow_and_truncation_restores() {
        let mut s = Shadowing::default();
        s.push("a", 1);
        s.push("b", 2);
        let mark = s.len();
        s.push("a", 3);
        assert_eq!(s.find(&"a"), Some(&3));
        s.truncate(mark);
        assert_eq!(s.find(&"a"), Some(&1));
        s.pop();
        assert_eq!(s.find(&"b"), None);
        assert_eq!(s.keys().collect::<Vec<_>>(), vec![&"a"]);
        s.clear();
        assert_eq!(s.find(&"a"), None);
    }
}
