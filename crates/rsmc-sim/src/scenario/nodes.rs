//! The RBF node counts the library is built for. The node count is a const generic of the
//! core (arrays, no allocation), so every supported count is a separate monomorphisation;
//! this one list defines both the counts that validation accepts and the dispatch to them.

/// A computation generic over the node count `N` and the regressor-filter length `M`
/// (`0` without the filter, `N` with it).
pub trait WithNodes {
    /// The result.
    type Output;
    /// Runs the computation for `N` nodes.
    fn call<const N: usize, const M: usize>(self) -> Self::Output;
}

macro_rules! node_counts {
    ($($n:literal),+) => {
        /// RBF node counts the library is built for.
        pub const SUPPORTED_NODES: &[usize] = &[$($n),+];

        /// Runs `w` for `nodes` nodes, with (`filtered`) or without the regressor filter;
        /// `None` for an unsupported count.
        pub fn dispatch<W: WithNodes>(nodes: usize, filtered: bool, w: W) -> Option<W::Output> {
            match (nodes, filtered) {
                $(
                    ($n, false) => Some(w.call::<$n, 0>()),
                    ($n, true) => Some(w.call::<$n, $n>()),
                )+
                _ => None,
            }
        }
    };
}

node_counts!(3, 5, 7, 9, 11, 13, 15, 21);

/// The one node count the batched kernel (`crate::batch`) is compiled for: the paper's
/// (eq. 5, docs/model.md). Each count compiles that kernel again for every precision, width,
/// adaptive law and instruction set — 27 copies a count, 216 for all of [`SUPPORTED_NODES`],
/// most of the crate's build — and no test ran it with another. A scenario with another count
/// runs on the scalar engine (`batch::supports` says why), and f32 lanes, which only the
/// batched kernel has, need this count (the rule on `simulation.precision`).
pub const BATCH_NODES: usize = 7;

#[cfg(test)]
mod tests {
    use super::*;

    struct Count;
    impl WithNodes for Count {
        type Output = (usize, usize);
        fn call<const N: usize, const M: usize>(self) -> (usize, usize) {
            (N, M)
        }
    }

    #[test]
    fn every_listed_count_dispatches_to_itself() {
        for &n in SUPPORTED_NODES {
            assert_eq!(dispatch(n, false, Count), Some((n, 0)));
            assert_eq!(dispatch(n, true, Count), Some((n, n)));
        }
        assert_eq!(dispatch(4, false, Count), None);
    }
}
