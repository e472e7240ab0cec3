//! The perceptive-acting scaffold (§4, §9.1): rank the world's action sets (coordinate frames)
//! by the average mutual information between action and next state.
//!
//! One repeat of the pipeline:
//!
//! 1. take `samples` configurations of target, tool and selected location and their
//!    distance-sensor vectors: by default states that random walks of the scenario visit
//!    ([`Placements`]; `docs/results/rank-actions-readings.md` measured the readings of §4.2
//!    and §9.1 against Tab. 9.1 and chose this one);
//! 2. standardise every dimension (zero mean, unit variance over the sample) and cluster the
//!    vectors with K-Means into K cells for every requested K (Voronoi tessellation);
//! 3. for every frame, count `transitions` transitions `(s, a, s')` of the random policy that
//!    picks uniformly among the actions that can change the state, A(s) of §8.3.1 (episodes
//!    restart at their end; the transition into a new episode's start is not counted), with
//!    action noise off since the policy is random anyway and the counted action must be the
//!    one executed;
//! 4. estimate ⟨M⟩ per frame and K.
//!
//! Why standardise: the sensor vector mixes distances in world units (spread over tens of
//! units) with one-hot flags of the selected location. K-Means is scale-sensitive; on raw
//! vectors the flags hardly move a centroid, the cells ignore which location is selected, and
//! ⟨M⟩ at 100 cells comes out near 0.5 bits. Standardised, the selection separates cells as
//! in the thesis, whose 100-cell values (≈ 1.6–1.7 bits) are what selection actions alone give
//! when every selection changes the cell.
//!
//! Repeats use independent seeds for everything ([`seeding::derive_seed`]): under the seed of
//! repeat `r` (stream `[r]`), the placements are drawn in chunks seeded `[PLACEMENTS, chunk]`,
//! the K-Means of the `i`-th K is seeded `[KMEANS, i]` and the walk of frame `f` `[WALKS, f]`.
//! The random walk of a frame is split into a fixed number of walkers, each with its own
//! streams under the walk's seed, so results do not depend on the number of threads.

use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::infotheory::{self, KMeansConfig, MiConfig, Ranked, Voronoi};
use crate::seeding::derive_seed;
use crate::world2d::{
    DISTANCE_DIM, Frame, Location, RANGE_RADIUS, Scenario, TARGET_RADIUS, TOOL_POINTS, TOOL_RECTS,
    Task, Vec2, World, WorldConfig, distance_sensor, sample_placement, tool_points,
};

/// Upper limits that keep the buffers within a few GiB.
const MAX_SAMPLES: usize = 10_000_000;
const MAX_TRANSITIONS: usize = 50_000_000;

/// Independent random walkers per frame and repeat (fixed, for thread-count independence).
const WALKERS: usize = 16;

/// Streams under a repeat's seed.
const PLACEMENTS: u64 = 0;
const KMEANS: u64 = 1;
const WALKS: u64 = 2;

/// Stream under a repeat's seed of the walks whose states are the placements of
/// [`Placements::Visited`].
const VISITED: u64 = 3;

/// The selected locations, in the order of the sensor's one-hot block.
const LOCATIONS: [Location; 5] = [
    Location::Home,
    Location::Target,
    Location::Tool(0),
    Location::Tool(1),
    Location::Tool(2),
];

/// Where the placements that build the cells are drawn: the readings of §9.1 ("sampled
/// uniformly over the whole accessible domain") and §4.2 (cells "more concentrated in the
/// regions which are visited more often").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Placements {
    /// The target uniform over the walled square, the tool as in every scenario, the selected
    /// location uniform over all five (the default until the measurement of
    /// `docs/results/rank-actions-readings.md`).
    Square,
    /// What the scenario's rules let a walk reach: the target's centre at most
    /// [`reach_radius`] from O (where the tool, its selected location inside the interaction
    /// range, can push it), inside the walls; the tool as in every scenario; the selected
    /// location uniform over those that can be selected in that placement (home, and the
    /// target and tool locations inside the range; the target only where the scenario lets it
    /// be picked).
    Reach,
    /// The states a walk does visit: `samples` states of random walks of the scenario (the
    /// walks of the ranking, with seeds of their own), an equal share from each of the six
    /// frames, with the selected location the walk had. The default: the reading that fits
    /// Tab. 9.1 best on the selection seed and again on the evaluation seeds
    /// (`docs/results/rank-actions-readings.md`).
    #[default]
    Visited,
}

/// How a sensor vector becomes a state (§8.3: the distances and the one-hot selected location
/// are "uncorrelated").
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StateSpace {
    /// The whole standardised vector clustered into K cells.
    #[default]
    Joint,
    /// The six distances clustered alone into K cells, crossed with the five selected
    /// locations: 5K states.
    Crossed,
}

/// The second axis of Target-Tool and Goal-Tool, "attached to two picking-locations" (§9.1).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum ToolAxis {
    /// From the handle end M1 to the hook tip M3.
    #[default]
    #[serde(rename = "m1-m3")]
    M1M3,
    /// From M1 to the middle location M2, along the arm.
    #[serde(rename = "m1-m2")]
    M1M2,
}

macro_rules! named {
    ($ty:ty, $what:literal, [$($variant:ident = $name:literal),+]) => {
        impl $ty {
            /// Every reading.
            pub const ALL: &'static [$ty] = &[$(<$ty>::$variant),+];

            /// The command-line name.
            #[must_use]
            pub const fn name(self) -> &'static str {
                match self {
                    $(<$ty>::$variant => $name),+
                }
            }
        }

        impl std::str::FromStr for $ty {
            type Err = RankingError;

            fn from_str(s: &str) -> Result<Self, Self::Err> {
                Self::ALL.iter().copied().find(|r| r.name() == s).ok_or_else(|| {
                    let known: Vec<&str> = Self::ALL.iter().map(|r| r.name()).collect();
                    RankingError::InvalidConfig(format!(
                        concat!("unknown ", $what, " `{}` (expected one of: {})"),
                        s,
                        known.join(", ")
                    ))
                })
            }
        }
    };
}

named!(
    Placements,
    "placements",
    [Square = "square", Reach = "reach", Visited = "visited"]
);
named!(
    StateSpace,
    "state space",
    [Joint = "joint", Crossed = "crossed"]
);
named!(ToolAxis, "tool axis", [M1M3 = "m1-m3", M1M2 = "m1-m2"]);

/// The readings of a ranking that the thesis leaves open (`docs/results/rank-actions-readings.md`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Readings {
    /// Where the placements that build the cells are drawn.
    pub placements: Placements,
    /// How a sensor vector becomes a state.
    pub states: StateSpace,
    /// The second axis of Target-Tool and Goal-Tool.
    pub tool_axis: ToolAxis,
}

/// How far from O the Extension-of-Reach rules let the target's centre go: the interaction
/// range (where the selected location stays), plus the farthest any point of the tool lies
/// from one of its picking locations, plus the target's radius.
#[must_use]
pub fn reach_radius() -> f32 {
    let span = TOOL_RECTS
        .iter()
        .flat_map(|r| {
            [(-1.0, -1.0), (-1.0, 1.0), (1.0, -1.0), (1.0, 1.0)]
                .map(|(sx, sy)| Vec2::new(r.center.x + sx * r.half.x, r.center.y + sy * r.half.y))
        })
        .flat_map(|corner| TOOL_POINTS.map(|p| (corner - p).length()))
        .fold(0.0f32, f32::max);
    RANGE_RADIUS + span + TARGET_RADIUS
}

/// What to rank and how; defaults are the thesis' setup (§9.1), those of `rank-actions` and
/// of Table 9's ranking.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RankingConfig {
    /// Scenario of the random walks.
    pub scenario: Scenario,
    /// Frames (action sets) to rank.
    pub frames: Vec<Frame>,
    /// Numbers of Voronoi cells K.
    pub cells: Vec<usize>,
    /// Placements sampled to build the cells.
    pub samples: usize,
    /// Transitions counted per frame.
    pub transitions: usize,
    /// Independent repeats of the whole pipeline.
    pub repeats: usize,
    /// Estimator, unit and minimum visits of the mutual information.
    pub mi: MiConfig,
    /// Seed of everything.
    pub seed: u64,
    /// The readings the thesis leaves open (placement domain, state space, tool axis).
    pub readings: Readings,
}

impl Default for RankingConfig {
    fn default() -> Self {
        Self {
            // The task the ranking is meant to predict (§9).
            scenario: Scenario::ExtensionOfReach,
            // All six frames of Fig. 9.1.
            frames: Frame::ALL.to_vec(),
            // The two tessellations of Tab. 9.1.
            cells: vec![100, 1000],
            // "50·10³ object-placement configurations".
            samples: 50_000,
            // "100·10³ tuples (s, a, s')".
            transitions: 100_000,
            // "averaged over 10 distinct computations".
            repeats: 10,
            // Plug-in estimator in bits, every visited cell counted.
            mi: MiConfig::default(),
            seed: 0,
            // Placements drawn from visited states, distances and location clustered together,
            // M1 → M3: the readings chosen by docs/results/rank-actions-readings.md.
            readings: Readings::default(),
        }
    }
}

/// Errors of the ranking pipeline.
#[derive(Debug, thiserror::Error)]
pub enum RankingError {
    /// A configuration value that cannot work.
    #[error("invalid ranking configuration: {0}")]
    InvalidConfig(String),
    /// The information-theory step failed.
    #[error(transparent)]
    Info(#[from] infotheory::Error),
    /// The world failed.
    #[error(transparent)]
    World(#[from] crate::world2d::Error),
}

/// One frame at one K.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct FrameResult {
    /// Frame name.
    pub frame: String,
    /// Number of cells K.
    pub cells: usize,
    /// Mean ⟨M⟩ over repeats.
    pub mean: f64,
    /// Standard error of the mean (`null` for one repeat).
    pub sem: Option<f64>,
    /// Rank among the frames at this K (1 = most mutual information).
    pub rank: usize,
    /// ⟨M⟩ of every repeat.
    pub values: Vec<f64>,
    /// Cells visited in every repeat (beside `values`): the cells, of the K, in which at least
    /// one counted transition starts, i.e. those that have an estimate in ⟨M⟩. For logged
    /// transitions each action set counts its own.
    #[serde(default)]
    pub visited: Vec<usize>,
    /// Transitions counted per repeat; `transitions / visited` is the mean number of visits
    /// of a visited cell, what the plug-in estimate of a cell rests on.
    #[serde(default)]
    pub transitions: usize,
}

impl FrameResult {
    /// Mean number of visited cells over the repeats (`NaN` without repeats).
    #[must_use]
    pub fn visited_mean(&self) -> f64 {
        self.visited.iter().sum::<usize>() as f64 / self.visited.len() as f64
    }

    /// Mean visits of a visited cell: transitions per visited cell, averaged over the repeats.
    #[must_use]
    pub fn visits_per_cell(&self) -> f64 {
        self.transitions as f64 / self.visited_mean()
    }
}

/// One candidate of [`Ranking::add`]: an action set measured at one K in every repeat.
pub(crate) struct Measured {
    /// The action set's name.
    pub(crate) name: String,
    /// ⟨M⟩ of every repeat.
    pub(crate) values: Vec<f64>,
    /// Cells visited in every repeat.
    pub(crate) visited: Vec<usize>,
    /// Transitions counted per repeat.
    pub(crate) transitions: usize,
}

/// The ranking of every frame at every K.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Ranking {
    /// Unit of all values.
    pub unit: String,
    /// Estimator used.
    pub estimator: String,
    /// Results grouped by K (in the configured order), ranked within each K.
    pub results: Vec<FrameResult>,
    /// The readings of our world's ranking (absent for logged transitions).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub readings: Option<Readings>,
}

impl RankingConfig {
    /// Checks that the pipeline can run.
    pub fn validate(&self) -> Result<(), RankingError> {
        let bad = |msg: &str| Err(RankingError::InvalidConfig(msg.into()));
        if self.frames.is_empty() {
            return bad("no frames to rank");
        }
        if self.cells.is_empty() || self.cells.contains(&0) {
            return bad("cell counts must be positive");
        }
        if self.cells.iter().any(|&k| k > self.samples) {
            return bad("every cell count must be at most the number of samples");
        }
        if self.samples > MAX_SAMPLES || self.transitions > MAX_TRANSITIONS {
            return Err(RankingError::InvalidConfig(format!(
                "at most {MAX_SAMPLES} samples and {MAX_TRANSITIONS} transitions per frame"
            )));
        }
        if self.transitions < WALKERS {
            return bad("at least 16 transitions are needed");
        }
        if self.repeats == 0 {
            return bad("at least one repeat is needed");
        }
        Ok(())
    }

    /// Units of work reported to the progress callback: per repeat, one per K (clustering)
    /// and one per frame (walk and estimate).
    #[must_use]
    pub fn work_units(&self) -> u64 {
        (self.repeats * (self.cells.len() + self.frames.len())) as u64
    }
}

/// Runs the pipeline; `progress` is called once per finished unit of work
/// ([`RankingConfig::work_units`] in all).
pub fn rank_action_sets(
    config: &RankingConfig,
    progress: &(dyn Fn() + Sync),
) -> Result<Ranking, RankingError> {
    config.validate()?;
    // values[k][f][repeat], visited[k][f][repeat]
    let mut values =
        vec![vec![Vec::with_capacity(config.repeats); config.frames.len()]; config.cells.len()];
    let mut visited = values
        .iter()
        .map(|v| vec![Vec::new(); v.len()])
        .collect::<Vec<_>>();
    for repeat in 0..config.repeats as u64 {
        let seed = derive_seed(config.seed, &[repeat]);
        let tessellation = tessellate(config, seed, progress)?;
        let per_frame = config
            .frames
            .par_iter()
            .enumerate()
            .map(|(f, &frame)| {
                let mut walk = random_walk(config, frame, derive_seed(seed, &[WALKS, f as u64]))?;
                walk.points = tessellation.scale.apply(walk.points);
                let estimates = tessellation
                    .cells
                    .iter()
                    .map(|voronoi| {
                        walk.mean_mutual_information(voronoi, tessellation.crossed, &config.mi)
                    })
                    .collect::<Result<Vec<_>, _>>()?;
                progress();
                Ok(estimates)
            })
            .collect::<Result<Vec<_>, RankingError>>()?;
        for (f, estimates) in per_frame.into_iter().enumerate() {
            for (k, (m, cells)) in estimates.into_iter().enumerate() {
                values[k][f].push(m);
                visited[k][f].push(cells);
            }
        }
    }
    let mut ranking = Ranking::new(&config.mi);
    ranking.readings = Some(config.readings);
    for (k, (per_frame, visited)) in values.into_iter().zip(visited).enumerate() {
        let measured = config
            .frames
            .iter()
            .zip(per_frame.into_iter().zip(visited))
            .map(|(frame, (values, visited))| Measured {
                name: frame.name().to_owned(),
                values,
                visited,
                transitions: config.transitions,
            })
            .collect();
        ranking.add(config.cells[k], measured)?;
    }
    Ok(ranking)
}

impl Ranking {
    /// An empty ranking reported in the estimator and unit of `mi`.
    pub(crate) fn new(mi: &MiConfig) -> Self {
        Self {
            unit: mi.unit.name().to_owned(),
            estimator: mi.estimator.name().to_owned(),
            results: Vec::new(),
            readings: None,
        }
    }

    /// Ranks the candidates measured at `cells` cells and appends them in rank order.
    pub(crate) fn add(
        &mut self,
        cells: usize,
        candidates: Vec<Measured>,
    ) -> Result<(), infotheory::Error> {
        let named: Vec<(&str, &[f64])> = candidates
            .iter()
            .map(|c| (c.name.as_str(), c.values.as_slice()))
            .collect();
        for Ranked {
            name,
            rank,
            mean,
            std_error,
            ..
        } in infotheory::rank(&named)?
        {
            let measured = candidates
                .iter()
                .find(|c| c.name == name)
                .expect("a ranked candidate");
            self.results.push(FrameResult {
                frame: name,
                cells,
                mean,
                sem: std_error,
                rank,
                values: measured.values.clone(),
                visited: measured.visited.clone(),
                transitions: measured.transitions,
            });
        }
        Ok(())
    }
}

/// Samples placements, standardises their sensor vectors and clusters them (the whole vector,
/// or the distances alone, by the state space) into each requested number of cells.
fn tessellate(
    config: &RankingConfig,
    seed: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<Tessellation, RankingError> {
    let points = placements(config, seed)?;
    let scale = Standardizer::fit_blocks(&points, DISTANCE_DIM, &[0..6, 6..DISTANCE_DIM]);
    let points = scale.apply(points);
    let crossed = config.readings.states == StateSpace::Crossed;
    let (points, dim) = if crossed {
        (distances_only(&points), 6)
    } else {
        (points, DISTANCE_DIM)
    };
    let cells = config
        .cells
        .iter()
        .enumerate()
        .map(|(i, &k)| {
            let kmeans_config = KMeansConfig {
                k,
                seed: derive_seed(seed, &[KMEANS, i as u64]),
                ..Default::default()
            };
            let fitted = infotheory::kmeans(&points, dim, &kmeans_config)?;
            progress();
            Ok(fitted.voronoi())
        })
        .collect::<Result<_, RankingError>>()?;
    Ok(Tessellation {
        scale,
        cells,
        crossed,
    })
}

/// The six distances of every row of row-major sensor vectors.
fn distances_only(points: &[f32]) -> Vec<f32> {
    points
        .chunks_exact(DISTANCE_DIM)
        .flat_map(|row| row[..6].iter().copied())
        .collect()
}

/// The selected location of a sensor vector, raw or standardised (the one-hot block is
/// centred and scaled alike, so the selected entry stays the largest): its index in
/// [`LOCATIONS`].
fn location_index(row: &[f32]) -> u32 {
    let flags = &row[6..DISTANCE_DIM];
    (0..flags.len())
        .max_by(|&a, &b| flags[a].total_cmp(&flags[b]).then(b.cmp(&a)))
        .unwrap_or(0) as u32
}

/// The `config.samples` sensor vectors (raw, row-major) that build the cells of one repeat,
/// drawn as [`Placements`] says.
fn placements(config: &RankingConfig, seed: u64) -> Result<Vec<f32>, RankingError> {
    let placements = config.readings.placements;
    if placements == Placements::Visited {
        return visited_states(config, seed);
    }
    let chunk = 1024;
    let reach = reach_radius();
    let pickable = config.scenario.target_pickable();
    Ok((0..config.samples.div_ceil(chunk))
        .into_par_iter()
        .flat_map_iter(|c| {
            let mut rng = Pcg64Mcg::seed_from_u64(derive_seed(seed, &[PLACEMENTS, c as u64]));
            let n = chunk.min(config.samples - c * chunk);
            (0..n)
                .flat_map(move |_| match placements {
                    Placements::Reach => {
                        let (task, selected) = reach_placement(&mut rng, reach, pickable);
                        distance_sensor(&task, selected)
                    }
                    _ => {
                        let task = sample_placement(&mut rng);
                        let selected = LOCATIONS[rng.random_range(0..LOCATIONS.len())];
                        distance_sensor(&task, selected)
                    }
                })
                .collect::<Vec<_>>()
        })
        .collect())
}

/// A placement of [`Placements::Reach`]: the target's centre at most `reach` from O (and
/// inside the walls), the selected location uniform over [`selectable`] ones.
fn reach_placement(rng: &mut impl Rng, reach: f32, target_pickable: bool) -> (Task, Location) {
    let task = loop {
        let task = sample_placement(rng);
        if task.target.position.length() <= reach {
            break task;
        }
    };
    let choices = selectable(&task, target_pickable);
    let selected = choices[rng.random_range(0..choices.len())];
    (task, selected)
}

/// The locations that can be selected in a placement: home, and the target (where
/// `target_pickable`) and the tool locations inside the interaction range.
fn selectable(task: &Task, target_pickable: bool) -> Vec<Location> {
    let points = tool_points(&task.tool);
    LOCATIONS
        .into_iter()
        .filter(|location| match location {
            Location::Home => true,
            Location::Target => target_pickable && task.target.position.length() <= RANGE_RADIUS,
            Location::Tool(i) => points[usize::from(*i)].length() <= RANGE_RADIUS,
        })
        .collect()
}

/// `config.samples` states of random walks of the scenario, an equal share from each of the
/// six frames ([`Placements::Visited`]).
fn visited_states(config: &RankingConfig, seed: u64) -> Result<Vec<f32>, RankingError> {
    let frames = Frame::ALL;
    let parts = frames
        .par_iter()
        .enumerate()
        .map(|(f, &frame)| {
            let share =
                config.samples / frames.len() + usize::from(f < config.samples % frames.len());
            let walk_config = RankingConfig {
                transitions: share.max(WALKERS),
                ..config.clone()
            };
            let mut walk =
                random_walk(&walk_config, frame, derive_seed(seed, &[VISITED, f as u64]))?;
            walk.points.truncate(share * DISTANCE_DIM);
            Ok(walk.points)
        })
        .collect::<Result<Vec<_>, RankingError>>()?;
    Ok(parts.concat())
}

/// Per-dimension affine map to zero mean and unit variance (dimensions with no spread are
/// only centred).
#[derive(Debug)]
pub(crate) struct Standardizer {
    mean: Vec<f32>,
    inv_std: Vec<f32>,
}

impl Standardizer {
    /// Fits one scale per block of dimensions (each block's pooled variance) to row-major
    /// `points` of dimension `dim`; every dimension is centred on its own mean.
    pub(crate) fn fit_blocks(
        points: &[f32],
        dim: usize,
        blocks: &[std::ops::Range<usize>],
    ) -> Self {
        let mut map = Self::fit(points, dim);
        for block in blocks {
            let pooled = block
                .clone()
                .map(|j| 1.0 / f64::from(map.inv_std[j]).powi(2))
                .sum::<f64>()
                / block.len() as f64;
            for j in block.clone() {
                map.inv_std[j] = (1.0 / pooled.sqrt()) as f32;
            }
        }
        map
    }

    /// Fits the map to row-major `points` of dimension `dim`.
    pub(crate) fn fit(points: &[f32], dim: usize) -> Self {
        let n = (points.len() / dim).max(1) as f64;
        let mut sum = vec![0.0f64; dim];
        let mut sq = vec![0.0f64; dim];
        for row in points.chunks_exact(dim) {
            for (j, &v) in row.iter().enumerate() {
                sum[j] += f64::from(v);
                sq[j] += f64::from(v) * f64::from(v);
            }
        }
        let mean: Vec<f64> = sum.iter().map(|s| s / n).collect();
        let inv_std = sq
            .iter()
            .zip(&mean)
            .map(|(q, m)| {
                let var = (q / n - m * m).max(0.0);
                if var > 1e-12 {
                    (1.0 / var.sqrt()) as f32
                } else {
                    1.0
                }
            })
            .collect();
        Self {
            mean: mean.iter().map(|&m| m as f32).collect(),
            inv_std,
        }
    }

    /// Applies the map in place and returns the points.
    pub(crate) fn apply(&self, mut points: Vec<f32>) -> Vec<f32> {
        let dim = self.mean.len();
        for row in points.chunks_exact_mut(dim) {
            for (j, v) in row.iter_mut().enumerate() {
                *v = (*v - self.mean[j]) * self.inv_std[j];
            }
        }
        points
    }
}

/// Tessellations of the sensor space: the standardisation and, after it, the Voronoi cells
/// for every requested K (of the whole vector, or of the distances when `crossed`).
struct Tessellation {
    scale: Standardizer,
    cells: Vec<Voronoi>,
    crossed: bool,
}

/// Sensor vectors of a random walk (standardised before use) and its transitions as index
/// pairs into them.
struct Walk {
    points: Vec<f32>,
    /// (index of s, action, index of s').
    transitions: Vec<(u32, u32, u32)>,
    n_actions: usize,
}

impl Walk {
    /// ⟨M⟩ over the states of `voronoi`'s cells (crossed with the selected location when
    /// `crossed`: state = 5 × cell + location), and how many of them the walk visits.
    fn mean_mutual_information(
        &self,
        voronoi: &Voronoi,
        crossed: bool,
        mi: &MiConfig,
    ) -> Result<(f64, usize), RankingError> {
        let (cells, n_states) = if crossed {
            let cells = voronoi.assign_walk(&distances_only(&self.points))?;
            let states = cells
                .iter()
                .zip(self.points.chunks_exact(DISTANCE_DIM))
                .map(|(&c, row)| c * LOCATIONS.len() as u32 + location_index(row))
                .collect();
            (states, voronoi.len() * LOCATIONS.len())
        } else {
            (voronoi.assign_walk(&self.points)?, voronoi.len())
        };
        let (mut s, mut a, mut s2) = (Vec::new(), Vec::new(), Vec::new());
        for &(from, action, to) in &self.transitions {
            s.push(cells[from as usize]);
            a.push(action);
            s2.push(cells[to as usize]);
        }
        let report = infotheory::mutual_information(&s, &a, &s2, n_states, self.n_actions, mi)?;
        Ok((report.mean, report.visited))
    }
}

/// `config.transitions` transitions of the uniform random policy with `frame`.
fn random_walk(config: &RankingConfig, frame: Frame, seed: u64) -> Result<Walk, RankingError> {
    let frame = match config.readings.tool_axis {
        ToolAxis::M1M3 => frame,
        ToolAxis::M1M2 => frame.along_arm(),
    };
    let world_config = WorldConfig {
        scenario: config.scenario,
        frame,
        action_noise: 0.0,
        ..Default::default()
    };
    let n_actions = world_config.n_actions();
    let parts = (0..WALKERS)
        .into_par_iter()
        .map(|w| {
            let quota =
                config.transitions / WALKERS + usize::from(w < config.transitions % WALKERS);
            let mut world = World::new(world_config, derive_seed(seed, &[2 * w as u64]))?;
            let mut policy = Pcg64Mcg::seed_from_u64(derive_seed(seed, &[2 * w as u64 + 1]));
            let mut points = Vec::with_capacity((quota + quota / 50 + 1) * DISTANCE_DIM);
            let mut transitions = Vec::with_capacity(quota);
            points.extend(world.distances());
            let mut current = 0u32;
            for _ in 0..quota {
                let mask = world.action_mask();
                let valid: Vec<usize> = (0..n_actions).filter(|&a| mask[a]).collect();
                // In a dead end (nothing reachable while home is selected) every action is a
                // no-op; the walk then idles until the episode ends.
                let action = match valid.len() {
                    0 => policy.random_range(0..n_actions),
                    n => valid[policy.random_range(0..n)],
                };
                let step = world.step(action)?;
                points.extend(world.distances());
                let next = current + 1;
                transitions.push((current, step.executed_action as u32, next));
                current = next;
                if step.terminated || step.truncated {
                    world.reset();
                    points.extend(world.distances());
                    current += 1;
                }
            }
            Ok((points, transitions))
        })
        .collect::<Result<Vec<_>, RankingError>>()?;
    let mut walk = Walk {
        points: Vec::new(),
        transitions: Vec::new(),
        n_actions,
    };
    for (points, transitions) in parts {
        let offset = (walk.points.len() / DISTANCE_DIM) as u32;
        walk.points.extend(points);
        walk.transitions.extend(
            transitions
                .into_iter()
                .map(|(s, a, s2)| (s + offset, a, s2 + offset)),
        );
    }
    Ok(walk)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world2d::DOMAIN_HALF;

    fn small(readings: Readings) -> RankingConfig {
        RankingConfig {
            cells: vec![4, 30],
            samples: 3000,
            transitions: 2000,
            repeats: 1,
            readings,
            ..Default::default()
        }
    }

    #[test]
    fn reach_placements_lie_in_the_reachable_domain_with_selectable_locations() {
        let reach = reach_radius();
        // The tool (5 × 2 units) held at a location inside the range reaches past it.
        assert!(
            reach > RANGE_RADIUS + 5.0 && reach < RANGE_RADIUS + 7.0,
            "{reach}"
        );
        let mut rng = Pcg64Mcg::seed_from_u64(3);
        let (mut outside, mut target_selected) = (0, 0);
        for _ in 0..4000 {
            let (task, selected) = reach_placement(&mut rng, reach, true);
            let p = task.target.position;
            assert!(p.length() <= reach, "{p:?}");
            assert!(p.x.abs() <= DOMAIN_HALF && p.y.abs() <= DOMAIN_HALF);
            assert!(selectable(&task, true).contains(&selected));
            let at = match selected {
                Location::Home => Vec2::ZERO,
                Location::Target => p,
                Location::Tool(i) => tool_points(&task.tool)[usize::from(i)],
            };
            assert!(
                at.length() <= RANGE_RADIUS,
                "{selected:?} selected at {at:?}"
            );
            outside += usize::from(p.length() > RANGE_RADIUS);
            target_selected += usize::from(selected == Location::Target);
        }
        assert!(
            outside > 1000 && target_selected > 100,
            "{outside} {target_selected}"
        );
        // Where the target may not be picked, it never is.
        for _ in 0..500 {
            let (_, selected) = reach_placement(&mut rng, reach, false);
            assert_ne!(selected, Location::Target);
        }
    }

    #[test]
    fn every_placement_domain_gives_the_requested_sensor_vectors() {
        for &placements in Placements::ALL {
            let config = small(Readings {
                placements,
                ..Readings::default()
            });
            let points = super::placements(&config, 11).unwrap();
            assert_eq!(
                points.len(),
                config.samples * DISTANCE_DIM,
                "{placements:?}"
            );
            for row in points.chunks_exact(DISTANCE_DIM) {
                assert!(row[..6].iter().all(|d| d.is_finite() && *d >= 0.0));
                let flags = &row[6..];
                assert_eq!(flags.iter().sum::<f32>(), 1.0, "{placements:?}: {row:?}");
                assert_eq!(flags[location_index(row) as usize], 1.0);
            }
        }
    }

    #[test]
    fn crossed_states_are_k_distance_cells_times_five_locations() {
        for (states, bound) in [(StateSpace::Joint, 4), (StateSpace::Crossed, 20)] {
            let config = small(Readings {
                states,
                ..Readings::default()
            });
            let seed = derive_seed(config.seed, &[0]);
            let tessellation = tessellate(&config, seed, &|| {}).unwrap();
            let cells = &tessellation.cells[0];
            assert_eq!(cells.len(), 4);
            let expected_dim = if states == StateSpace::Crossed {
                6
            } else {
                DISTANCE_DIM
            };
            assert_eq!(cells.dim(), expected_dim);
            let mut walk =
                random_walk(&config, Frame::TargetToolGoal, derive_seed(seed, &[WALKS])).unwrap();
            walk.points = tessellation.scale.apply(walk.points);
            let (_, visited) = walk
                .mean_mutual_information(cells, tessellation.crossed, &config.mi)
                .unwrap();
            // Crossed, 4 distance cells give up to 20 states, and a walk that selects every
            // location visits more than 4 of them.
            assert!(
                visited <= bound && (states == StateSpace::Joint || visited > 4),
                "{states:?}: {visited}"
            );
        }
    }

    #[test]
    fn readings_parse_from_their_names() {
        for &p in Placements::ALL {
            assert_eq!(p.name().parse::<Placements>().unwrap(), p);
        }
        for &s in StateSpace::ALL {
            assert_eq!(s.name().parse::<StateSpace>().unwrap(), s);
        }
        for &a in ToolAxis::ALL {
            assert_eq!(a.name().parse::<ToolAxis>().unwrap(), a);
        }
        assert!("disc".parse::<Placements>().is_err());
        let json = serde_json::to_string(&Readings::default()).unwrap();
        assert_eq!(
            json,
            r#"{"placements":"visited","states":"joint","tool_axis":"m1-m3"}"#
        );
    }
}
