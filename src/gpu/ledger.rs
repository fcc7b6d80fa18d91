//! What a device holds right now: live Vulkan objects by kind. Every creation site records into
//! it and every destruction site takes out; at teardown the context reads it, with the
//! allocator's own list of live allocations, so a leak is an error with names, not a warning
//! the allocator may or may not print.

use std::collections::BTreeMap;
use std::sync::Mutex;

#[derive(Default, Debug)]
pub struct Ledger {
    objects: Mutex<BTreeMap<&'static str, usize>>,
}

impl Ledger {
    /// A Vulkan object of `kind` ("Buffer", "Fence", ...) was created.
    pub(crate) fn created(&self, kind: &'static str) {
        let mut m = self.objects.lock().unwrap_or_else(|p| p.into_inner());
        *m.entry(kind).or_default() += 1;
    }

    /// A Vulkan object of `kind` was destroyed.
    pub(crate) fn destroyed(&self, kind: &'static str) {
        let mut m = self.objects.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(n) = m.get_mut(kind) {
            *n -= 1;
            if *n == 0 {
                m.remove(kind);
            }
        }
    }

    /// Live objects, summed over kinds.
    #[cfg(test)]
    fn live(&self) -> usize {
        self.objects
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .values()
            .sum()
    }

    /// The live objects by kind, e.g. `["1 Buffer", "2 Fence"]`.
    pub(crate) fn outstanding(&self) -> Vec<String> {
        self.objects
            .lock()
            .unwrap_or_else(|p| p.into_inner())
            .iter()
            .map(|(k, n)| format!("{n} {k}"))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_by_kind_and_empties() {
        let l = Ledger::default();
        assert!(l.outstanding().is_empty());
        l.created("Fence");
        l.created("Fence");
        l.created("Buffer");
        assert_eq!(l.live(), 3);
        assert_eq!(l.outstanding(), ["1 Buffer", "2 Fence"]);
        l.destroyed("Fence");
        l.destroyed("Buffer");
        assert_eq!(l.outstanding(), ["1 Fence"]);
        l.destroyed("Fence");
        assert!(l.outstanding().is_empty());
        assert_eq!(l.live(), 0);
    }
}
