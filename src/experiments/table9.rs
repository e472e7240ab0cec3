//! Tab. 9.1/9.2 and Fig. 9.2/9.3 (§9): every frame with FSR and RBF on Extension-of-Reach,
//! ranked by R_global, beside the mutual-information ranking.

use std::time::Instant;

use serde::{Deserialize, Serialize};

use super::{footer, mean_se, over, thesis};
use crate::linear::{
    LinearConfig, LinearError, TrainReport, check_rows, check_run, resolve_preset, train,
};
use crate::linear_rl::{FeatureConfig, Protocol, Repr, RunResult};
use crate::ranking::{Ranking, RankingConfig, rank_action_sets};
use crate::world2d::{Frame, WorldConfig};

/// The Table 9 experiment: every frame with both representations on Extension-of-Reach,
/// ranked by R_global, beside the mutual-information ranking. The settings of `scaffolding
/// experiment table-9` and of `python -m scaffolding.experiments table-9` (the extension's
/// `Table9Config`), defaults included: both front ends read them from [`Default`].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table9Config {
    /// Frames to train.
    pub frames: Vec<Frame>,
    /// Representations to train.
    pub reprs: Vec<Repr>,
    /// World settings (the frame is replaced per row).
    pub world: WorldConfig,
    /// Protocol of every training job.
    pub protocol: Protocol,
    /// Preset spec for every job (see [`resolve_preset`]; a file applies to all).
    pub preset: String,
    /// The mutual-information ranking to put beside it: its `repeats`, `samples` and
    /// `transitions` are `--mi-repeats`, `--mi-samples` and `--mi-transitions` (0 repeats skip
    /// it), its seed is the protocol's ([`Table9Config::ranking`]).
    pub ranking: RankingConfig,
}

impl Default for Table9Config {
    fn default() -> Self {
        Self {
            // All six frames of Fig. 9.1.
            frames: Frame::ALL.to_vec(),
            // Tab. 9.1 (FSR) and Tab. 9.2 (RBF).
            reprs: Repr::ALL.to_vec(),
            // Extension-of-Reach, r_goal 10, noise 0.1, 100 steps (§9.1).
            world: WorldConfig::default(),
            // 500k steps, 25 × 100 evaluation episodes, 20 runs (§9.1).
            protocol: Protocol::default(),
            // Our parameters (the thesis' do not transfer, see `TUNED`).
            preset: "auto".into(),
            // The thesis' ranking setup (K = 100 and 1000, 10 repeats), as `rank-actions`'.
            ranking: RankingConfig::default(),
        }
    }
}

impl Table9Config {
    /// The rows in run order: every frame for each representation in turn.
    #[must_use]
    pub fn rows(&self) -> Vec<(Repr, Frame)> {
        let frames = |&repr| self.frames.iter().map(move |&frame| (repr, frame));
        self.reprs.iter().flat_map(frames).collect()
    }

    /// The ranking the table computes, seeded by the protocol's seed; `None` with 0 repeats.
    #[must_use]
    pub fn ranking(&self) -> Option<RankingConfig> {
        (self.ranking.repeats > 0).then(|| RankingConfig {
            seed: self.protocol.seed,
            ..self.ranking.clone()
        })
    }

    /// Checks the protocol and the ranking before any run.
    pub fn validate(&self) -> Result<(), LinearError> {
        self.protocol.validate()?;
        if let Some(ranking) = self.ranking() {
            ranking.validate()?;
        }
        Ok(())
    }

    /// The `train-linear` job of a row and its preset's label.
    fn job(&self, (repr, frame): (Repr, Frame)) -> Result<(String, LinearConfig), LinearError> {
        let (preset, params) = resolve_preset(&self.preset, frame, repr)?;
        let job = LinearConfig {
            world: WorldConfig {
                frame,
                ..self.world
            },
            features: FeatureConfig::thesis(repr),
            params,
            protocol: self.protocol,
            use_action_mask: true,
            curriculum: None,
        };
        Ok((preset, job))
    }

    /// Progress units: one per evaluation point of every run, plus the ranking's.
    #[must_use]
    pub fn work_units(&self) -> u64 {
        let train = self.frames.len() * self.reprs.len() * self.protocol.runs;
        (train * self.protocol.eval_points) as u64
            + self.ranking().as_ref().map_or(0, RankingConfig::work_units)
    }
}

/// Everything the Table 9 experiment produced.
#[derive(Clone, Debug, Serialize)]
pub struct Table9 {
    /// One report per representation and frame, in configuration order.
    pub results: Vec<TrainReport>,
    /// The mutual-information ranking, if computed.
    pub ranking: Option<Ranking>,
    /// Wall-clock seconds of the whole experiment.
    pub wall_seconds: f64,
}

/// Runs the Table 9 experiment.
pub fn table9(config: &Table9Config, progress: &(dyn Fn() + Sync)) -> Result<Table9, LinearError> {
    let start = Instant::now();
    let mut results = Vec::new();
    for row in config.rows() {
        let (preset, job) = config.job(row)?;
        results.push(train(&job, &preset, progress)?);
    }
    let ranking = match &config.ranking() {
        Some(r) => Some(rank_action_sets(r, progress)?),
        None => None,
    };
    Ok(Table9 {
        results,
        ranking,
        wall_seconds: start.elapsed().as_secs_f64(),
    })
}

/// Run `run` of row `row` (of [`Table9Config::rows`]) alone, as [`table9`] runs it: a table's
/// runs spread over processes or machines, gathered by [`table9_from_runs`].
pub fn table9_run(config: &Table9Config, row: usize, run: usize) -> Result<RunResult, LinearError> {
    let rows = config.rows();
    check_run(rows.len(), config.protocol.runs, row, run)?;
    let (_, job) = config.job(rows[row])?;
    crate::linear::train_run(&job, run)
}

/// The mutual-information ranking of the table, if it has one, as [`table9`] computes it.
pub fn table9_ranking(config: &Table9Config) -> Result<Option<Ranking>, LinearError> {
    config
        .ranking()
        .map(|r| rank_action_sets(&r, &|| {}))
        .transpose()
        .map_err(LinearError::from)
}

/// The table of the runs [`table9_run`] made, row by row (a prefix of the rows), and the
/// ranking of [`table9_ranking`]; the same as [`table9`]'s but for the wall times,
/// `wall_seconds` being the caller's.
pub fn table9_from_runs(
    config: &Table9Config,
    rows: Vec<Vec<RunResult>>,
    ranking: Option<Ranking>,
    wall_seconds: f64,
) -> Result<Table9, LinearError> {
    let planned = config.rows();
    check_rows(planned.len(), config.protocol.runs, &rows)?;
    let mut results = Vec::new();
    for (&row, runs) in planned.iter().zip(rows) {
        let (preset, job) = config.job(row)?;
        let row_seconds = runs.iter().map(|r| r.wall_seconds).sum();
        results.push(crate::linear::report(&job, &preset, runs, row_seconds));
    }
    Ok(Table9 {
        results,
        ranking,
        wall_seconds,
    })
}

/// 1-based ranks of `values` (largest first; ties share the better rank).
fn ranks(values: &[f64]) -> Vec<usize> {
    values
        .iter()
        .map(|v| 1 + values.iter().filter(|w| *w > v).count())
        .collect()
}

/// The Markdown report of a Table 9 run: per representation, frames ordered by our R_global,
/// with the thesis' R_global and rank when the protocol is the thesis'
/// ([`thesis::protocol_differences`]; our rank marked † where it differs), steps to the
/// threshold, and ⟨M⟩ with its rank per K.
#[must_use]
pub fn table9_markdown(table: &Table9, command: &str) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let cells: Vec<usize> = table.ranking.as_ref().map_or_else(Vec::new, |r| {
        let mut c: Vec<usize> = r.results.iter().map(|x| x.cells).collect();
        c.dedup();
        c
    });
    let p = table
        .results
        .first()
        .map(|r| r.protocol)
        .unwrap_or_default();
    let differences = thesis::protocol_differences(&p);
    let compare = differences.is_empty();
    let mut reprs: Vec<&str> = table.results.iter().map(|r| r.repr.as_str()).collect();
    reprs.dedup();
    for repr in reprs {
        let rows: Vec<&TrainReport> = table.results.iter().filter(|r| r.repr == repr).collect();
        let ours = ranks(&rows.iter().map(|r| r.r_global_mean).collect::<Vec<_>>());
        let thesis_of = |frame: &str| {
            thesis::frame_row(frame).map(|t| {
                if repr == "fsr" {
                    t.r_global_fsr
                } else {
                    t.r_global_rbf
                }
            })
        };
        let thesis_values: Vec<f64> = rows
            .iter()
            .map(|r| thesis_of(&r.frame).map_or(f64::NAN, |t| t.mean))
            .collect();
        let thesis_ranks = ranks(&thesis_values);
        let table_no = if repr == "fsr" { "9.1" } else { "9.2" };
        writeln!(out, "### {} (Tab. {table_no})\n", repr.to_uppercase()).unwrap();
        let mut head = "| frame | R_global (ours) | rank |".to_owned();
        let mut rule = "| --- | ---: | ---: |".to_owned();
        if compare {
            head.push_str(" thesis R_global | thesis rank |");
            rule.push_str(" ---: | ---: |");
        }
        head.push_str(" steps to 80 % | runs ≥ 80 % | final success | preset |");
        rule.push_str(" ---: | ---: | ---: | --- |");
        for k in &cells {
            write!(head, " ⟨M⟩ {k} cells | M rank |").unwrap();
            rule.push_str(" ---: | ---: |");
        }
        writeln!(out, "{head}\n{rule}").unwrap();
        let mut order: Vec<usize> = (0..rows.len()).collect();
        order.sort_by_key(|&i| ours[i]);
        for i in order {
            let r = rows[i];
            let sem = (r.runs.len() > 1).then_some(r.r_global_sem);
            write!(
                out,
                "| {} | {} |",
                r.frame,
                mean_se(r.r_global_mean, sem, 2)
            )
            .unwrap();
            if compare {
                let value = thesis_of(&r.frame)
                    .map_or("–".to_owned(), |t| mean_se(t.mean, Some(t.sem), 2));
                let mark = if ours[i] == thesis_ranks[i] {
                    ""
                } else {
                    " †"
                };
                write!(out, " {}{mark} | {value} | {} |", ours[i], thesis_ranks[i]).unwrap();
            } else {
                write!(out, " {} |", ours[i]).unwrap();
            }
            let steps = r
                .steps_to_threshold
                .map_or("never".to_owned(), |s| s.to_string());
            write!(
                out,
                " {steps} | {}/{} | {:.2} | {} |",
                r.runs_reaching_threshold,
                r.runs.len(),
                r.final_success_rate,
                r.preset
            )
            .unwrap();
            for &k in &cells {
                let m = table.ranking.as_ref().and_then(|rk| {
                    rk.results
                        .iter()
                        .find(|x| x.frame == r.frame && x.cells == k)
                });
                match m {
                    Some(m) => {
                        write!(out, " {} | {} |", mean_se(m.mean, m.sem, 3), m.rank).unwrap()
                    }
                    None => out.push_str(" – | – |"),
                }
            }
            out.push('\n');
        }
        out.push('\n');
    }
    let ranking = table.ranking.as_ref();
    let mut note = match ranking {
        Some(r) => format!(
            "⟨M⟩ in {} ({} estimator), {}.",
            r.unit,
            r.estimator,
            over(r.results.first().map_or(0, |x| x.values.len()), "repeat")
        ),
        None => String::new(),
    };
    if compare {
        note.push_str(" †: our rank differs from the thesis'.");
    } else {
        write!(
            note,
            " {}",
            thesis::left_out_note("Tab. 9.1/9.2", &differences)
        )
        .unwrap();
    }
    out.push_str(&footer(&p, note.trim_start(), table.wall_seconds, command));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiments::untimed;

    #[test]
    fn runs_made_one_by_one_give_the_table_of_a_whole_run() {
        let config = Table9Config {
            frames: vec![Frame::World, Frame::TargetToolGoal],
            reprs: vec![Repr::Fsr],
            protocol: Protocol {
                steps: 600,
                eval_points: 2,
                eval_episodes: 3,
                runs: 2,
                seed: 5,
                ..Protocol::default()
            },
            ranking: RankingConfig {
                repeats: 2,
                samples: 300,
                transitions: 500,
                cells: vec![20],
                ..RankingConfig::default()
            },
            ..Table9Config::default()
        };
        let whole = table9(&config, &|| {}).unwrap();
        let rows = (0..2)
            .map(|row| {
                (0..2)
                    .map(|run| table9_run(&config, row, run).unwrap())
                    .collect()
            })
            .collect();
        let ranking = table9_ranking(&config).unwrap();
        let gathered = table9_from_runs(&config, rows, ranking, 0.0).unwrap();
        assert_eq!(untimed(&gathered), untimed(&whole));
        assert!(table9_run(&config, 2, 0).is_err());
    }

    #[test]
    fn ranks_share_ties() {
        assert_eq!(ranks(&[3.0, 5.0, 3.0, 1.0]), vec![2, 1, 2, 4]);
    }
}
