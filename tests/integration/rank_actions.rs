//! The action-set ranking pipeline and its input from logged transitions.

use std::path::Path;

use npyz::WriterBuilder;
use scaffolding::infotheory::{Estimator, MiConfig};
use scaffolding::logged::{LoggedError, rank_logged};
use scaffolding::ranking::{RankingConfig, rank_action_sets};
use scaffolding::world2d::Frame;

fn small() -> RankingConfig {
    RankingConfig {
        frames: vec![Frame::World, Frame::TargetToolGoal],
        cells: vec![20, 60],
        samples: 3000,
        transitions: 4000,
        repeats: 3,
        ..Default::default()
    }
}

#[test]
fn every_frame_is_ranked_at_every_cell_count() {
    let ranking = rank_action_sets(&small(), &|| {}).unwrap();
    assert_eq!(
        (ranking.unit.as_str(), ranking.estimator.as_str()),
        ("bits", "plug-in")
    );
    assert_eq!(ranking.results.len(), 4);
    for k in [20, 60] {
        let rows: Vec<_> = ranking.results.iter().filter(|r| r.cells == k).collect();
        let mut ranks: Vec<usize> = rows.iter().map(|r| r.rank).collect();
        ranks.sort_unstable();
        assert_eq!(ranks, [1, 2]);
        for r in rows {
            assert_eq!(r.values.len(), 3);
            // Plug-in MI lies between 0 and log2 of the 11 actions.
            assert!(
                r.values.iter().all(|&m| (0.0..=11f64.log2()).contains(&m)),
                "{r:?}"
            );
            assert!(r.sem.is_some_and(f64::is_finite));
        }
    }
}

#[test]
fn the_ranking_does_not_depend_on_the_thread_count() {
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        let ranking = pool.install(|| rank_action_sets(&small(), &|| {}).unwrap());
        ranking
            .results
            .iter()
            .flat_map(|r| r.values.iter().map(|v| v.to_bits()))
            .collect::<Vec<_>>()
    };
    assert_eq!(run(1), run(2));
}

#[test]
fn the_progress_callback_counts_every_unit_of_work() {
    let config = small();
    let count = std::sync::atomic::AtomicU64::new(0);
    rank_action_sets(&config, &|| {
        count.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    })
    .unwrap();
    assert_eq!(count.into_inner(), config.work_units());
}

#[test]
fn bad_configurations_are_rejected() {
    for config in [
        RankingConfig {
            frames: vec![],
            ..small()
        },
        RankingConfig {
            cells: vec![0],
            ..small()
        },
        RankingConfig {
            cells: vec![5000],
            ..small()
        },
        RankingConfig {
            repeats: 0,
            ..small()
        },
    ] {
        assert!(rank_action_sets(&config, &|| {}).is_err());
    }
}

/// Writes the four arrays of a logged-transitions file.
fn write_npz(path: &Path, state: &[f32], dim: usize, action: &[i64], next: &[f32], set: &[i64]) {
    let mut npz = npyz::npz::NpzWriter::create(path).unwrap();
    let options = zip::write::FileOptions::default;
    let n = action.len() as u64;
    let shape: Vec<u64> = if dim == 0 {
        vec![n]
    } else {
        vec![n, dim as u64]
    };
    for (name, data) in [("state", state), ("next_state", next)] {
        if dim == 0 {
            let ids: Vec<i64> = data.iter().map(|&v| v as i64).collect();
            npz.array::<i64>(name, options())
                .unwrap()
                .default_dtype()
                .shape(&shape)
                .begin_nd()
                .unwrap()
                .extend(ids)
                .unwrap();
        } else {
            npz.array::<f32>(name, options())
                .unwrap()
                .default_dtype()
                .shape(&shape)
                .begin_nd()
                .unwrap()
                .extend(data.iter().copied())
                .unwrap();
        }
    }
    for (name, data) in [("action", action), ("action_set", set)] {
        npz.array::<i64>(name, options())
            .unwrap()
            .default_dtype()
            .shape(&[n])
            .begin_nd()
            .unwrap()
            .extend(data.iter().copied())
            .unwrap();
    }
}

/// Two action sets over 4 discrete states and 4 actions: in set 0 the action decides the next
/// state, in set 1 the next state is pseudo-random and ignores it.
fn controlled_and_uncontrolled(n: usize) -> (Vec<f32>, Vec<i64>, Vec<f32>, Vec<i64>) {
    let (mut s, mut a, mut s2, mut set) = (vec![], vec![], vec![], vec![]);
    for i in 0..n {
        let (state, action) = ((i / 4) % 4, i % 4);
        for controlled in [true, false] {
            s.push(state as f32);
            a.push(action as i64);
            let noise = scaffolding::seeding::derive_seed(7, &[i as u64]) >> 62;
            s2.push(if controlled { action as u64 } else { noise } as f32);
            set.push(i64::from(!controlled));
        }
    }
    (s, a, s2, set)
}

#[test]
fn logged_discrete_transitions_rank_the_controlling_action_set_first() {
    let dir = std::env::temp_dir().join(format!("scaffolding-logged-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("discrete.npz");
    let (s, a, s2, set) = controlled_and_uncontrolled(4000);
    write_npz(&path, &s, 0, &a, &s2, &set);
    let ranking = rank_logged(&path, &[100], 3, &MiConfig::default(), 0).unwrap();
    assert_eq!(ranking.results[0].frame, "0");
    assert!(
        (ranking.results[0].mean - 2.0).abs() < 1e-9,
        "{:?}",
        ranking.results
    );
    assert!(ranking.results[1].mean < 0.05);
    let mm = MiConfig {
        estimator: Estimator::MillerMadow,
        ..Default::default()
    };
    let corrected = rank_logged(&path, &[100], 1, &mm, 0).unwrap();
    assert!(corrected.results[1].mean.abs() < ranking.results[1].mean);
}

/// Found while writing the fuzz target `npz_transitions` (`fuzz/`): ids near 2^32 made the
/// ranking allocate per state id up to the largest one and loop over every action set id below
/// the largest. The ids that occur are what counts: the same transitions with spread-out ids
/// rank as with dense ones (the same cells; the same mean up to the rounding of a different
/// summation order).
#[test]
fn logged_ids_near_the_top_of_their_range_rank_like_dense_ones() {
    let dir = std::env::temp_dir().join(format!("scaffolding-logged-ids-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (s, a, s2, set) = controlled_and_uncontrolled(1000);
    let dense = dir.join("dense.npz");
    write_npz(&dense, &s, 0, &a, &s2, &set);
    let spread = dir.join("spread.npz");
    let far = |v: &[f32]| {
        v.iter()
            .map(|&x| 4_000_000_000.0 - 1000.0 * x)
            .collect::<Vec<_>>()
    };
    let far_sets: Vec<i64> = set.iter().map(|&k| 4_000_000_000 * k + 7).collect();
    write_npz(&spread, &far(&s), 0, &a, &far(&s2), &far_sets);
    let ranking = |path| rank_logged(path, &[100], 1, &MiConfig::default(), 0).unwrap();
    let (dense, spread) = (ranking(&dense), ranking(&spread));
    let names: Vec<&str> = spread.results.iter().map(|r| r.frame.as_str()).collect();
    assert_eq!(names, ["7", "4000000007"]);
    for (d, s) in dense.results.iter().zip(&spread.results) {
        assert_eq!(d.cells, s.cells);
        assert!(
            (d.mean - s.mean).abs() <= 1e-12 * d.mean.abs(),
            "{} vs {}",
            d.mean,
            s.mean
        );
    }
}

#[test]
fn logged_continuous_transitions_are_tessellated() {
    let dir = std::env::temp_dir().join(format!("scaffolding-logged-c-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("continuous.npz");
    let (s, a, s2, set) = controlled_and_uncontrolled(2000);
    // Embed the four states as well-separated 2-D points.
    let embed = |v: &[f32]| {
        v.iter()
            .flat_map(|&x| [10.0 * x, -3.0 * x])
            .collect::<Vec<f32>>()
    };
    write_npz(&path, &embed(&s), 2, &a, &embed(&s2), &set);
    let ranking = rank_logged(&path, &[4], 2, &MiConfig::default(), 1).unwrap();
    assert_eq!(ranking.results[0].frame, "0");
    assert!((ranking.results[0].mean - 2.0).abs() < 1e-9);
}

#[test]
fn malformed_files_give_typed_errors() {
    let dir = std::env::temp_dir().join(format!("scaffolding-logged-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let garbage = dir.join("garbage.npz");
    std::fs::write(&garbage, b"not a zip archive").unwrap();
    assert!(matches!(
        rank_logged(&garbage, &[10], 1, &MiConfig::default(), 0),
        Err(LoggedError::Io { .. })
    ));

    let missing = dir.join("missing.npz");
    let mut npz = npyz::npz::NpzWriter::create(&missing).unwrap();
    npz.array::<i64>("action", zip::write::FileOptions::default())
        .unwrap()
        .default_dtype()
        .shape(&[2])
        .begin_nd()
        .unwrap()
        .extend([0, 1])
        .unwrap();
    drop(npz);
    assert!(matches!(
        rank_logged(&missing, &[10], 1, &MiConfig::default(), 0),
        Err(LoggedError::Missing {
            name: "action_set",
            ..
        })
    ));

    let negative = dir.join("negative.npz");
    write_npz(&negative, &[0.0, 1.0], 0, &[0, -1], &[1.0, 0.0], &[0, 0]);
    assert!(matches!(
        rank_logged(&negative, &[10], 1, &MiConfig::default(), 0),
        Err(LoggedError::Invalid { name: "action", .. })
    ));

    let nan = dir.join("nan.npz");
    write_npz(&nan, &[0.0, f32::NAN], 1, &[0, 1], &[1.0, 0.0], &[0, 0]);
    assert!(matches!(
        rank_logged(&nan, &[1], 1, &MiConfig::default(), 0),
        Err(LoggedError::Invalid { name: "state", .. })
    ));
}

/// Writes `arrays` (name, values as 1-D int64) uncompressed, as `numpy.savez` does.
fn write_stored(path: &Path, arrays: &[(&str, &[i64])]) {
    let mut npz = npyz::npz::NpzWriter::create(path).unwrap();
    let stored =
        zip::write::FileOptions::default().compression_method(zip::CompressionMethod::Stored);
    for (name, data) in arrays {
        npz.array::<i64>(name, stored)
            .unwrap()
            .default_dtype()
            .shape(&[data.len() as u64])
            .begin_nd()
            .unwrap()
            .extend(data.iter().copied())
            .unwrap();
    }
}

#[test]
fn the_array_whose_rows_differ_is_the_one_named() {
    let dir = crate::common::scratch("logged-rows");
    let path = dir.join("rows.npz");
    let hundred: Vec<i64> = (0..100).map(|i| i % 3).collect();
    write_stored(
        &path,
        &[
            ("state", &hundred),
            ("next_state", &hundred),
            ("action", &hundred[..99]),
            ("action_set", &hundred),
        ],
    );
    let err = rank_logged(&path, &[10], 1, &MiConfig::default(), 0).unwrap_err();
    assert!(
        matches!(
            err,
            LoggedError::Rows {
                name: "action",
                rows: 99,
                others: 100,
                ..
            }
        ),
        "{err}"
    );
    assert!(
        err.to_string()
            .contains("array `action` has 99 rows, the other arrays 100")
    );
}

#[test]
fn an_entry_that_fails_its_crc_is_refused_by_name() {
    let dir = crate::common::scratch("logged-crc");
    let path = dir.join("flipped.npz");
    let states: Vec<i64> = (0..64).map(|i| i % 5).collect();
    let actions: Vec<i64> = (0..64).map(|i| i % 2).collect();
    let sets = vec![0; 64];
    write_stored(
        &path,
        &[
            ("state", &states),
            ("next_state", &states),
            ("action", &actions),
            ("action_set", &sets),
        ],
    );
    assert!(rank_logged(&path, &[10], 1, &MiConfig::default(), 0).is_ok());
    // One flipped bit in the data of state.npy, the first entry: the archive stays readable.
    let mut bytes = std::fs::read(&path).unwrap();
    let magic = bytes.windows(6).position(|w| w == b"\x93NUMPY").unwrap();
    bytes[magic + 128 + 17] ^= 0x40;
    std::fs::write(&path, &bytes).unwrap();
    let err = rank_logged(&path, &[10], 1, &MiConfig::default(), 0).unwrap_err();
    assert!(
        matches!(&err, LoggedError::Damaged { entry, .. } if entry == "state.npy"),
        "{err}"
    );
}

#[test]
fn a_ranking_of_logged_transitions_names_its_rows_action_sets() {
    let dir = crate::common::scratch("logged-header");
    let path = dir.join("logged.npz");
    let (s, a, s2, set) = controlled_and_uncontrolled(400);
    write_npz(&path, &s, 0, &a, &s2, &set);
    for (format, header) in [("table", "| action set |"), ("csv", "action_set,cells,")] {
        let out = crate::common::scaffolding(&[
            "rank-actions",
            "--transitions",
            crate::common::path(&path),
            "--format",
            format,
            "--repeats",
            "1",
        ]);
        assert!(
            out.status.success(),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(text.starts_with(header), "{text}");
    }
}

/// Issue 39: for integer states the report gave every action set the file-wide count of state
/// ids ("16 cells" for a set that visited 4). K stays the shared state space; each set
/// reports the cells it visits itself.
#[test]
fn integer_states_report_each_action_sets_own_visited_cells() {
    let dir = crate::common::scratch("logged-visited");
    let path = dir.join("visited.npz");
    let (mut s, mut a, mut s2, mut set) = (vec![], vec![], vec![], vec![]);
    for i in 0..640 {
        let action = i % 4;
        // Set 0 stays among states 0..4, set 1 walks over all 16.
        for (id, states) in [(0, 4), (1, 16)] {
            s.push(((i / 4) % states) as f32);
            a.push(action as i64);
            s2.push(((i / 4 + action) % states) as f32);
            set.push(id);
        }
    }
    write_npz(&path, &s, 0, &a, &s2, &set);
    let ranking = rank_logged(&path, &[100], 1, &MiConfig::default(), 0).unwrap();
    for r in &ranking.results {
        assert_eq!(r.cells, 16, "K is the shared state space");
        assert_eq!(r.transitions, 640);
    }
    let visited = |id: &str| {
        let r = ranking.results.iter().find(|r| r.frame == id).unwrap();
        r.visited.clone()
    };
    assert_eq!(visited("0"), [4]);
    assert_eq!(visited("1"), [16]);
    let out = crate::common::scaffolding(&[
        "rank-actions",
        "--transitions",
        crate::common::path(&path),
        "--repeats",
        "1",
    ]);
    assert!(out.status.success());
    let table = String::from_utf8(out.stdout).unwrap();
    assert!(
        table.contains("| ⟨M⟩ 16 cells | rank | visited |"),
        "{table}"
    );
    let row = |id: &str| {
        table
            .lines()
            .find(|l| l.starts_with(&format!("| {id} |")))
            .unwrap()
            .to_owned()
    };
    assert!(row("0").ends_with("| 4 |"), "{table}");
    assert!(row("1").ends_with("| 16 |"), "{table}");
}

/// Continuous states report the cells each repeat visits, at most K, and the transitions.
#[test]
fn our_ranking_reports_visited_cells_per_repeat() {
    let config = small();
    let ranking = rank_action_sets(&config, &|| {}).unwrap();
    for r in &ranking.results {
        assert_eq!(r.visited.len(), config.repeats);
        assert!(
            r.visited.iter().all(|&v| (1..=r.cells).contains(&v)),
            "{r:?}"
        );
        assert_eq!(r.transitions, config.transitions);
        assert!(r.visits_per_cell() >= config.transitions as f64 / r.cells as f64);
    }
}

/// Four action sets over four actions, each logging every action (a consistent file), with
/// `damage` applied to the arrays (action, action_set) before writing.
fn consistent_with(dir: &Path, name: &str, damage: impl FnOnce(&mut [i64], &mut [i64])) -> String {
    let path = dir.join(name);
    let n = 256;
    let s: Vec<f32> = (0..n).map(|i| (i % 7) as f32).collect();
    let s2: Vec<f32> = (0..n).map(|i| ((i + 3) % 7) as f32).collect();
    let mut a: Vec<i64> = (0..n).map(|i| i % 4).collect();
    let mut set: Vec<i64> = (0..n).map(|i| (i / 4) % 4).collect();
    damage(&mut a, &mut set);
    write_npz(&path, &s, 0, &a, &s2, &set);
    path.to_str().unwrap().to_owned()
}

/// Issue 39: a damaged row (a bogus set id such as 4194304001, or a bogus action value) was
/// ranked as data. Every action set must log every action 0..A; a file that does not is an
/// error naming the entry, the set and the actions it misses.
#[test]
fn action_sets_that_miss_actions_are_refused_naming_the_entry() {
    let dir = crate::common::scratch("logged-consistent");
    let rank = |path: &str| rank_logged(Path::new(path), &[10], 1, &MiConfig::default(), 0);
    let fine = consistent_with(&dir, "fine.npz", |_, _| {});
    assert!(rank(&fine).is_ok());

    let bogus_set = consistent_with(&dir, "set.npz", |_, set| set[17] = 4_194_304_001);
    let err = rank(&bogus_set).unwrap_err();
    assert!(
        matches!(
            &err,
            LoggedError::Inconsistent { entry: "action_set", set: 4_194_304_001, missing_count: 3, missing, actions: 4, .. }
                if missing == &[0, 2, 3]
        ),
        "{err}"
    );
    let text = err.to_string();
    assert!(
        text.contains("`action_set`") && text.contains("4194304001"),
        "{text}"
    );

    let bogus_action = consistent_with(&dir, "action.npz", |a, _| a[9] = 4_194_304_001);
    let err = rank(&bogus_action).unwrap_err();
    assert!(
        matches!(
            &err,
            LoggedError::Inconsistent { entry: "action", set: 0, missing, actions: 4_194_304_002, .. }
                if missing == &[4, 5, 6]
        ),
        "{err}"
    );

    // One set that never logs action 2: its set id is named.
    let gap = consistent_with(&dir, "gap.npz", |a, set| {
        for (a, set) in a.iter_mut().zip(set.iter()) {
            if *set == 3 && *a == 2 {
                *a = 1;
            }
        }
    });
    let err = rank(&gap).unwrap_err();
    assert!(
        matches!(&err, LoggedError::Inconsistent { entry: "action_set", set: 3, missing, .. } if missing == &[2]),
        "{err}"
    );

    for path in [&bogus_set, &bogus_action, &gap] {
        let out = crate::common::scaffolding(&["rank-actions", "--transitions", path]);
        assert_eq!(out.status.code(), Some(2), "{path}");
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert!(stderr.contains("never logs"), "{stderr}");
    }
}
