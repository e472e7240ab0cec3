//! Tab. 10.1/10.2 and Fig. 10.3/10.4 (§10): regular learning and the four skill-transfer
//! strategies × metrics × N_source on Extension-of-Reach, with Single-Object start states as
//! the source tasks ([`crate::envs::SourceTasks`]).
//!
//! As in §10.1.1, the evaluation points always play greedy episodes of the target task, also
//! while the learner is still in its source stage; the source steps are part of the run's
//! learning steps.

use std::fmt::Write as _;
use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::thesis::{self, Table10Row};
use super::{footer, mean_se};
use crate::linear::{self, LinearConfig, LinearError, TrainReport, check_rows, check_run};
use crate::linear_rl::{FeatureConfig, Params, Protocol, Repr, RunResult};
use crate::world2d::WorldConfig;
use curriculum::{CurriculumConfig, Similarity, Strategy};

/// One curriculum setting of a table row: `None` is regular learning.
pub type Scheme = Option<CurriculumConfig>;

/// The Table 10.1/10.2 experiment for one learner: regular learning and every strategy ×
/// metric × N_source on Extension-of-Reach (Target-Tool-Goal). The settings of `scaffolding
/// experiment table-10` and of `python -m scaffolding.experiments table-10` (the extension's
/// `Table10Config`), defaults included: both front ends read them from [`Default`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table10Config {
    /// FSR (Tab. 10.1) or RBF (Tab. 10.2).
    pub repr: Repr,
    /// Numbers of source tasks.
    pub n_sources: Vec<usize>,
    /// Strategies.
    pub strategies: Vec<Strategy>,
    /// Metrics of Strategies 3 and 4.
    pub similarities: Vec<Similarity>,
    /// Target world (Extension-of-Reach).
    pub world: WorldConfig,
    /// Protocol of every row.
    pub protocol: Protocol,
    /// Preset spec for every row (see [`linear::resolve_preset`]).
    pub preset: String,
    /// Sampled tasks for the clustering of Strategies 3 and 4.
    pub cluster_samples: usize,
}

impl Default for Table10Config {
    fn default() -> Self {
        Self {
            repr: Repr::Fsr,
            // The N_source column of Tab. 10.1–10.3.
            n_sources: vec![1, 15, 25, 50, 100, 5000],
            strategies: Strategy::ALL.to_vec(),
            similarities: Similarity::ALL.to_vec(),
            // Extension-of-Reach, Target-Tool-Goal, r_goal 10 (§10.1.1, the frame of §9).
            world: WorldConfig::default(),
            // 500k steps, 25 × 100 evaluation episodes, 20 runs (§10.1.1).
            protocol: Protocol::default(),
            // The parameters of `train-linear` (Table 9), as §10.1.1 keeps those of §9.
            preset: "auto".into(),
            // §10.1.2.
            cluster_samples: CurriculumConfig::default().cluster_samples,
        }
    }
}

impl Table10Config {
    /// Checks the protocol before any run.
    pub fn validate(&self) -> Result<(), LinearError> {
        Ok(self.protocol.validate()?)
    }

    /// The rows in the order they are run: regular learning, then for each N_source (in the
    /// order given) every strategy and, for 3 and 4, every metric. The report lists them in
    /// the thesis' order whatever this order; running the most telling N_source first makes
    /// an interrupted run useful.
    #[must_use]
    pub fn schemes(&self) -> Vec<Scheme> {
        let mut rows = vec![None];
        for &n_source in &self.n_sources {
            for &strategy in &self.strategies {
                let metrics: &[Similarity] = if strategy.uses_similarity() {
                    &self.similarities
                } else {
                    &[Similarity::Cosine]
                };
                for &similarity in metrics {
                    rows.push(Some(CurriculumConfig {
                        strategy,
                        similarity,
                        n_source,
                        cluster_samples: self.cluster_samples,
                        ..CurriculumConfig::default()
                    }));
                }
            }
        }
        rows
    }

    /// The `train-linear` job of a row with the parameters `params`.
    fn job(&self, scheme: Scheme, params: Params) -> LinearConfig {
        LinearConfig {
            world: self.world,
            features: FeatureConfig::thesis(self.repr),
            params,
            protocol: self.protocol,
            use_action_mask: true,
            curriculum: scheme,
        }
    }

    /// Progress units: one per evaluation point of every run of every row.
    #[must_use]
    pub fn work_units(&self) -> u64 {
        (self.schemes().len() * self.protocol.runs * self.protocol.eval_points) as u64
    }
}

/// Everything a Table 10 run produced.
#[derive(Clone, Debug, Serialize)]
pub struct Table10 {
    /// `fsr` or `rbf`.
    pub repr: String,
    /// One report per finished row, in [`Table10Config::schemes`] order.
    pub results: Vec<TrainReport>,
    /// Rows planned; more than `results.len()` while the experiment runs.
    pub rows_planned: usize,
    /// Wall-clock seconds of the experiment.
    pub wall_seconds: f64,
}

/// Runs the Table 10 experiment; `on_row` sees the table after every finished row (to save
/// partial results), `progress` is called once per evaluation point of every run.
pub fn table10(
    config: &Table10Config,
    progress: &(dyn Fn() + Sync),
    on_row: &mut dyn FnMut(&Table10),
) -> Result<Table10, LinearError> {
    let start = Instant::now();
    let (preset, params) = linear::resolve_preset(&config.preset, config.world.frame, config.repr)?;
    let schemes = config.schemes();
    let mut table = Table10 {
        repr: config.repr.name().into(),
        results: Vec::new(),
        rows_planned: schemes.len(),
        wall_seconds: 0.0,
    };
    for scheme in schemes {
        let job = config.job(scheme, params);
        table.results.push(linear::train(&job, &preset, progress)?);
        table.wall_seconds = start.elapsed().as_secs_f64();
        on_row(&table);
    }
    Ok(table)
}

/// Run `run` of row `row` (of [`Table10Config::schemes`]) alone, as [`table10`] runs it: a
/// table's runs spread over processes or machines, gathered by [`table10_from_runs`].
pub fn table10_run(
    config: &Table10Config,
    row: usize,
    run: usize,
) -> Result<RunResult, LinearError> {
    let (_, params) = linear::resolve_preset(&config.preset, config.world.frame, config.repr)?;
    let schemes = config.schemes();
    check_run(schemes.len(), config.protocol.runs, row, run)?;
    linear::train_run(&config.job(schemes[row], params), run)
}

/// The table of the runs [`table10_run`] made, row by row in [`Table10Config::schemes`]
/// order (a prefix of the rows: a partial table); the same as [`table10`]'s but for the wall
/// times, `wall_seconds` being the caller's.
pub fn table10_from_runs(
    config: &Table10Config,
    rows: Vec<Vec<RunResult>>,
    wall_seconds: f64,
) -> Result<Table10, LinearError> {
    let (preset, params) = linear::resolve_preset(&config.preset, config.world.frame, config.repr)?;
    let schemes = config.schemes();
    check_rows(schemes.len(), config.protocol.runs, &rows)?;
    let results = schemes
        .iter()
        .zip(rows)
        .map(|(&scheme, runs)| {
            let row_seconds = runs.iter().map(|r| r.wall_seconds).sum();
            linear::report(&config.job(scheme, params), &preset, runs, row_seconds)
        })
        .collect();
    Ok(Table10 {
        repr: config.repr.name().into(),
        results,
        rows_planned: schemes.len(),
        wall_seconds,
    })
}

fn strategy_number(strategy: Strategy) -> u8 {
    match strategy {
        Strategy::RandomTasks => 1,
        Strategy::RandomSet => 2,
        Strategy::ClusteredSet => 3,
        Strategy::ScaffoldedSet => 4,
    }
}

/// A scheme's place in the thesis' tables: strategy, metric, N_source.
fn thesis_order(scheme: &Scheme) -> (u8, u8, usize) {
    scheme.map_or((0, 0, 0), |c| {
        let metric = match (c.strategy.uses_similarity(), c.similarity) {
            (false, _) => 0,
            (true, Similarity::Cosine) => 1,
            (true, Similarity::Pearson) => 2,
        };
        (strategy_number(c.strategy), metric, c.n_source)
    })
}

/// The thesis row of a scheme for `repr`, if the thesis has one.
fn thesis_row(repr: &str, scheme: &Scheme) -> Option<&'static Table10Row> {
    let (strategy, metric, n_source) = scheme.map_or((0, None, 0), |c| {
        let metric = c.strategy.uses_similarity().then_some(c.similarity);
        (strategy_number(c.strategy), metric, c.n_source)
    });
    thesis::table_10(repr)
        .iter()
        .find(|r| r.strategy == strategy && r.metric == metric && r.n_source == n_source)
}

/// A row's name in file names and run keys: `regular`, `strategy-2-15`, `strategy-3-cos-15`.
#[must_use]
pub fn scheme_key(scheme: &Scheme) -> String {
    match scheme {
        None => "regular".into(),
        Some(c) if c.strategy.uses_similarity() => {
            format!(
                "{}-{}-{}",
                c.strategy.name(),
                c.similarity.name(),
                c.n_source
            )
        }
        Some(c) => format!("{}-{}", c.strategy.name(), c.n_source),
    }
}

fn scheme_label(scheme: &Scheme) -> (String, &'static str, String) {
    match scheme {
        None => ("regular learning".into(), "", "0".into()),
        Some(c) => (
            format!("Strategy {}", strategy_number(c.strategy)),
            if c.strategy.uses_similarity() {
                c.similarity.name()
            } else {
                ""
            },
            c.n_source.to_string(),
        ),
    }
}

/// The fastest row (fewest steps to the threshold, then the higher R_global), if any reached
/// it.
fn fastest(table: &Table10) -> Option<usize> {
    table
        .results
        .iter()
        .enumerate()
        .filter(|(_, r)| r.steps_to_threshold.is_some())
        .min_by(|(_, a), (_, b)| {
            a.steps_to_threshold
                .cmp(&b.steps_to_threshold)
                .then(b.r_global_mean.total_cmp(&a.r_global_mean))
        })
        .map(|(i, _)| i)
}

/// The settings of a Table 10 run that differ from §10.1.1's: the protocol's
/// ([`thesis::protocol_differences`]) and the clustering's sample size.
fn setup_differences(table: &Table10) -> Vec<String> {
    let p = table
        .results
        .first()
        .map(|r| r.protocol)
        .unwrap_or_default();
    let mut differences = thesis::protocol_differences(&p);
    let thesis_samples = CurriculumConfig::default().cluster_samples;
    let clustered = table.results.iter().filter_map(|r| r.curriculum);
    if let Some(c) = clustered
        .filter(|c| c.strategy.uses_similarity())
        .find(|c| c.cluster_samples != thesis_samples)
    {
        differences.push(format!(
            "cluster samples {} (thesis: {thesis_samples})",
            c.cluster_samples
        ));
    }
    differences
}

/// The Markdown report of a Table 10 run: every row, beside the thesis' Tab. 10.1/10.2 when
/// the run's setup is the thesis' (see `setup_differences`).
#[must_use]
pub fn table10_markdown(table: &Table10, command: &str) -> String {
    let mut out = String::new();
    let number = if table.repr == "rbf" { "10.2" } else { "10.1" };
    let differences = setup_differences(table);
    let compare = differences.is_empty();
    let best = fastest(table);
    let mut order: Vec<usize> = (0..table.results.len()).collect();
    order.sort_by_key(|&i| thesis_order(&table.results[i].curriculum));
    let (thesis_head, thesis_rule) = if compare {
        (
            " thesis R_global | thesis steps to 80 % |",
            " ---: | ---: |",
        )
    } else {
        ("", "")
    };
    writeln!(
        out,
        "### {} (Tab. {number})\n\n| scheme | metric | N_source | R_global (ours) | steps to 80 % \
         (ours) | runs ≥ 80 % | final success | source steps |{thesis_head}\n| --- | --- | ---: \
         | ---: | ---: | ---: | ---: | ---: |{thesis_rule}",
        table.repr.to_uppercase()
    )
    .unwrap();
    for i in order {
        let r = &table.results[i];
        let (scheme, metric, n) = scheme_label(&r.curriculum);
        let steps = r
            .steps_to_threshold
            .map_or("–".to_owned(), |s| format!("≈ {}k", s / 1000));
        let ours = mean_se(
            r.r_global_mean,
            (r.runs.len() > 1).then_some(r.r_global_sem),
            2,
        );
        let (steps, ours) = if best == Some(i) {
            (format!("**{steps}**"), format!("**{ours}**"))
        } else {
            (steps, ours)
        };
        write!(
            out,
            "| {scheme} | {metric} | {n} | {ours} | {steps} | {}/{} | {:.2} | {:.0} |",
            r.runs_reaching_threshold,
            r.runs.len(),
            r.final_success_rate,
            r.source_steps_mean,
        )
        .unwrap();
        if compare {
            let (thesis_r, thesis_steps) = thesis_row(&table.repr, &r.curriculum).map_or(
                ("–".to_owned(), "–".to_owned()),
                |t| {
                    (
                        mean_se(t.r_global.mean, Some(t.r_global.sem), 2),
                        t.steps_to_80_k
                            .map_or("–".to_owned(), |k| format!("≈ {k}k")),
                    )
                },
            );
            write!(out, " {thesis_r} | {thesis_steps} |").unwrap();
        }
        out.push('\n');
    }
    if table.results.len() < table.rows_planned {
        write!(
            out,
            "\n**Partial: {} of {} rows finished.**\n",
            table.results.len(),
            table.rows_planned
        )
        .unwrap();
    }
    let p = table
        .results
        .first()
        .map(|r| r.protocol)
        .unwrap_or_default();
    let mut note = "Learning steps include those on source tasks; source steps: their mean per \
         run. Bold: the fastest row."
        .to_owned();
    if !compare {
        write!(
            note,
            " {}",
            thesis::left_out_note("Tab. 10.1/10.2", &differences)
        )
        .unwrap();
    }
    out.push('\n');
    out.push_str(&footer(&p, &note, table.wall_seconds, command));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::untimed;

    #[test]
    fn runs_made_one_by_one_give_the_table_of_a_whole_run() {
        let config = Table10Config {
            n_sources: vec![2],
            strategies: vec![Strategy::RandomSet],
            protocol: Protocol {
                steps: 600,
                eval_points: 2,
                eval_episodes: 3,
                runs: 2,
                seed: 5,
                ..Protocol::default()
            },
            ..Table10Config::default()
        };
        let whole = table10(&config, &|| {}, &mut |_| {}).unwrap();
        let rows = (0..2)
            .map(|row| {
                (0..2)
                    .map(|run| table10_run(&config, row, run).unwrap())
                    .collect()
            })
            .collect();
        let gathered = table10_from_runs(&config, rows, 0.0).unwrap();
        assert_eq!(untimed(&gathered), untimed(&whole));
        assert!(table10_run(&config, 2, 0).is_err());
        assert!(table10_run(&config, 0, 2).is_err());
        assert!(table10_from_runs(&config, vec![vec![]], 0.0).is_err());
    }

    #[test]
    fn every_default_row_has_a_thesis_value() {
        let config = Table10Config::default();
        let schemes = config.schemes();
        assert_eq!(schemes.len(), 37);
        for repr in ["fsr", "rbf"] {
            for s in &schemes {
                assert!(thesis_row(repr, s).is_some(), "{s:?}");
            }
        }
    }
}
