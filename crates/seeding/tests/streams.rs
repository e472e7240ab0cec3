//! Distinct stream paths give distinct seeds, and paths compose.

use std::collections::HashSet;

use proptest::prelude::*;
use seeding::derive_seed;

/// A path of one to four components, each either small (where offset schemes collide) or any.
fn path() -> impl Strategy<Value = Vec<u64>> {
    prop::collection::vec(prop_oneof![0..2048u64, any::<u64>()], 1..5)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(4096))]

    #[test]
    fn distinct_paths_give_distinct_seeds(seed in any::<u64>(), a in path(), b in path()) {
        prop_assume!(a != b);
        prop_assert_ne!(derive_seed(seed, &a), derive_seed(seed, &b));
    }

    #[test]
    fn a_derived_seed_names_the_streams_of_the_longer_path(
        seed in any::<u64>(), a in path(), b in path(),
    ) {
        let joined: Vec<u64> = a.iter().chain(&b).copied().collect();
        prop_assert_eq!(derive_seed(derive_seed(seed, &a), &b), derive_seed(seed, &joined));
    }
}

#[test]
fn every_short_path_with_small_components_has_its_own_seed() {
    // All paths of one or two components below 1200 (1.4 million streams): the ranges where
    // `c`, `500 + i`, `1000 + f` and `1000 * i + r` used to collide.
    for seed in [0, 7, u64::MAX] {
        let mut seen = HashSet::new();
        for a in 0..1200 {
            assert!(seen.insert(derive_seed(seed, &[a])));
            for b in 0..1200 {
                assert!(
                    seen.insert(derive_seed(seed, &[a, b])),
                    "[{a}, {b}] under {seed}"
                );
            }
        }
    }
}

#[test]
fn one_component_is_the_splitmix64_mix() {
    // The first output of SplitMix64 started at 0 (the reference implementation's value).
    assert_eq!(derive_seed(0, &[0]), 0xE220_A839_7B1D_CDAF);
    assert_eq!(derive_seed(9, &[]), 9);
}
