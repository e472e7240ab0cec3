//! The thesis' experiments, one module per table: each runs its rows with the pipelines of
//! [`crate::linear`] and [`crate::ranking`] and reports them beside the thesis' values
//! ([`thesis`]) as Markdown and JSON. The JSON holds every curve of the table's figures
//! (evaluation steps, mean ⟨R⟩ and success rate, their standard errors per row), which
//! `python -m scaffolding.plots` draws.
//!
//! - [`table9`]: Tab. 9.1/9.2 and Fig. 9.2/9.3, the frames ranked by R_global and by ⟨M⟩.
//! - [`table10`]: Tab. 10.1/10.2 and Fig. 10.3/10.4, the skill-transfer strategies.

use crate::linear_rl::Protocol;

pub mod table10;
pub mod table9;
pub mod thesis;

/// The closing lines of a table's report: the legend of R_global under `protocol`, `note`, the
/// wall time and the command that produced the table.
pub(crate) fn footer(protocol: &Protocol, note: &str, wall_seconds: f64, command: &str) -> String {
    format!(
        "{} {note} Wall time {wall_seconds:.0} s.\n\nProduced by:\n\n```\n{command}\n```\n",
        r_global_legend(protocol)
    )
}

/// `mean ± sem` with `decimals` decimals, or the mean alone where there is no standard error
/// (`None`: a single run or repeat), never a made-up `± 0`.
#[must_use]
pub fn mean_se(mean: f64, sem: Option<f64>, decimals: usize) -> String {
    match sem {
        Some(sem) => format!("{mean:.decimals$} ± {sem:.decimals$}"),
        None => format!("{mean:.decimals$}"),
    }
}

/// "mean ± standard error over n = 10 runs", or what a single run has instead.
#[must_use]
pub fn over(n: usize, what: &str) -> String {
    if n == 1 {
        format!("n = 1 {what}, so no standard error")
    } else {
        format!("mean ± standard error over n = {n} {what}s")
    }
}

/// What R_global and steps to 80 % mean under `p`, for the legends of Tables 9 and 10.
fn r_global_legend(p: &Protocol) -> String {
    format!(
        "R_global = Σ of ⟨R⟩ over {} evaluation points ({} greedy Extension-of-Reach episodes \
         each) during {} learning steps; {}; r_goal = 10, so at most {}. Steps to 80 %: first \
         evaluation point where the mean success rate reaches 0.8 (the thesis reads it off its \
         curves, hence ≈).",
        p.eval_points,
        p.eval_episodes,
        p.steps,
        over(p.runs, "run"),
        10 * p.eval_points,
    )
}

/// A table's JSON without its wall times, to compare every other number.
#[cfg(test)]
pub(crate) fn untimed(table: &impl serde::Serialize) -> serde_json::Value {
    let mut v = serde_json::to_value(table).unwrap();
    v["wall_seconds"] = 0.into();
    for r in v["results"].as_array_mut().unwrap() {
        r["wall_seconds"] = 0.into();
        r["run_wall_seconds_mean"] = 0.into();
        for run in r["runs"].as_array_mut().unwrap() {
            run["wall_seconds"] = 0.into();
        }
    }
    v
}
