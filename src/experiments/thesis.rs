//! The thesis' published values that our experiments are compared with, in one place:
//! Tab. 9.1/9.2 (⟨M⟩ and R_global per frame) and Tab. 10.1/10.2 (skill transfer). The HAM
//! tables (Tab. 12.1, C.1) live with their experiments in the Python package.
//!
//! A thesis value is put beside ours only when our run measured the same quantity: the
//! settings that change what is estimated must be the thesis' ([`ranking_differences`],
//! [`protocol_differences`]). The numbers of repeats, runs and evaluation episodes may differ:
//! they change only the standard error, and every table states its n.

use curriculum::Similarity;

use crate::linear_rl::Protocol;
use crate::ranking::RankingConfig;

/// A mean and its standard error.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanSe {
    /// The mean.
    pub mean: f64,
    /// Its standard error.
    pub sem: f64,
}

const fn ms(mean: f64, sem: f64) -> MeanSe {
    MeanSe { mean, sem }
}

/// One frame of Tab. 9.1/9.2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameRow {
    /// The frame's name.
    pub frame: &'static str,
    /// ⟨M⟩ at 100 Voronoi cells (plug-in; bits, see the crate docs of `infotheory`).
    pub m_100_cells: MeanSe,
    /// ⟨M⟩ at 1000 Voronoi cells.
    pub m_1000_cells: MeanSe,
    /// R_global of the FSR learner (Tab. 9.1).
    pub r_global_fsr: MeanSe,
    /// R_global of the RBF learner (Tab. 9.2).
    pub r_global_rbf: MeanSe,
}

/// Tab. 9.1/9.2, by frame.
pub const TABLE_9: [FrameRow; 6] = [
    FrameRow {
        frame: "target-tool-goal",
        m_100_cells: ms(1.736, 0.013),
        m_1000_cells: ms(2.562, 0.123),
        r_global_fsr: ms(181.37, 11.29),
        r_global_rbf: ms(160.14, 12.31),
    },
    FrameRow {
        frame: "tool-fixpoint",
        m_100_cells: ms(1.641, 0.012),
        m_1000_cells: ms(2.507, 0.129),
        r_global_fsr: ms(67.97, 9.84),
        r_global_rbf: ms(115.14, 15.09),
    },
    FrameRow {
        frame: "goal-tool",
        m_100_cells: ms(1.684, 0.011),
        m_1000_cells: ms(2.514, 0.125),
        r_global_fsr: ms(32.34, 6.58),
        r_global_rbf: ms(15.25, 5.11),
    },
    FrameRow {
        frame: "tool-centroid",
        m_100_cells: ms(1.648, 0.011),
        m_1000_cells: ms(2.504, 0.128),
        r_global_fsr: ms(29.63, 5.62),
        r_global_rbf: ms(1.185, 0.55),
    },
    FrameRow {
        frame: "world",
        m_100_cells: ms(1.623, 0.014),
        m_1000_cells: ms(2.505, 0.130),
        r_global_fsr: ms(5.02, 1.26),
        r_global_rbf: ms(1.48, 0.54),
    },
    FrameRow {
        frame: "target-tool",
        m_100_cells: ms(1.691, 0.013),
        m_1000_cells: ms(2.519, 0.123),
        r_global_fsr: ms(3.46, 1.27),
        r_global_rbf: ms(63.09, 13.42),
    },
];

/// The Tab. 9.1/9.2 row of a frame.
#[must_use]
pub fn frame_row(frame: &str) -> Option<&'static FrameRow> {
    TABLE_9.iter().find(|r| r.frame == frame)
}

/// The thesis' ⟨M⟩ of a frame at some K, with its rank among the frames.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RankedMean {
    /// ⟨M⟩ ± SE.
    pub value: MeanSe,
    /// 1 for the largest ⟨M⟩.
    pub rank: usize,
}

/// The thesis' ⟨M⟩ of a frame at K = 100 or 1000 cells, with its rank among the frames.
#[must_use]
pub fn mutual_information(frame: &str, cells: usize) -> Option<RankedMean> {
    let at = |r: &FrameRow| match cells {
        100 => Some(r.m_100_cells),
        1000 => Some(r.m_1000_cells),
        _ => None,
    };
    let value = at(frame_row(frame)?)?;
    let rank = 1 + TABLE_9
        .iter()
        .filter(|r| at(r).is_some_and(|o| o.mean > value.mean))
        .count();
    Some(RankedMean { value, rank })
}

/// The settings of a ranking that differ from the setup of Tab. 9.1 (§9.1), each as
/// `name ours (thesis: theirs)`; empty when the thesis' ⟨M⟩ values are comparable. Any subset
/// of the thesis' K = 100 and 1000 compares; the frames must be all six, since a rank is a
/// place among them.
#[must_use]
pub fn ranking_differences(config: &RankingConfig) -> Vec<String> {
    let thesis = RankingConfig::default();
    let mut differences = Vec::new();
    let mut differ = |name: &str, ours: String, theirs: String| {
        differences.push(format!("{name} {ours} (thesis: {theirs})"));
    };
    if config.scenario != thesis.scenario {
        differ(
            "scenario",
            config.scenario.to_string(),
            thesis.scenario.to_string(),
        );
    }
    let mut frames = config.frames.clone();
    frames.sort_by_key(|f| f.name());
    frames.dedup();
    let mut all = thesis.frames.clone();
    all.sort_by_key(|f| f.name());
    if frames != all {
        let names: Vec<&str> = config.frames.iter().map(|f| f.name()).collect();
        differ("frames", names.join(","), "all six".into());
    }
    if !config.cells.iter().all(|k| thesis.cells.contains(k)) {
        differ("cells", list(&config.cells), list(&thesis.cells));
    }
    for (name, ours, theirs) in [
        ("samples", config.samples, thesis.samples),
        ("transitions", config.transitions, thesis.transitions),
    ] {
        if ours != theirs {
            differ(name, ours.to_string(), theirs.to_string());
        }
    }
    if config.mi.estimator != thesis.mi.estimator {
        differ(
            "estimator",
            config.mi.estimator.to_string(),
            thesis.mi.estimator.to_string(),
        );
    }
    if config.mi.unit != thesis.mi.unit {
        differ(
            "unit",
            config.mi.unit.to_string(),
            thesis.mi.unit.to_string(),
        );
    }
    if config.mi.min_visits != thesis.mi.min_visits {
        differ(
            "min visits",
            config.mi.min_visits.to_string(),
            thesis.mi.min_visits.to_string(),
        );
    }
    differences
}

/// The settings of a learning protocol that differ from §9.1's and §10.1.1's (500 000 steps,
/// 25 evaluation points, the 80 % threshold): R_global sums ⟨R⟩ over the evaluation points, so
/// under another protocol it is another quantity. Formatted as [`ranking_differences`].
#[must_use]
pub fn protocol_differences(protocol: &Protocol) -> Vec<String> {
    let thesis = Protocol::default();
    let mut differences = Vec::new();
    if protocol.steps != thesis.steps {
        differences.push(format!(
            "steps {} (thesis: {})",
            protocol.steps, thesis.steps
        ));
    }
    if protocol.eval_points != thesis.eval_points {
        differences.push(format!(
            "eval points {} (thesis: {})",
            protocol.eval_points, thesis.eval_points
        ));
    }
    if protocol.success_threshold != thesis.success_threshold {
        differences.push(format!(
            "success threshold {} (thesis: {})",
            protocol.success_threshold, thesis.success_threshold
        ));
    }
    differences
}

/// The sentence a report prints instead of the thesis' columns when its setup differs.
#[must_use]
pub fn left_out_note(table: &str, differences: &[String]) -> String {
    format!(
        "The thesis' values ({table}) are left out: this run differs from its setup in {}.",
        differences.join("; ")
    )
}

fn list(values: &[usize]) -> String {
    values
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

/// One row of Tab. 10.1/10.2.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table10Row {
    /// The strategy's number (§7.2), 0 for regular learning.
    pub strategy: u8,
    /// The similarity metric of Strategies 3 and 4 (`None` for the others).
    pub metric: Option<Similarity>,
    /// Source tasks (0 for regular learning).
    pub n_source: usize,
    /// R_global.
    pub r_global: MeanSe,
    /// Learning steps to 80 % success in thousands, read off the thesis' curves (`None`:
    /// the table's "–").
    pub steps_to_80_k: Option<u32>,
}

const fn row(
    strategy: u8,
    metric: Option<Similarity>,
    n_source: usize,
    mean: f64,
    sem: f64,
    steps_to_80_k: Option<u32>,
) -> Table10Row {
    Table10Row {
        strategy,
        metric,
        n_source,
        r_global: ms(mean, sem),
        steps_to_80_k,
    }
}

use Similarity::{Cosine as C, Pearson as P};

/// Tab. 10.1 (FSR).
pub const TABLE_10_1: [Table10Row; 37] = [
    row(0, None, 0, 181.37, 11.29, Some(200)),
    row(1, None, 1, 197.99, 8.83, Some(140)),
    row(1, None, 15, 210.03, 4.69, Some(80)),
    row(1, None, 25, 209.97, 5.07, Some(80)),
    row(1, None, 50, 203.51, 4.93, Some(100)),
    row(1, None, 100, 196.62, 6.94, Some(160)),
    row(1, None, 5000, 5.85, 2.47, None),
    row(2, None, 1, 188.72, 10.31, Some(160)),
    row(2, None, 15, 210.47, 4.84, Some(60)),
    row(2, None, 25, 210.44, 5.37, Some(60)),
    row(2, None, 50, 202.795, 5.46, Some(100)),
    row(2, None, 100, 195.15, 6.43, Some(120)),
    row(2, None, 5000, 5.87, 2.26, None),
    row(3, Some(C), 1, 197.14, 8.95, Some(140)),
    row(3, Some(C), 15, 206.03, 7.75, Some(100)),
    row(3, Some(C), 25, 203.49, 9.04, Some(130)),
    row(3, Some(C), 50, 201.49, 7.54, Some(70)),
    row(3, Some(C), 100, 194.89, 7.34, Some(100)),
    row(3, Some(C), 5000, 5.645, 2.45, None),
    row(3, Some(P), 1, 192.47, 10.69, Some(200)),
    row(3, Some(P), 15, 198.50, 9.28, Some(140)),
    row(3, Some(P), 25, 206.83, 5.78, Some(100)),
    row(3, Some(P), 50, 205.61, 6.94, Some(110)),
    row(3, Some(P), 100, 198.80, 6.46, Some(120)),
    row(3, Some(P), 5000, 8.74, 4.14, None),
    row(4, Some(C), 1, 197.14, 8.95, Some(140)),
    row(4, Some(C), 15, 192.55, 10.86, Some(220)),
    row(4, Some(C), 25, 206.64, 5.77, Some(80)),
    row(4, Some(C), 50, 201.55, 7.79, Some(160)),
    row(4, Some(C), 100, 195.54, 6.92, Some(180)),
    row(4, Some(C), 5000, 8.905, 3.60, None),
    row(4, Some(P), 1, 192.47, 10.69, Some(200)),
    row(4, Some(P), 15, 209.85, 5.98, Some(100)),
    row(4, Some(P), 25, 210.95, 4.46, Some(70)),
    row(4, Some(P), 50, 205.40, 5.44, Some(80)),
    row(4, Some(P), 100, 192.46, 8.63, Some(160)),
    row(4, Some(P), 5000, 6.075, 2.31, None),
];

/// Tab. 10.2 (RBF).
pub const TABLE_10_2: [Table10Row; 37] = [
    row(0, None, 0, 160.14, 12.31, Some(260)),
    row(1, None, 1, 173.33, 17.64, Some(280)),
    row(1, None, 15, 204.67, 9.88, Some(160)),
    row(1, None, 25, 205.73, 9.20, Some(140)),
    row(1, None, 50, 199.5, 12.00, Some(170)),
    row(1, None, 100, 200.81, 12.12, Some(140)),
    row(1, None, 5000, 141.74, 11.08, Some(420)),
    row(2, None, 1, 188.79, 12.97, Some(260)),
    row(2, None, 15, 212.24, 8.34, Some(100)),
    row(2, None, 25, 205.63, 11.16, Some(100)),
    row(2, None, 50, 213.44, 7.65, Some(120)),
    row(2, None, 100, 210.94, 7.79, Some(100)),
    row(2, None, 5000, 140.595, 11.85, None),
    row(3, Some(C), 1, 185.58, 16.11, Some(260)),
    row(3, Some(C), 15, 209.03, 9.67, Some(140)),
    row(3, Some(C), 25, 212.61, 7.35, Some(100)),
    row(3, Some(C), 50, 188.75, 16.86, Some(180)),
    row(3, Some(C), 100, 214.99, 8.14, Some(80)),
    row(3, Some(C), 5000, 126.22, 11.81, None),
    row(3, Some(P), 1, 156.87, 17.63, Some(320)),
    row(3, Some(P), 15, 190.78, 14.94, Some(180)),
    row(3, Some(P), 25, 187.38, 13.71, Some(200)),
    row(3, Some(P), 50, 216.57, 7.06, Some(90)),
    row(3, Some(P), 100, 209.29, 9.64, Some(110)),
    row(3, Some(P), 5000, 150.37, 11.75, Some(260)),
    row(4, Some(C), 1, 185.58, 16.11, Some(260)),
    row(4, Some(C), 15, 195.94, 15.40, Some(180)),
    row(4, Some(C), 25, 185.00, 17.64, Some(280)),
    row(4, Some(C), 50, 208.70, 11.06, Some(100)),
    row(4, Some(C), 100, 218.17, 6.94, Some(90)),
    row(4, Some(C), 5000, 118.425, 15.14, None),
    row(4, Some(P), 1, 156.87, 17.63, Some(320)),
    row(4, Some(P), 15, 206.60, 9.44, Some(120)),
    row(4, Some(P), 25, 216.62, 7.57, Some(60)),
    row(4, Some(P), 50, 218.14, 7.67, Some(60)),
    row(4, Some(P), 100, 213.65, 7.86, Some(100)),
    row(4, Some(P), 5000, 151.15, 9.71, Some(240)),
];

/// Tab. 10.1 (`fsr`) or Tab. 10.2 (`rbf`).
#[must_use]
pub fn table_10(repr: &str) -> &'static [Table10Row] {
    if repr == "rbf" {
        &TABLE_10_2
    } else {
        &TABLE_10_1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mutual_information_ranks_the_frames_as_tab_9_1() {
        let best = mutual_information("target-tool-goal", 100).unwrap();
        assert_eq!((best.value, best.rank), (ms(1.736, 0.013), 1));
        assert_eq!(mutual_information("world", 100).unwrap().rank, 6);
        assert_eq!(mutual_information("tool-centroid", 1000).unwrap().rank, 6);
        assert!(mutual_information("world", 50).is_none());
        assert!(mutual_information("polar", 100).is_none());
    }

    #[test]
    fn only_settings_that_change_the_estimate_prevent_a_comparison() {
        use crate::world2d::Frame;
        let thesis = RankingConfig::default();
        assert!(ranking_differences(&thesis).is_empty());
        let fewer = RankingConfig {
            repeats: 2,
            cells: vec![1000],
            frames: Frame::ALL.iter().rev().copied().collect(),
            ..RankingConfig::default()
        };
        assert!(ranking_differences(&fewer).is_empty());
        let small = RankingConfig {
            cells: vec![20],
            samples: 2000,
            frames: vec![Frame::World],
            ..RankingConfig::default()
        };
        assert_eq!(
            ranking_differences(&small),
            [
                "frames world (thesis: all six)",
                "cells 20 (thesis: 100,1000)",
                "samples 2000 (thesis: 50000)"
            ]
        );
        let short = Protocol {
            steps: 1000,
            runs: 1,
            eval_episodes: 3,
            ..Protocol::default()
        };
        assert_eq!(
            protocol_differences(&short),
            ["steps 1000 (thesis: 500000)"]
        );
        let runs = Protocol {
            runs: 3,
            ..Protocol::default()
        };
        assert!(protocol_differences(&runs).is_empty());
    }
}
