//! The Rust tables and the `tune-linear` search, run by Python's executor. Each has one
//! settings type, the root package's ([`Table9Config`], [`Table10Config`], [`TuneConfig`]),
//! behind a picklable class of the same name, built from keyword arguments named as the flags
//! of `python -m scaffolding.experiments table-9/10/tune-linear`; an argument not given keeps
//! the Rust default, which the CLI's flags show too, and `arguments()` of a default object
//! gives Python those defaults. The settings are checked once, when the object is made.
//!
//! The methods are the plan (the rows or trials), one run, and the report of every run's
//! result, the root package's own (`scaffolding::experiments`, `scaffolding::linear`), so
//! their logic exists once whether they run in `scaffolding experiment table-9/10` /
//! `tune-linear` or run by run in processes, on a Ray cluster or on Ray Tune. A report
//! crosses once: its serde value as Python objects, beside the JSON the CLI writes.

use std::str::FromStr;

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyType};
use pyo3::{IntoPyObjectExt, intern};
use scaffolding::experiments::table9::{self, Table9Config};
use scaffolding::experiments::table10::{self, Table10Config};
use scaffolding::linear::{self, TuneConfig};
use scaffolding::linear_rl::{Params, Protocol, RunResult};
use scaffolding::ranking::Ranking;
use serde::Serialize;
use serde::de::DeserializeOwned;
use world2d::WorldConfig;

use crate::config::{flag, number, repr, whole};
use crate::errors::{
    Kind, error, from_curriculum, from_learner, from_linear, from_repr, from_world,
};
use crate::pool;

/// One keyword argument of a settings type: how it is read into the settings, and how the
/// settings' value looks in Python.
struct Argument<C> {
    name: &'static str,
    set: fn(&mut C, &Bound<'_, PyAny>) -> PyResult<()>,
    get: for<'py> fn(&C, Python<'py>) -> PyResult<Bound<'py, PyAny>>,
}

/// A settings type of the root package behind a Python class.
trait Settings: Default + Serialize + DeserializeOwned {
    /// The class's name, for messages.
    const NAME: &'static str;

    /// Its keyword arguments, in the order they are read.
    fn arguments() -> Vec<Argument<Self>>;

    /// The protocol of its runs.
    fn protocol(&self) -> &Protocol;

    /// The same, to set.
    fn protocol_mut(&mut self) -> &mut Protocol;

    /// Refuses settings that cannot run.
    fn check(&self) -> PyResult<()>;
}

/// The methods every settings type implements alike: each keeps its runs' protocol in its
/// field `protocol` and checks itself with its `validate`.
macro_rules! shared_settings {
    () => {
        fn protocol(&self) -> &Protocol {
            &self.protocol
        }

        fn protocol_mut(&mut self) -> &mut Protocol {
            &mut self.protocol
        }

        fn check(&self) -> PyResult<()> {
            self.validate().map_err(from_linear)
        }
    };
}

/// The `preset` keyword argument of the tables (their field `preset`).
macro_rules! preset_argument {
    () => {
        Argument {
            name: "preset",
            set: |c, v| {
                c.preset = text("preset", v)?;
                Ok(())
            },
            get: |c, py| c.preset.as_str().into_bound_py_any(py),
        }
    };
}

/// The protocol's keyword arguments, which every settings type has.
fn protocol_arguments<C: Settings>() -> [Argument<C>; 5] {
    [
        Argument {
            name: "steps",
            set: |c, v| {
                c.protocol_mut().steps = whole("steps", v)?;
                Ok(())
            },
            get: |c, py| c.protocol().steps.into_bound_py_any(py),
        },
        Argument {
            name: "eval_points",
            set: |c, v| {
                c.protocol_mut().eval_points = size("eval_points", v)?;
                Ok(())
            },
            get: |c, py| c.protocol().eval_points.into_bound_py_any(py),
        },
        Argument {
            name: "eval_episodes",
            set: |c, v| {
                c.protocol_mut().eval_episodes = size("eval_episodes", v)?;
                Ok(())
            },
            get: |c, py| c.protocol().eval_episodes.into_bound_py_any(py),
        },
        Argument {
            name: "runs",
            set: |c, v| {
                c.protocol_mut().runs = size("runs", v)?;
                Ok(())
            },
            get: |c, py| c.protocol().runs.into_bound_py_any(py),
        },
        Argument {
            name: "seed",
            set: |c, v| {
                c.protocol_mut().seed = whole("seed", v)?;
                Ok(())
            },
            get: |c, py| c.protocol().seed.into_bound_py_any(py),
        },
    ]
}

/// Settings from keyword arguments (each one read in the order of [`Settings::arguments`]),
/// the others at their defaults, checked.
fn parse<C: Settings>(given: Option<&Bound<'_, PyDict>>) -> PyResult<C> {
    let mut settings = C::default();
    let arguments = C::arguments();
    if let Some(given) = given {
        for key in given.keys() {
            let known = key
                .extract::<&str>()
                .is_ok_and(|key| arguments.iter().any(|a| a.name == key));
            if !known {
                let names: Vec<_> = arguments.iter().map(|a| a.name).collect();
                return Err(error(
                    Kind::InvalidConfig,
                    format!(
                        "{}: unknown argument {}; the arguments are {}",
                        C::NAME,
                        repr(&key),
                        names.join(", ")
                    ),
                ));
            }
        }
        for argument in &arguments {
            if let Some(value) = given.get_item(argument.name)? {
                (argument.set)(&mut settings, &value)?;
            }
        }
    }
    settings.check()?;
    Ok(settings)
}

/// The keyword arguments that give `settings`, as a dict.
fn arguments_of<'py, C: Settings>(settings: &C, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
    let dict = PyDict::new(py);
    for argument in C::arguments() {
        dict.set_item(argument.name, (argument.get)(settings, py)?)?;
    }
    Ok(dict)
}

/// Settings from the JSON of their serde value (a pickle's), checked.
fn from_json<C: Settings>(text: &str) -> PyResult<C> {
    let settings: C = serde_json::from_str(text).map_err(|e| {
        error(
            Kind::InvalidState,
            format!("not the state of a {}: {e}", C::NAME),
        )
    })?;
    settings.check()?;
    Ok(settings)
}

fn size(what: &str, value: &Bound<'_, PyAny>) -> PyResult<usize> {
    usize::try_from(whole(what, value)?)
        .map_err(|_| error(Kind::InvalidConfig, format!("{what} is too large")))
}

fn text(what: &str, value: &Bound<'_, PyAny>) -> PyResult<String> {
    value.extract().map_err(|_| {
        error(
            Kind::InvalidConfig,
            format!("{what} must be a string, got {}", repr(value)),
        )
    })
}

/// A list of values (not a string, which would be a list of letters).
fn list<'py>(what: &str, value: &Bound<'py, PyAny>) -> PyResult<Vec<Bound<'py, PyAny>>> {
    let items = if value.is_instance_of::<PyString>() {
        None
    } else {
        value.extract().ok()
    };
    items.ok_or_else(|| {
        error(
            Kind::InvalidConfig,
            format!("{what} must be a list, got {}", repr(value)),
        )
    })
}

fn name<T: FromStr>(
    what: &str,
    value: &Bound<'_, PyAny>,
    unknown: fn(T::Err) -> PyErr,
) -> PyResult<T> {
    text(what, value)?.parse().map_err(unknown)
}

fn names<T: FromStr>(
    what: &str,
    value: &Bound<'_, PyAny>,
    unknown: fn(T::Err) -> PyErr,
) -> PyResult<Vec<T>> {
    list(what, value)?
        .iter()
        .map(|v| name(what, v, unknown))
        .collect()
}

fn sizes(what: &str, value: &Bound<'_, PyAny>) -> PyResult<Vec<usize>> {
    list(what, value)?.iter().map(|v| size(what, v)).collect()
}

/// A choice as its serde form names it (`updates`, `all`).
fn named<'py>(py: Python<'py>, value: &impl Serialize) -> PyResult<Bound<'py, PyAny>> {
    pythonized(py, value)
}

fn pythonized<'py>(py: Python<'py>, value: &impl Serialize) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, value).map_err(|e| error(Kind::Base, e.to_string()))
}

fn depythonized<T: DeserializeOwned>(value: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    pythonize::depythonize(value).map_err(|e| error(Kind::InvalidConfig, format!("{what}: {e}")))
}

impl Settings for Table9Config {
    const NAME: &'static str = "Table9Config";

    fn arguments() -> Vec<Argument<Self>> {
        let mut all: Vec<Argument<Self>> = vec![
            Argument {
                name: "frames",
                set: |c, v| {
                    c.frames = names("frames", v, from_world)?;
                    Ok(())
                },
                get: |c, py| {
                    let names: Vec<_> = c.frames.iter().map(|f| f.name()).collect();
                    names.into_bound_py_any(py)
                },
            },
            Argument {
                name: "reprs",
                set: |c, v| {
                    c.reprs = names("reprs", v, from_repr)?;
                    Ok(())
                },
                get: |c, py| {
                    let names: Vec<_> = c.reprs.iter().map(|r| r.name()).collect();
                    names.into_bound_py_any(py)
                },
            },
            Argument {
                name: "mi_repeats",
                set: |c, v| {
                    c.ranking.repeats = size("mi_repeats", v)?;
                    Ok(())
                },
                get: |c, py| c.ranking.repeats.into_bound_py_any(py),
            },
            Argument {
                name: "mi_samples",
                set: |c, v| {
                    c.ranking.samples = size("mi_samples", v)?;
                    Ok(())
                },
                get: |c, py| c.ranking.samples.into_bound_py_any(py),
            },
            Argument {
                name: "mi_transitions",
                set: |c, v| {
                    c.ranking.transitions = size("mi_transitions", v)?;
                    Ok(())
                },
                get: |c, py| c.ranking.transitions.into_bound_py_any(py),
            },
        ];
        all.extend(protocol_arguments());
        all.push(preset_argument!());
        all
    }

    shared_settings!();
}

impl Settings for Table10Config {
    const NAME: &'static str = "Table10Config";

    fn arguments() -> Vec<Argument<Self>> {
        let mut all: Vec<Argument<Self>> = vec![
            Argument {
                name: "learner",
                set: |c, v| {
                    c.repr = name("learner", v, from_repr)?;
                    Ok(())
                },
                get: |c, py| c.repr.name().into_bound_py_any(py),
            },
            Argument {
                name: "n_sources",
                set: |c, v| {
                    c.n_sources = sizes("n_sources", v)?;
                    Ok(())
                },
                get: |c, py| c.n_sources.clone().into_bound_py_any(py),
            },
            Argument {
                name: "strategies",
                set: |c, v| {
                    c.strategies = names("strategies", v, from_curriculum)?;
                    Ok(())
                },
                get: |c, py| {
                    let names: Vec<_> = c.strategies.iter().map(|s| s.name()).collect();
                    names.into_bound_py_any(py)
                },
            },
            Argument {
                name: "metrics",
                set: |c, v| {
                    c.similarities = names("metrics", v, from_curriculum)?;
                    Ok(())
                },
                get: |c, py| {
                    let names: Vec<_> = c.similarities.iter().map(|s| s.name()).collect();
                    names.into_bound_py_any(py)
                },
            },
            Argument {
                name: "cluster_samples",
                set: |c, v| {
                    c.cluster_samples = size("cluster_samples", v)?;
                    Ok(())
                },
                get: |c, py| c.cluster_samples.into_bound_py_any(py),
            },
        ];
        all.extend(protocol_arguments());
        all.push(preset_argument!());
        all
    }

    shared_settings!();
}

impl Settings for TuneConfig {
    const NAME: &'static str = "TuneConfig";

    fn arguments() -> Vec<Argument<Self>> {
        let mut all: Vec<Argument<Self>> = vec![
            Argument {
                name: "scenario",
                set: |c, v| {
                    c.world.scenario = name("scenario", v, from_world)?;
                    Ok(())
                },
                get: |c, py| c.world.scenario.name().into_bound_py_any(py),
            },
            Argument {
                name: "frame",
                set: |c, v| {
                    c.world.frame = name("frame", v, from_world)?;
                    Ok(())
                },
                get: |c, py| c.world.frame.name().into_bound_py_any(py),
            },
            Argument {
                name: "repr",
                set: |c, v| {
                    c.repr = name("repr", v, from_repr)?;
                    Ok(())
                },
                get: |c, py| c.repr.name().into_bound_py_any(py),
            },
            Argument {
                name: "no_mask",
                set: |c, v| {
                    c.use_action_mask = !flag("no_mask", v)?;
                    Ok(())
                },
                get: |c, py| (!c.use_action_mask).into_bound_py_any(py),
            },
            Argument {
                name: "contact_reward",
                set: |c, v| {
                    c.world.contact_reward = flag("contact_reward", v)?;
                    Ok(())
                },
                get: |c, py| c.world.contact_reward.into_bound_py_any(py),
            },
            Argument {
                name: "noise_actions",
                set: |c, v| {
                    c.world.noise_actions = name("noise_actions", v, from_world)?;
                    Ok(())
                },
                get: |c, py| named(py, &c.world.noise_actions),
            },
            Argument {
                name: "outside_max",
                set: |c, v| {
                    c.world.outside_max = if v.is_none() {
                        WorldConfig::default().outside_max
                    } else {
                        number("outside_max", v)? as f32
                    };
                    Ok(())
                },
                get: |c, py| f64::from(c.world.outside_max).into_bound_py_any(py),
            },
        ];
        all.extend::<[Argument<Self>; 5]>([
            Argument {
                name: "trials",
                set: |c, v| {
                    c.search.trials = size("trials", v)?;
                    Ok(())
                },
                get: |c, py| c.search.trials.into_bound_py_any(py),
            },
            Argument {
                name: "search_seed",
                set: |c, v| {
                    c.search.seed = whole("search_seed", v)?;
                    Ok(())
                },
                get: |c, py| c.search.seed.into_bound_py_any(py),
            },
            Argument {
                name: "boyan_clock",
                set: |c, v| {
                    c.search.space.boyan_clock = name("boyan_clock", v, from_learner)?;
                    Ok(())
                },
                get: |c, py| named(py, &c.search.space.boyan_clock),
            },
            Argument {
                name: "trace",
                set: |c, v| {
                    c.search.space.trace = name("trace", v, from_learner)?;
                    Ok(())
                },
                get: |c, py| named(py, &c.search.space.trace),
            },
            Argument {
                name: "truncation",
                set: |c, v| {
                    c.search.space.truncation = name("truncation", v, from_learner)?;
                    Ok(())
                },
                get: |c, py| named(py, &c.search.space.truncation),
            },
        ]);
        all.extend(protocol_arguments());
        all.push(
            // Last: a preset's parameters depend on the frame and the representation.
            Argument {
                name: "start",
                set: |c, v| {
                    if v.is_none() {
                        c.search.start = None;
                    } else if v.is_instance_of::<PyString>() {
                        c.start_from(&text("start", v)?).map_err(from_linear)?;
                    } else {
                        let params: Params = depythonized(v, "start")?;
                        params.validate().map_err(from_learner)?;
                        c.search.start = Some(params);
                    }
                    Ok(())
                },
                get: |c, py| match &c.search.start {
                    None => Ok(py.None().into_bound(py)),
                    Some(params) => pythonized(py, params),
                },
            },
        );
        all
    }

    shared_settings!();
}

/// A table's or a search's report.
#[pyclass(name = "Report", module = "scaffolding._native", frozen)]
pub(crate) struct PyReport {
    /// The report as Python objects: what `json` holds, parsed.
    #[pyo3(get)]
    value: Py<PyAny>,
    /// The JSON document `scaffolding experiment … --out` (or `tune-linear --out`) writes.
    #[pyo3(get)]
    json: String,
    /// The Markdown report a table prints and writes, or the table of a search's trials.
    #[pyo3(get)]
    text: String,
}

impl PyReport {
    fn new(py: Python<'_>, report: &impl Serialize, text: String) -> PyResult<Self> {
        let json =
            serde_json::to_string_pretty(report).map_err(|e| error(Kind::Base, e.to_string()))?;
        Ok(Self {
            value: pythonized(py, report)?.unbind(),
            json: json + "\n",
            text,
        })
    }
}

/// A settings class: the settings, made from keyword arguments (those of
/// [`Settings::arguments`]), their `arguments()`, a `repr` that names them, equality and
/// pickling through their serde value; `$methods` are the class's own.
macro_rules! settings_class {
    ($class:ident, $settings:ty, $name:literal, { $($methods:tt)* }) => {
        #[doc = concat!("The settings [`", stringify!($settings), "`] in Python.")]
        #[pyclass(name = $name, module = "scaffolding._native", frozen, eq)]
        #[derive(PartialEq)]
        pub(crate) struct $class($settings);

        #[pymethods]
        impl $class {
            /// The settings with the given keyword arguments, the others at their defaults;
            /// settings that cannot run raise `InvalidConfigError` (or `UnknownNameError`).
            #[new]
            #[pyo3(signature = (**arguments))]
            fn new(arguments: Option<&Bound<'_, PyDict>>) -> PyResult<Self> {
                parse(arguments).map(Self)
            }

            /// The keyword arguments that give these settings; a default object's are the
            /// defaults.
            fn arguments<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
                arguments_of(&self.0, py)
            }

            fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
                let arguments = arguments_of(&self.0, py)?;
                let mut shown = Vec::new();
                for (key, value) in arguments.iter() {
                    shown.push(format!("{key}={}", value.repr()?));
                }
                Ok(format!("{}({})", $name, shown.join(", ")))
            }

            /// Rebuilds settings from `__reduce__`'s JSON.
            #[classmethod]
            #[pyo3(name = "_from_json")]
            fn from_json(_cls: &Bound<'_, PyType>, text: &str) -> PyResult<Self> {
                from_json(text).map(Self)
            }

            /// Pickling through the settings' serde value.
            fn __reduce__<'py>(
                slf: &Bound<'py, Self>,
            ) -> PyResult<(Bound<'py, PyAny>, (String,))> {
                let py = slf.py();
                let json = serde_json::to_string(&slf.get().0)
                    .map_err(|e| error(Kind::Base, e.to_string()))?;
                Ok((slf.get_type().getattr(intern!(py, "_from_json"))?, (json,)))
            }

            $($methods)*
        }
    };
}

settings_class!(PyTable9Config, Table9Config, "Table9Config", {
    /// The keys of the rows in run order (`fsr-world`, …, `rbf-goal-tool`); each row has
    /// `runs` runs.
    fn rows(&self) -> Vec<String> {
        let key = |(repr, frame): (scaffolding::linear_rl::Repr, world2d::Frame)| {
            format!("{repr}-{}", frame.name())
        };
        self.0.rows().into_iter().map(key).collect()
    }

    /// Run `run` of row `row`, single-threaded; its result as a dict.
    fn run<'py>(&self, py: Python<'py>, row: usize, run: usize) -> PyResult<Bound<'py, PyAny>> {
        let result = py
            .detach(|| table9::table9_run(&self.0, row, run))
            .map_err(from_linear)?;
        pythonized(py, &result)
    }

    /// The mutual-information ranking (`None` with `mi_repeats` 0), on the package's thread
    /// pool.
    fn ranking<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let pool = pool::get(py)?;
        let ranking = py
            .detach(|| pool.install(|| table9::table9_ranking(&self.0)))
            .map_err(from_linear)?;
        pythonized(py, &ranking)
    }

    /// The table from every row's runs (row order; a prefix makes a partial table) and the
    /// ranking, as `scaffolding experiment table-9 --out` writes it. `command` is the
    /// command line the report names.
    fn report(
        &self,
        py: Python<'_>,
        rows: &Bound<'_, PyAny>,
        ranking: &Bound<'_, PyAny>,
        wall_seconds: f64,
        command: &str,
    ) -> PyResult<PyReport> {
        let rows: Vec<Vec<RunResult>> = depythonized(rows, "the runs of a table")?;
        let ranking: Option<Ranking> = depythonized(ranking, "the ranking of a table")?;
        let table =
            table9::table9_from_runs(&self.0, rows, ranking, wall_seconds).map_err(from_linear)?;
        PyReport::new(py, &table, table9::table9_markdown(&table, command))
    }
});

settings_class!(PyTable10Config, Table10Config, "Table10Config", {
    /// The keys of the rows in run order (`regular`, `strategy-2-15`, `strategy-3-cos-15`,
    /// …); each row has `runs` runs.
    fn rows(&self) -> Vec<String> {
        self.0.schemes().iter().map(table10::scheme_key).collect()
    }

    /// Run `run` of row `row`, single-threaded; its result as a dict.
    fn run<'py>(&self, py: Python<'py>, row: usize, run: usize) -> PyResult<Bound<'py, PyAny>> {
        let result = py
            .detach(|| table10::table10_run(&self.0, row, run))
            .map_err(from_linear)?;
        pythonized(py, &result)
    }

    /// The table from every row's runs (row order; a prefix makes a partial table), as
    /// `scaffolding experiment table-10 --out` writes it. `command` is the command line the
    /// report names.
    fn report(
        &self,
        py: Python<'_>,
        rows: &Bound<'_, PyAny>,
        wall_seconds: f64,
        command: &str,
    ) -> PyResult<PyReport> {
        let rows: Vec<Vec<RunResult>> = depythonized(rows, "the runs of a table")?;
        let table = table10::table10_from_runs(&self.0, rows, wall_seconds).map_err(from_linear)?;
        PyReport::new(py, &table, table10::table10_markdown(&table, command))
    }
});

settings_class!(PyTuneConfig, TuneConfig, "TuneConfig", {
    /// The parameter sets in trial order (the `start` preset first, if given), as dicts;
    /// each trial has `runs` runs.
    fn trials<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        pythonized(py, &self.0.search.candidates().map_err(from_learner)?)
    }

    /// Run `run` of trial `trial`, single-threaded; its result as a dict.
    fn run<'py>(&self, py: Python<'py>, trial: usize, run: usize) -> PyResult<Bound<'py, PyAny>> {
        let result = py
            .detach(|| linear::tune_run(&self.0, trial, run))
            .map_err(from_linear)?;
        pythonized(py, &result)
    }

    /// The search from every trial's runs (trial order), as `scaffolding tune-linear --out`
    /// writes it; its text is the table of trials the command prints.
    fn report(
        &self,
        py: Python<'_>,
        trials: &Bound<'_, PyAny>,
        wall_seconds: f64,
    ) -> PyResult<PyReport> {
        let runs: Vec<Vec<RunResult>> = depythonized(trials, "the runs of a search")?;
        let report = linear::tune_from_runs(&self.0, runs, wall_seconds).map_err(from_linear)?;
        PyReport::new(py, &report, report.table())
    }
});
