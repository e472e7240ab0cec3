//! The feature maps on hand-computed states of the thesis sensor (App. B.1.1).

use linear_rl::{Dimension, Error, FeatureConfig, FeatureMap, FsrConfig, RbfConfig, Repr};

/// s_dist = (|M1T|, |M2T|, |M3T|, |M1O|, |M2O|, |M3O|, L) with M2 selected.
const STATE: [f32; 11] = [0.0, 7.5, 29.99, 3.0, 21.0, 100.0, 0.0, 0.0, 0.0, 1.0, 0.0];

#[test]
fn fsr_has_310_features_and_one_active_bin_per_dimension() {
    let map = FeatureMap::new(&FeatureConfig::thesis(Repr::Fsr)).unwrap();
    assert_eq!(map.len(), 6 * 50 + 5 * 2);
    let phi = map.encode(&STATE).unwrap();
    let active: Vec<usize> = (0..phi.len()).filter(|&i| phi[i] == 1.0).collect();
    assert!(phi.iter().all(|&v| v == 0.0 || v == 1.0));
    // Target distances: 50 bins of 0.6 over [0, 30]; origin distances: 50 bins of
    // 15√2/50 ≈ 0.4243 over [0, 21.21]; 100 is clamped into the last bin.
    let expected = [
        0,
        50 + 12,
        100 + 49,
        150 + 7,
        200 + 49,
        250 + 49,
        300,
        302,
        304,
        306 + 1,
        308,
    ];
    assert_eq!(active, expected);
}

#[test]
fn rbf_grid_is_normalised_and_the_binary_part_stays_binary() {
    let map = FeatureMap::new(&FeatureConfig::thesis(Repr::Rbf)).unwrap();
    assert_eq!(map.len(), 5 * 5 * 5 * 3 * 3 * 3 + 10);
    let phi = map.encode(&STATE).unwrap();
    let (grid, binary) = phi.split_at(3375);
    assert!((grid.iter().sum::<f32>() - 1.0).abs() < 1e-5);
    assert_eq!(binary, &[1.0, 0.0, 1.0, 0.0, 1.0, 0.0, 0.0, 1.0, 1.0, 0.0]);
    // The nearest centres are 0, 7.5, 30 (of 0, 7.5, …, 30) and 0, 21.2, 21.2 (of 0, 10.6,
    // 21.2; 100 is nearest to 21.2): grid index (0, 1, 4, 0, 2, 2), last component fastest.
    let index = [0, 1, 4, 0, 2, 2];
    let radix = [5, 5, 5, 3, 3, 3];
    let dominant = index.iter().zip(radix).fold(0, |acc, (&i, n)| acc * n + i);
    let (argmax, _) = grid
        .iter()
        .enumerate()
        .fold((0, 0.0), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
    assert_eq!(argmax, dominant);
    // The fourth component (3.0) lies between centres 0 and 10.6: weight e^(−4.5) vs
    // e^(−28.9) — normalised per component, ≈ 1 − 2.5e−11 on centre 0.
    assert!(grid[dominant] > 0.95);
}

#[test]
fn a_single_rbf_component_matches_the_normalised_formula() {
    let config = FeatureConfig::Rbf(RbfConfig {
        continuous: vec![Dimension {
            low: 0.0,
            high: 2.0,
            count: 3,
        }],
        sigma: 1.0,
        binary: 0,
    });
    let phi = FeatureMap::new(&config).unwrap().encode(&[0.5]).unwrap();
    let g = [0.5f64, 0.5, 1.5].map(|d| (-d * d / 2.0).exp());
    let sum: f64 = g.iter().sum();
    for (v, gi) in phi.iter().zip(g) {
        assert!((f64::from(*v) - gi / sum).abs() < 1e-6);
    }
}

#[test]
fn bad_configurations_and_observations_are_errors() {
    let zero_bins = FeatureConfig::Fsr(FsrConfig {
        continuous: vec![Dimension {
            low: 0.0,
            high: 1.0,
            count: 0,
        }],
        binary: 0,
    });
    assert!(matches!(
        FeatureMap::new(&zero_bins),
        Err(Error::InvalidFeatures(_))
    ));
    let bad_sigma = FeatureConfig::Rbf(RbfConfig {
        sigma: 0.0,
        ..RbfConfig::default()
    });
    assert!(matches!(
        FeatureMap::new(&bad_sigma),
        Err(Error::InvalidFeatures(_))
    ));
    let map = FeatureMap::new(&FeatureConfig::thesis(Repr::Fsr)).unwrap();
    assert!(matches!(
        map.encode(&[0.0; 10]),
        Err(Error::LengthMismatch {
            expected: 11,
            found: 10,
            ..
        })
    ));
    let mut nan = STATE;
    nan[2] = f32::NAN;
    assert!(matches!(
        map.encode(&nan),
        Err(Error::NonFiniteObservation { index: 2, .. })
    ));
}
