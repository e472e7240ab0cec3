//! Ranking the action sets of *any* environment from logged transitions.
//!
//! # File format
//!
//! A NumPy `.npz` archive (`numpy.savez`) with four arrays of N rows, one row per transition
//! `(s, a, s')`:
//!
//! | array | shape | dtype | meaning |
//! | --- | --- | --- | --- |
//! | `state` | `(N, D)` or `(N,)` | float, or integer for already discrete states | the state (sensor vector) before the action |
//! | `action` | `(N,)` | integer in `0..A` | the action executed; A = the largest action + 1 is the number of actions, shared by every action set |
//! | `next_state` | like `state` | like `state` | the state after it |
//! | `action_set` | `(N,)` | integer ≥ 0 | which action set the transition was logged with; every action set logs every action `0..A` at least once |
//!
//! What is checked before anything is ranked, each failure an error that names the entry:
//! every zip entry against its CRC-32; the four arrays' shapes, dtypes and rows; and the
//! consistency of `action_set` and `action` (the last column of the table). A random policy
//! over the actions logs each of them many times; an action set that never logs some action is
//! what one damaged row leaves (a bogus set id with a single action, or a bogus action value
//! that no set logs with the actions below it), and ranking it would rank noise.
//!
//! Continuous states (float, `(N, D)`) are tessellated as in the thesis: K-Means over all
//! `state` and `next_state` rows for every requested K, each repeat with another seed. Integer
//! states `(N,)` are cells already: K and the repeats are then irrelevant and the report has
//! one value per action set, with K = the number of distinct state ids of the file (the state
//! space the action sets share).
//!
//! Each action set is named by its id (`"0"`, `"1"`, …) in the report, and each reports the
//! cells *it* visits (those in which at least one of its transitions starts, the cells that
//! have an estimate in its ⟨M⟩) beside the shared K, for continuous and integer states alike.

use std::fs::File;
use std::io::{self, BufReader, Read, Seek};
use std::path::Path;

use npyz::npz::NpzArchive;
use npyz::{DType, NpyFile, TypeChar};

use crate::infotheory::{self, KMeansConfig, MiConfig};
use crate::ranking::{Measured, Ranking};
use crate::seeding::derive_seed;

/// What can be wrong with a transitions file.
#[derive(Debug, thiserror::Error)]
pub enum LoggedError {
    /// The file cannot be opened or is not a valid `.npz` archive.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The cause.
        source: io::Error,
    },
    /// An entry of the archive fails its CRC-32 or cannot be decompressed.
    #[error("{path}: the entry `{entry}` is damaged ({reason})")]
    Damaged {
        /// The file.
        path: String,
        /// The archive's entry (`state.npy`, …).
        entry: String,
        /// What the zip reader found.
        reason: String,
    },
    /// The arrays do not have one row per transition each.
    #[error("{path}: array `{name}` has {rows} rows, the other arrays {others}")]
    Rows {
        /// The file.
        path: String,
        /// The array that differs from the others.
        name: &'static str,
        /// Its rows.
        rows: u64,
        /// The other arrays' rows.
        others: u64,
    },
    /// A required array is missing.
    #[error("{path}: missing array `{name}` (need state, action, next_state, action_set)")]
    Missing {
        /// The file.
        path: String,
        /// The array.
        name: &'static str,
    },
    /// An array has the wrong shape, dtype or values.
    #[error("{path}: array `{name}`: {problem}")]
    Invalid {
        /// The file.
        path: String,
        /// The array.
        name: &'static str,
        /// What is wrong.
        problem: String,
    },
    /// The `action_set` and `action` entries disagree: an action set never logs some of the
    /// actions `0..A` (A = the largest action + 1) that the file's actions span. A damaged row
    /// gives such a file: a bogus set id logs one action, a bogus action value leaves every
    /// set without the actions up to it.
    #[error(
        "{path}: the entries `action_set` and `action` disagree: action set {set} never logs \
         {} of the {actions} actions 0..{} (first missing: {}); every action set must log \
         every action; the entry `{entry}` looks damaged",
        .missing_count,
        .actions - 1,
        .missing.iter().map(u64::to_string).collect::<Vec<_>>().join(", ")
    )]
    Inconsistent {
        /// The file.
        path: String,
        /// The entry that looks damaged: `action` when no action set logs every action (an
        /// action value out of line with the others), else `action_set` (a set id out of line).
        entry: &'static str,
        /// The first action set that misses actions.
        set: u32,
        /// How many actions it misses.
        missing_count: u64,
        /// The first few of them, ascending.
        missing: Vec<u64>,
        /// A: the number of actions of the file.
        actions: u64,
    },
    /// Clustering or estimation failed (for example more cells than states).
    #[error(transparent)]
    Info(#[from] infotheory::Error),
}

/// Numeric contents of an array, widened.
enum Values {
    Float(Vec<f64>),
    Int(Vec<i64>),
}

struct Array {
    shape: Vec<u64>,
    values: Values,
}

fn read_array(
    archive: &mut NpzArchive<impl Read + Seek>,
    path: &str,
    name: &'static str,
) -> Result<Array, LoggedError> {
    let io_err = |source| LoggedError::Io {
        path: path.to_owned(),
        source,
    };
    let npy = archive
        .by_name(name)
        .map_err(io_err)?
        .ok_or_else(|| LoggedError::Missing {
            path: path.to_owned(),
            name,
        })?;
    let shape = npy.shape().to_vec();
    let invalid = |problem: String| LoggedError::Invalid {
        path: path.to_owned(),
        name,
        problem,
    };
    let DType::Plain(ty) = npy.dtype() else {
        return Err(invalid("structured dtypes are not supported".into()));
    };
    fn widen<T: npyz::Deserialize, U>(
        npy: NpyFile<impl io::Read>,
        f: impl Fn(T) -> U,
    ) -> io::Result<Vec<U>> {
        Ok(npy.into_vec::<T>()?.into_iter().map(f).collect())
    }
    let values = match (ty.type_char(), ty.size_field()) {
        (TypeChar::Float, 4) => widen(npy, |v: f32| f64::from(v)).map(Values::Float),
        (TypeChar::Float, 8) => widen(npy, |v: f64| v).map(Values::Float),
        (TypeChar::Int, 1) => widen(npy, |v: i8| i64::from(v)).map(Values::Int),
        (TypeChar::Int, 2) => widen(npy, |v: i16| i64::from(v)).map(Values::Int),
        (TypeChar::Int, 4) => widen(npy, |v: i32| i64::from(v)).map(Values::Int),
        (TypeChar::Int, 8) => widen(npy, |v: i64| v).map(Values::Int),
        (TypeChar::Uint, 1) => widen(npy, |v: u8| i64::from(v)).map(Values::Int),
        (TypeChar::Uint, 2) => widen(npy, |v: u16| i64::from(v)).map(Values::Int),
        (TypeChar::Uint, 4) => widen(npy, |v: u32| i64::from(v)).map(Values::Int),
        (TypeChar::Uint, 8) => widen(npy, |v: u64| i64::try_from(v).unwrap_or(-1)).map(Values::Int),
        _ => return Err(invalid(format!("unsupported dtype {ty}"))),
    }
    .map_err(|e| invalid(format!("unreadable data: {e}")))?;
    Ok(Array { shape, values })
}

/// Non-negative integer ids of a 1-D array of `n` rows.
fn ids(
    array: Array,
    n: Option<u64>,
    path: &str,
    name: &'static str,
) -> Result<Vec<u32>, LoggedError> {
    let invalid = |problem: String| LoggedError::Invalid {
        path: path.to_owned(),
        name,
        problem,
    };
    if array.shape.len() != 1 || n.is_some_and(|n| array.shape[0] != n) {
        return Err(invalid(format!(
            "expected shape (N,), got {:?}",
            array.shape
        )));
    }
    let Values::Int(values) = array.values else {
        return Err(invalid("expected integers".into()));
    };
    values
        .into_iter()
        .map(|v| {
            u32::try_from(v).map_err(|_| invalid(format!("ids must lie in [0, 2^32), found {v}")))
        })
        .collect()
}

/// The states of logged transitions: sensor vectors, tessellated by K-Means, or cell ids.
#[derive(Clone, Debug, PartialEq)]
pub enum States {
    /// `rows.len() / dim` sensor vectors of `dim` components, row after row.
    Continuous {
        /// Components per state.
        dim: usize,
        /// The vectors, row-major.
        rows: Vec<f32>,
    },
    /// Cell ids, already discrete.
    Discrete(Vec<u32>),
}

impl States {
    fn len(&self) -> usize {
        match self {
            States::Continuous { dim, rows } => rows.len() / (*dim).max(1),
            States::Discrete(ids) => ids.len(),
        }
    }
}

fn states(array: Array, n: u64, path: &str, name: &'static str) -> Result<States, LoggedError> {
    let invalid = |problem: String| LoggedError::Invalid {
        path: path.to_owned(),
        name,
        problem,
    };
    match (&array.values, array.shape.as_slice()) {
        (Values::Float(values), &[rows, dim]) if rows == n && dim > 0 => {
            if values.iter().any(|v| !v.is_finite()) {
                return Err(invalid("contains NaN or infinite values".into()));
            }
            Ok(States::Continuous {
                dim: dim as usize,
                rows: values.iter().map(|&v| v as f32).collect(),
            })
        }
        (Values::Int(_), &[rows]) if rows == n => {
            Ok(States::Discrete(ids(array, Some(n), path, name)?))
        }
        (_, shape) => Err(invalid(format!(
            "expected float (N, D) or integer (N,) with N = {n} rows, got shape {shape:?}"
        ))),
    }
}

/// Ranks the action sets logged in `path` by ⟨M⟩ at every K in `cells` over `repeats`
/// K-Means seeds (see the module docs for the format).
pub fn rank_logged(
    path: &Path,
    cells: &[usize],
    repeats: usize,
    mi: &MiConfig,
    seed: u64,
) -> Result<Ranking, LoggedError> {
    let shown = path.display().to_string();
    let file = File::open(path).map_err(|source| LoggedError::Io {
        path: shown.clone(),
        source,
    })?;
    let transitions = read_transitions(BufReader::new(file), &shown)?;
    rank_transitions(
        &transitions.state,
        &transitions.action,
        &transitions.next_state,
        &transitions.action_set,
        cells,
        repeats,
        mi,
        seed,
    )
    .map_err(|err| match err {
        LoggedError::Invalid { name, problem, .. } => LoggedError::Invalid {
            path: shown,
            name,
            problem,
        },
        err => err,
    })
}

/// The four arrays of a transitions archive (see the module docs), each checked on its own
/// and against the number of actions.
#[derive(Clone, Debug, PartialEq)]
pub struct Transitions {
    /// The states before the actions.
    pub state: States,
    /// The actions executed.
    pub action: Vec<u32>,
    /// The states after them.
    pub next_state: States,
    /// The action set of each transition.
    pub action_set: Vec<u32>,
}

/// Checks every entry of the zip archive `reader` against its CRC-32 (by reading it to the
/// end, where the zip reader compares them), then rewinds it.
fn check_entries(mut reader: impl Read + Seek, path: &str) -> Result<(), LoggedError> {
    let io_err = |source| LoggedError::Io {
        path: path.to_owned(),
        source,
    };
    let mut archive = zip::ZipArchive::new(&mut reader).map_err(|e| io_err(e.into()))?;
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).map_err(|e| io_err(e.into()))?;
        let entry_name = entry.name().to_owned();
        io::copy(&mut entry, &mut io::sink()).map_err(|e| LoggedError::Damaged {
            path: path.to_owned(),
            entry: entry_name,
            reason: e.to_string(),
        })?;
    }
    drop(archive);
    reader.rewind().map_err(io_err)?;
    Ok(())
}

/// The number of rows every array of a transitions file must have: the one that all but one
/// of the four have, the other named in the error (or `action`'s where no three agree).
fn common_rows(arrays: &[(&'static str, &Array)], path: &str) -> Result<u64, LoggedError> {
    let rows = |a: &Array| a.shape.first().copied().unwrap_or(0);
    let count = |n: u64| arrays.iter().filter(|(_, a)| rows(a) == n).count();
    let n = arrays
        .iter()
        .map(|(_, a)| rows(a))
        .find(|&n| count(n) >= arrays.len() - 1)
        .unwrap_or(rows(arrays[0].1));
    match arrays.iter().find(|(_, a)| rows(a) != n) {
        Some(&(name, a)) => Err(LoggedError::Rows {
            path: path.to_owned(),
            name,
            rows: rows(a),
            others: n,
        }),
        None => Ok(n),
    }
}

/// At most this many missing actions are listed in [`LoggedError::Inconsistent`].
const MISSING_SHOWN: usize = 3;

/// Checks that every action set logs every action `0..A` (A = the largest action + 1): the
/// format's consistency of `action_set` and `action`.
fn check_consistent(action: &[u32], action_set: &[u32], path: &str) -> Result<(), LoggedError> {
    let Some(&max) = action.iter().max() else {
        return Ok(());
    };
    let actions = u64::from(max) + 1;
    let mut pairs: Vec<(u32, u32)> = action_set
        .iter()
        .copied()
        .zip(action.iter().copied())
        .collect();
    pairs.sort_unstable();
    pairs.dedup();
    // The first set that misses actions: (set, how many, the first few).
    let mut incomplete: Option<(u32, u64, Vec<u64>)> = None;
    let mut complete = false;
    for group in pairs.chunk_by(|a, b| a.0 == b.0) {
        let logged = group.len() as u64;
        if logged == actions {
            complete = true;
        } else if incomplete.is_none() {
            let logs = |a: u64| {
                group
                    .binary_search_by_key(&a, |&(_, x)| u64::from(x))
                    .is_ok()
            };
            let missing = (0..actions)
                .filter(|&a| !logs(a))
                .take(MISSING_SHOWN)
                .collect();
            incomplete = Some((group[0].0, actions - logged, missing));
        }
    }
    match incomplete {
        None => Ok(()),
        Some((set, missing_count, missing)) => Err(LoggedError::Inconsistent {
            path: path.to_owned(),
            entry: if complete { "action_set" } else { "action" },
            set,
            missing_count,
            missing,
            actions,
        }),
    }
}

/// Reads the transitions of an `.npz` archive from `reader`; `path` names it in errors.
pub fn read_transitions(
    mut reader: impl Read + Seek,
    path: &str,
) -> Result<Transitions, LoggedError> {
    check_entries(&mut reader, path)?;
    let mut archive = NpzArchive::new(reader).map_err(|source| LoggedError::Io {
        path: path.to_owned(),
        source,
    })?;
    let arrays = ["action", "action_set", "state", "next_state"]
        .map(|name| read_array(&mut archive, path, name).map(|a| (name, a)));
    let [action, action_set, state, next_state] = arrays;
    let (action, action_set, state, next_state) = (action?, action_set?, state?, next_state?);
    let n = common_rows(
        &[
            (action.0, &action.1),
            (action_set.0, &action_set.1),
            (state.0, &state.1),
            (next_state.0, &next_state.1),
        ],
        path,
    )?;
    let action = ids(action.1, Some(n), path, "action")?;
    if n == 0 {
        return Err(LoggedError::Invalid {
            path: path.to_owned(),
            name: "action",
            problem: "no transitions".into(),
        });
    }
    let action_set = ids(action_set.1, Some(n), path, "action_set")?;
    check_consistent(&action, &action_set, path)?;
    let state = states(state.1, n, path, "state")?;
    let next_state = states(next_state.1, n, path, "next_state")?;
    Ok(Transitions {
        state,
        action,
        next_state,
        action_set,
    })
}
/// Ranks the action sets of logged transitions in memory, row `i` being the transition
/// `(state[i], action[i], next_state[i])` logged with action set `action_set[i]` (what
/// [`rank_logged`] does with a file's arrays). Errors about the arrays give `transitions` as
/// their `path`.
#[allow(clippy::too_many_arguments)] // the four arrays, then rank_logged's arguments
pub fn rank_transitions(
    state: &States,
    action: &[u32],
    next_state: &States,
    action_set: &[u32],
    cells: &[usize],
    repeats: usize,
    mi: &MiConfig,
    seed: u64,
) -> Result<Ranking, LoggedError> {
    let invalid = |name, problem: String| LoggedError::Invalid {
        path: "transitions".into(),
        name,
        problem,
    };
    let n = action.len();
    if n == 0 {
        return Err(invalid("action", "no transitions".into()));
    }
    for (name, len) in [
        ("action_set", action_set.len()),
        ("state", state.len()),
        ("next_state", next_state.len()),
    ] {
        if len != n {
            return Err(invalid(name, format!("has {len} rows, expected N = {n}")));
        }
    }
    check_consistent(action, action_set, "transitions")?;
    let n_actions = action.iter().max().map_or(1, |&m| m as usize + 1);
    // The ids that occur, not 0..=max: a file with one id near 2^32 must not make us loop
    // over (or allocate for) ids that never occur.
    let sets = distinct(action_set);

    // per K: (K, per set: (⟨M⟩ of every repeat, visited cells of every repeat, transitions))
    let per_k: Vec<(usize, Vec<Measured>)> = match (state, next_state) {
        (States::Discrete(s), States::Discrete(s2)) => {
            let ids = distinct(s.iter().chain(s2));
            let cell = |v: &[u32]| -> Vec<u32> {
                v.iter()
                    .map(|id| ids.binary_search(id).expect("a listed id") as u32)
                    .collect()
            };
            let (s, s2, k) = (cell(s), cell(s2), ids.len());
            let measured = per_set(&s, action, &s2, action_set, &sets, k, n_actions, mi)?
                .into_iter()
                .zip(&sets)
                .map(|((m, visited, transitions), id)| Measured {
                    name: id.to_string(),
                    values: vec![m],
                    visited: vec![visited],
                    transitions,
                })
                .collect();
            vec![(k, measured)]
        }
        (
            States::Continuous { dim, rows },
            States::Continuous {
                dim: dim2,
                rows: rows2,
            },
        ) if dim == dim2 => {
            let all: Vec<f32> = rows.iter().chain(rows2).copied().collect();
            cells
                .iter()
                .enumerate()
                .map(|(i, &k)| {
                    let mut measured: Vec<Measured> = sets
                        .iter()
                        .map(|id| Measured {
                            name: id.to_string(),
                            values: Vec::with_capacity(repeats),
                            visited: Vec::with_capacity(repeats),
                            transitions: 0,
                        })
                        .collect();
                    for r in 0..repeats as u64 {
                        let config = KMeansConfig {
                            k,
                            seed: derive_seed(seed, &[i as u64, r]),
                            ..Default::default()
                        };
                        let voronoi = infotheory::kmeans(&all, *dim, &config)?.voronoi();
                        let s = voronoi.assign(rows)?;
                        let s2 = voronoi.assign(rows2)?;
                        let per = per_set(&s, action, &s2, action_set, &sets, k, n_actions, mi)?;
                        for (m, (value, visited, transitions)) in measured.iter_mut().zip(per) {
                            m.values.push(value);
                            m.visited.push(visited);
                            m.transitions = transitions;
                        }
                    }
                    Ok((k, measured))
                })
                .collect::<Result<_, LoggedError>>()?
        }
        _ => {
            return Err(invalid(
                "next_state",
                "must have the same shape and kind as `state`".into(),
            ));
        }
    };
    let mut ranking = Ranking::new(mi);
    for (k, measured) in per_k {
        ranking.add(k, measured)?;
    }
    Ok(ranking)
}

/// The distinct values of `values`, ascending.
fn distinct<'a>(values: impl IntoIterator<Item = &'a u32>) -> Vec<u32> {
    let set: std::collections::BTreeSet<u32> = values.into_iter().copied().collect();
    set.into_iter().collect()
}

/// ⟨M⟩ of the transitions of each action set in `ids`, with the cells each visits and its
/// number of transitions.
#[allow(clippy::too_many_arguments)]
fn per_set(
    s: &[u32],
    a: &[u32],
    s2: &[u32],
    sets: &[u32],
    ids: &[u32],
    k: usize,
    n_actions: usize,
    mi: &MiConfig,
) -> Result<Vec<(f64, usize, usize)>, LoggedError> {
    ids.iter()
        .map(|&set| {
            let pick = |v: &[u32]| -> Vec<u32> {
                v.iter()
                    .zip(sets)
                    .filter(|(_, x)| **x == set)
                    .map(|(v, _)| *v)
                    .collect()
            };
            let actions = pick(a);
            let report =
                infotheory::mutual_information(&pick(s), &actions, &pick(s2), k, n_actions, mi)?;
            Ok((report.mean, report.visited, actions.len()))
        })
        .collect()
}
