//! The linear-learner pipelines on the tool-use world, at smoke scale: the report's contract,
//! determinism across thread counts, presets from files and the Table 9 Markdown.

use scaffolding::experiments::table9::{Table9Config, table9, table9_markdown};
use scaffolding::linear::{LinearConfig, resolve_preset, train};
use scaffolding::linear_rl::{FeatureConfig, Params, Protocol, Repr};
use scaffolding::ranking::RankingConfig;
use scaffolding::world2d::{Frame, WorldConfig};

fn smoke(repr: Repr) -> LinearConfig {
    LinearConfig {
        features: FeatureConfig::thesis(repr),
        protocol: Protocol {
            steps: 1_500,
            eval_points: 3,
            eval_episodes: 4,
            runs: 3,
            ..Protocol::default()
        },
        ..LinearConfig::default()
    }
}

fn on_threads<T: Send>(n: usize, f: impl FnOnce() -> T + Send) -> T {
    rayon::ThreadPoolBuilder::new()
        .num_threads(n)
        .build()
        .unwrap()
        .install(f)
}

#[test]
fn train_reports_the_documented_fields() {
    let report = train(&smoke(Repr::Fsr), "thesis", &|| ()).unwrap();
    let json = serde_json::to_value(&report).unwrap();
    for key in [
        "r_global_mean",
        "r_global_sem",
        "steps_to_threshold",
        "final_success_rate",
        "reward_mean",
        "success_mean",
        "eval_steps",
        "wall_seconds",
        "runs",
    ] {
        assert!(json.get(key).is_some(), "missing {key}");
    }
    assert_eq!(report.eval_steps, vec![500, 1000, 1500]);
    assert_eq!(report.features_per_action, 310);
    assert_eq!(report.weights, 310 * 11);
    assert_eq!(report.runs.len(), 3);
    let mean: f64 = report.runs.iter().map(|r| r.r_global).sum::<f64>() / 3.0;
    assert!((report.r_global_mean - mean).abs() < 1e-12);
    // ⟨R⟩ is a mean return of episodes whose only reward is r_goal = 10 on success.
    for run in &report.runs {
        for (r, s) in run.reward.iter().zip(&run.success) {
            assert!((r - 10.0 * s).abs() < 1e-9);
        }
    }
}

#[test]
fn world_runs_are_bitwise_independent_of_the_thread_count() {
    for repr in Repr::ALL {
        let config = smoke(repr);
        let bits = |threads| -> Vec<u64> {
            let report = on_threads(threads, || train(&config, "thesis", &|| ()).unwrap());
            report
                .runs
                .iter()
                .flat_map(|r| r.reward.iter().chain(&r.success))
                .map(|v| v.to_bits())
                .chain(report.runs.iter().map(|r| r.episodes))
                .collect()
        };
        assert_eq!(bits(1), bits(2), "{repr}");
    }
}

#[test]
fn presets_load_from_parameter_files_and_tune_outputs() {
    let dir = std::env::temp_dir().join(format!("linear-presets-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let params = Params {
        epsilon: 0.25,
        ..Params::default()
    };
    let plain = dir.join("plain.json");
    std::fs::write(&plain, serde_json::to_string(&params).unwrap()).unwrap();
    let tuned = dir.join("tuned.json");
    let wrapped = serde_json::json!({ "best": { "params": params, "r_global_mean": 1.0 } });
    std::fs::write(&tuned, wrapped.to_string()).unwrap();
    for file in [&plain, &tuned] {
        let (label, p) = resolve_preset(file.to_str().unwrap(), Frame::World, Repr::Fsr).unwrap();
        assert_eq!(p, params);
        assert!(label.starts_with("file:"));
    }
    let bad = dir.join("bad.json");
    std::fs::write(
        &bad,
        r#"{"epsilon": 2.0, "alpha0": 0.5, "alpha_boyan": 10, "gamma": 0.9, "lambda": 0.5}"#,
    )
    .unwrap();
    assert!(resolve_preset(bad.to_str().unwrap(), Frame::World, Repr::Fsr).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn table_9_markdown_ranks_frames_beside_the_thesis() {
    let config = Table9Config {
        frames: vec![Frame::World, Frame::TargetToolGoal],
        reprs: vec![Repr::Fsr],
        world: WorldConfig::default(),
        protocol: smoke(Repr::Fsr).protocol,
        preset: "thesis".into(),
        ranking: RankingConfig {
            repeats: 0,
            ..RankingConfig::default()
        },
    };
    let table = table9(&config, &|| ()).unwrap();
    assert_eq!(table.results.len(), 2);
    let md = table9_markdown(&table, "scaffolding experiment table-9 --runs 3");
    assert!(md.contains("### FSR (Tab. 9.1)"));
    assert!(md.contains("scaffolding experiment table-9 --runs 3"));
    // A shortened protocol measures another R_global: no thesis column, a note says why.
    assert!(!md.contains("181.37 ± 11.29"), "{md}");
    assert!(
        md.contains("The thesis' values (Tab. 9.1/9.2) are left out"),
        "{md}"
    );
    assert!(md.contains("steps "), "{md}");
    // Under the thesis' protocol its values and ranks stand beside ours.
    let mut thesis_protocol = table.clone();
    for r in &mut thesis_protocol.results {
        r.protocol.steps = scaffolding::linear_rl::Protocol::default().steps;
        r.protocol.eval_points = scaffolding::linear_rl::Protocol::default().eval_points;
    }
    let md = table9_markdown(&thesis_protocol, "scaffolding experiment table-9");
    assert!(md.contains("181.37 ± 11.29"), "{md}");
    assert!(md.contains("5.02 ± 1.26"));
    assert!(!md.contains("left out"));
}
