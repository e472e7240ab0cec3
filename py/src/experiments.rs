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

use pyo3::prelude::*;
use pyo3::types::{PyDict, PyString, PyType};
use pyo3::{IntoPyObjectExt, intern};
use scaffolding::curriculum::{Similarity, Strategy};
use scaffolding::experiments::table9::{self, Table9Config};
use scaffolding::experiments::table10::{self, Table10Config};
use scaffolding::linear::{self, TuneConfig};
use scaffolding::linear_rl::{BoyanClock, Params, Repr, RunResult, TraceMode, Truncation};
use scaffolding::ranking::Ranking;
use serde::Serialize;
use serde::de::DeserializeOwned;
use world2d::{Frame, NoiseActions, Scenario, WorldConfig};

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

    /// Refuses settings that cannot run.
    fn check(&self) -> PyResult<()>;
}

/// The type of a settings field that a keyword argument sets as it is: read from a Python
/// value (a user's mistake an `InvalidConfigError` or `UnknownNameError` that names the
/// argument), and shown as Python sees it (a choice by its name).
trait Field: Sized {
    fn read(what: &str, value: &Bound<'_, PyAny>) -> PyResult<Self>;

    fn shown<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>>;
}

/// The keyword argument `$name` that sets the field `$field` (a path below the settings, in
/// an `impl Settings`).
macro_rules! field {
    ($name:literal, $($field:ident).+) => {
        Argument {
            name: $name,
            set: |c: &mut Self, v| {
                c.$($field).+ = Field::read($name, v)?;
                Ok(())
            },
            get: |c: &Self, py| c.$($field).+.shown(py),
        }
    };
}

/// The keyword arguments of the runs' protocol and of their parameters' preset, which every
/// settings type has (its fields `protocol` and `preset`, if `preset` is given).
macro_rules! protocol_arguments {
    () => {
        [
            field!("steps", protocol.steps),
            field!("eval_points", protocol.eval_points),
            field!("eval_episodes", protocol.eval_episodes),
            field!("runs", protocol.runs),
            field!("seed", protocol.seed),
        ]
    };
    (preset) => {{
        let [steps, points, episodes, runs, seed] = protocol_arguments!();
        [
            steps,
            points,
            episodes,
            runs,
            seed,
            field!("preset", preset),
        ]
    }};
}

/// The methods every settings type implements alike: each checks itself with its `validate`.
macro_rules! shared_settings {
    () => {
        fn check(&self) -> PyResult<()> {
            self.validate().map_err(from_linear)
        }
    };
}

impl Field for usize {
    fn read(what: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        usize::try_from(whole(what, value)?)
            .map_err(|_| error(Kind::InvalidConfig, format!("{what} is too large")))
    }

    fn shown<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.into_bound_py_any(py)
    }
}

impl Field for u64 {
    fn read(what: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        whole(what, value)
    }

    fn shown<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.into_bound_py_any(py)
    }
}

impl Field for bool {
    fn read(what: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        flag(what, value)
    }

    fn shown<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.into_bound_py_any(py)
    }
}

impl Field for String {
    fn read(what: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        value.extract().map_err(|_| {
            error(
                Kind::InvalidConfig,
                format!("{what} must be a string, got {}", repr(value)),
            )
        })
    }

    fn shown<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.into_bound_py_any(py)
    }
}

/// A list of values (not a string, which would be a list of letters).
impl<T: Field> Field for Vec<T> {
    fn read(what: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
        let items: Option<Vec<Bound<'_, PyAny>>> = if value.is_instance_of::<PyString>() {
            None
        } else {
            value.extract().ok()
        };
        let items = items.ok_or_else(|| {
            error(
                Kind::InvalidConfig,
                format!("{what} must be a list, got {}", repr(value)),
            )
        })?;
        items.iter().map(|v| T::read(what, v)).collect()
    }

    fn shown<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let items = self
            .iter()
            .map(|v| v.shown(py))
            .collect::<PyResult<Vec<_>>>()?;
        items.into_bound_py_any(py)
    }
}

/// Choices read by their names (`FromStr`, its error made a Python one by `$unknown`), and
/// shown by their `name()` or, for those without one, by their serde form (`updates`, `all`).
macro_rules! choices {
    ($shown:ident: $($choice:ty => $unknown:path),+ $(,)?) => {$(
        impl Field for $choice {
            fn read(what: &str, value: &Bound<'_, PyAny>) -> PyResult<Self> {
                String::read(what, value)?.parse().map_err($unknown)
            }

            fn shown<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
                choices!(@$shown self, py)
            }
        }
    )+};
    (@name $value:ident, $py:ident) => { $value.name().into_bound_py_any($py) };
    (@serde $value:ident, $py:ident) => { pythonized($py, $value) };
}

choices!(name:
    Frame => from_world,
    Scenario => from_world,
    Repr => from_repr,
    Strategy => from_curriculum,
    Similarity => from_curriculum,
);
choices!(serde:
    NoiseActions => from_world,
    BoyanClock => from_learner,
    TraceMode => from_learner,
    Truncation => from_learner,
);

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

fn pythonized<'py>(py: Python<'py>, value: &impl Serialize) -> PyResult<Bound<'py, PyAny>> {
    pythonize::pythonize(py, value).map_err(|e| error(Kind::Base, e.to_string()))
}

fn depythonized<T: DeserializeOwned>(value: &Bound<'_, PyAny>, what: &str) -> PyResult<T> {
    pythonize::depythonize(value).map_err(|e| error(Kind::InvalidConfig, format!("{what}: {e}")))
}

impl Settings for Table9Config {
    const NAME: &'static str = "Table9Config";

    fn arguments() -> Vec<Argument<Self>> {
        let mut all = vec![
            field!("frames", frames),
            field!("reprs", reprs),
            field!("mi_repeats", ranking.repeats),
            field!("mi_samples", ranking.samples),
            field!("mi_transitions", ranking.transitions),
        ];
        all.extend(protocol_arguments!(preset));
        all
    }

    shared_settings!();
}

impl Settings for Table10Config {
    const NAME: &'static str = "Table10Config";

    fn arguments() -> Vec<Argument<Self>> {
        let mut all = vec![
            field!("learner", repr),
            field!("n_sources", n_sources),
            field!("strategies", strategies),
            field!("metrics", similarities),
            field!("cluster_samples", cluster_samples),
        ];
        all.extend(protocol_arguments!(preset));
        all
    }

    shared_settings!();
}

impl Settings for TuneConfig {
    const NAME: &'static str = "TuneConfig";

    fn arguments() -> Vec<Argument<Self>> {
        let mut all = vec![
            field!("scenario", world.scenario),
            field!("frame", world.frame),
            field!("repr", repr),
            Argument {
                name: "no_mask",
                set: |c, v| {
                    c.use_action_mask = !flag("no_mask", v)?;
                    Ok(())
                },
                get: |c, py| (!c.use_action_mask).into_bound_py_any(py),
            },
            field!("contact_reward", world.contact_reward),
            field!("noise_actions", world.noise_actions),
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
            field!("trials", search.trials),
            field!("search_seed", search.seed),
            field!("boyan_clock", search.space.boyan_clock),
            field!("trace", search.space.trace),
            field!("truncation", search.space.truncation),
        ];
        all.extend(protocol_arguments!());
        all.push(
            // Last: a preset's parameters depend on the frame and the representation.
            Argument {
                name: "start",
                set: |c, v| {
                    if v.is_none() {
                        c.search.start = None;
                    } else if v.is_instance_of::<PyString>() {
                        c.start_from(&String::read("start", v)?)
                            .map_err(from_linear)?;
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
