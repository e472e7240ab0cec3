//! Mutual information between action and next state: exact values where the answer is known,
//! the sign and size of the bias corrections, bounds, exclusion of unvisited cells.

use infotheory::{Error, Estimator, MiConfig, TransitionCounts, Unit, mutual_information};
use proptest::prelude::*;
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;

fn config(estimator: Estimator) -> MiConfig {
    MiConfig {
        estimator,
        ..MiConfig::default()
    }
}

#[test]
fn distinct_deterministic_effects_give_log_of_the_action_count() {
    // 11 actions, each used equally often in each of 7 states; action a always leads from
    // state s to state (s + a) mod 13. (With unequal action frequencies the plug-in value is the
    // empirical H(A), slightly below log 11.)
    let (mut s, mut a, mut next) = (vec![], vec![], vec![]);
    for i in 0..7 * 11 * 300 {
        let (state, action) = ((i / 11) % 7, i % 11);
        s.push(state);
        a.push(action);
        next.push((state + action) % 13);
    }
    let bits = mutual_information(&s, &a, &next, 13, 11, &MiConfig::default()).unwrap();
    assert!((bits.mean - 11f64.log2()).abs() < 1e-12, "{}", bits.mean);
    assert_eq!((bits.visited, bits.excluded), (7, 6));
    for cell in bits.per_state.iter().flatten() {
        // The next state is a function of the action: no uncertainty is left.
        assert!(cell.conditional_entropy.abs() < 1e-12);
        assert!((cell.entropy - cell.mutual_information).abs() < 1e-12);
    }
    let nats = MiConfig {
        unit: Unit::Nats,
        ..MiConfig::default()
    };
    let nats = mutual_information(&s, &a, &next, 13, 11, &nats).unwrap();
    assert!((nats.mean - 11f64.ln()).abs() < 1e-12);
}

#[test]
fn corrections_shrink_the_positive_bias_of_independent_transitions() {
    // Next state independent of the action: the true MI is 0. With |A| = 11 and |S'| = 10 the
    // plug-in estimate is biased by about (11 − 1)(10 − 1) / 2N nats; Miller–Madow subtracts
    // exactly that amount when every bin is occupied, and the jackknife about as much.
    let (n_cells, per_cell) = (20u32, 5_000);
    let mut rng = Pcg64Mcg::seed_from_u64(2);
    let (mut s, mut a, mut next) = (vec![], vec![], vec![]);
    for cell in 0..n_cells {
        for _ in 0..per_cell {
            s.push(cell);
            a.push(rng.random_range(0..11u32));
            next.push(rng.random_range(0..10u32));
        }
    }
    let counts = TransitionCounts::new(&s, &a, &next, 20, 11).unwrap();
    let mean_abs = |e: Estimator| {
        let report = counts
            .mutual_information(&MiConfig {
                estimator: e,
                unit: Unit::Nats,
                min_visits: 1,
            })
            .unwrap();
        let abs: f64 = report
            .per_state
            .iter()
            .flatten()
            .map(|c| c.mutual_information.abs())
            .sum();
        (report.mean, abs / f64::from(n_cells))
    };
    let (plug_in, plug_in_abs) = mean_abs(Estimator::PlugIn);
    let (mm, mm_abs) = mean_abs(Estimator::MillerMadow);
    let (jk, jk_abs) = mean_abs(Estimator::Jackknife);
    let bias = 10.0 * 9.0 / (2.0 * f64::from(per_cell));
    // Plug-in is positive and close to the predicted bias (0.009 nats).
    assert!(
        plug_in > 0.5 * bias && plug_in < 1.5 * bias,
        "{plug_in} vs {bias}"
    );
    // All bins are occupied, so Miller–Madow is plug-in minus exactly the bias.
    assert!((plug_in - mm - bias).abs() < 1e-12, "{plug_in} {mm}");
    assert!(mm_abs < 0.5 * plug_in_abs, "{mm_abs} vs {plug_in_abs}");
    assert!(jk_abs < 0.5 * plug_in_abs, "{jk_abs} vs {plug_in_abs}");
    assert!(jk.abs() < 0.3 * plug_in, "{jk}");
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    #[test]
    fn plug_in_mi_lies_between_zero_and_log_actions(
        n_states in 1usize..20,
        n_actions in 1usize..12,
        n in 1usize..2_000,
        seed in any::<u64>(),
    ) {
        let mut rng = Pcg64Mcg::seed_from_u64(seed);
        let s: Vec<u32> = (0..n).map(|_| rng.random_range(0..n_states as u32)).collect();
        let a: Vec<u32> = (0..n).map(|_| rng.random_range(0..n_actions as u32)).collect();
        // Partly action-dependent next states.
        let next: Vec<u32> = s
            .iter()
            .zip(&a)
            .map(|(&s, &a)| {
                if rng.random_bool(0.5) { (s + a) % n_states as u32 } else { rng.random_range(0..n_states as u32) }
            })
            .collect();
        let report = mutual_information(&s, &a, &next, n_states, n_actions, &MiConfig::default()).unwrap();
        let log_a = (n_actions as f64).log2();
        let mut sum = 0.0;
        for cell in report.per_state.iter().flatten() {
            prop_assert!(cell.mutual_information >= 0.0);
            prop_assert!(cell.mutual_information <= log_a + 1e-9);
            prop_assert!(cell.conditional_entropy >= -1e-12);
            prop_assert!(cell.mutual_information <= cell.entropy + 1e-9);
            sum += cell.mutual_information;
        }
        let included = n_states - report.excluded;
        prop_assert!((report.mean - sum / included as f64).abs() < 1e-12);
        prop_assert_eq!(report.visited, included);
    }
}

#[test]
fn unvisited_and_rarely_visited_cells_are_excluded_and_counted() {
    // State 0: 4 transitions, state 1: 1 transition, states 2 and 3 unvisited.
    let s = [0, 0, 0, 0, 1];
    let a = [0, 1, 0, 1, 0];
    let next = [1, 2, 1, 2, 3];
    for estimator in [
        Estimator::PlugIn,
        Estimator::MillerMadow,
        Estimator::Jackknife,
    ] {
        let report = mutual_information(&s, &a, &next, 4, 2, &config(estimator)).unwrap();
        assert_eq!((report.visited, report.excluded), (2, 2));
        assert!(report.per_state[2].is_none() && report.per_state[3].is_none());
        // The single-visit cell gives 0 under every estimator.
        assert_eq!(report.per_state[1].unwrap().mutual_information, 0.0);
        let m0 = report.per_state[0].unwrap().mutual_information;
        assert!((report.mean - m0 / 2.0).abs() < 1e-15);
    }
    let strict = MiConfig {
        min_visits: 2,
        ..MiConfig::default()
    };
    let report = mutual_information(&s, &a, &next, 4, 2, &strict).unwrap();
    assert_eq!((report.visited, report.excluded), (2, 3));
    assert!((report.mean - 1.0).abs() < 1e-12, "one bit in state 0");
    let none = MiConfig {
        min_visits: 5,
        ..MiConfig::default()
    };
    assert_eq!(
        mutual_information(&s, &a, &next, 4, 2, &none),
        Err(Error::NoEstimableCells { min_visits: 5 })
    );
}

#[test]
fn counts_are_sparse_and_exact() {
    let counts = TransitionCounts::new(&[2, 2, 2, 0], &[1, 1, 0, 1], &[0, 0, 3, 3], 4, 2).unwrap();
    assert_eq!(counts.total(), 4);
    assert_eq!(counts.occupied_bins(), 3);
    assert_eq!(
        (0..5).map(|s| counts.visits(s)).collect::<Vec<_>>(),
        [1, 0, 3, 0, 0]
    );
}

#[test]
fn results_do_not_depend_on_thread_count() {
    let mut rng = Pcg64Mcg::seed_from_u64(9);
    let n = 100_000;
    let s: Vec<u32> = (0..n).map(|_| rng.random_range(0..1000)).collect();
    let a: Vec<u32> = (0..n).map(|_| rng.random_range(0..11)).collect();
    let next: Vec<u32> = s
        .iter()
        .zip(&a)
        .map(|(&s, &a)| (s * 7 + a / 3) % 1000)
        .collect();
    for estimator in [
        Estimator::PlugIn,
        Estimator::MillerMadow,
        Estimator::Jackknife,
    ] {
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| {
                    mutual_information(&s, &a, &next, 1000, 11, &config(estimator)).unwrap()
                })
        };
        let (one, two) = (run(1), run(2));
        assert_eq!(one.mean.to_bits(), two.mean.to_bits());
        assert_eq!(one, two);
    }
}

#[test]
fn bad_input_is_an_error() {
    let c = MiConfig::default();
    assert_eq!(
        mutual_information(&[], &[], &[], 2, 2, &c),
        Err(Error::Empty { what: "states" })
    );
    assert_eq!(
        mutual_information(&[0], &[0], &[0], 0, 2, &c),
        Err(Error::Zero { what: "n_states" })
    );
    assert_eq!(
        mutual_information(&[0], &[0], &[0], 2, 0, &c),
        Err(Error::Zero { what: "n_actions" })
    );
    assert!(matches!(
        mutual_information(&[0, 1], &[0], &[0, 1], 2, 2, &c),
        Err(Error::LengthMismatch {
            what: "actions",
            ..
        })
    ));
    assert_eq!(
        mutual_information(&[0, 1], &[0, 2], &[0, 1], 2, 2, &c),
        Err(Error::IndexOutOfRange {
            what: "actions",
            position: 1,
            value: 2,
            bound: 2
        })
    );
    assert!(matches!(
        mutual_information(&[0], &[0], &[5], 2, 2, &c),
        Err(Error::IndexOutOfRange {
            what: "next_states",
            ..
        })
    ));
    assert!(matches!(
        mutual_information(&[0], &[0], &[0], 1 << 22, 1 << 21, &c),
        Err(Error::TooLarge { .. })
    ));
    let zero = MiConfig { min_visits: 0, ..c };
    assert!(matches!(
        mutual_information(&[0], &[0], &[0], 1, 1, &zero),
        Err(Error::InvalidConfig {
            what: "min_visits",
            ..
        })
    ));
}
