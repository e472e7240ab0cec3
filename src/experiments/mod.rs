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

/// What R_global and steps to 80 % mean under `p`, for the legends of Tables 9 and 10.
fn r_global_legend(p: &Protocol) -> String {
    format!(
        "R_global = Σ of ⟨R⟩ over {} evaluation points ({} greedy Extension-of-Reach episodes \
         each) during {} learning steps; mean ± standard error over {} runs; r_goal = 10, so at \
         most {}. Steps to 80 %: first evaluation point where the mean success rate reaches 0.8 \
         (the thesis reads it off its curves, hence ≈).",
        p.eval_points,
        p.eval_episodes,
        p.steps,
        p.runs,
        10 * p.eval_points,
    )
}
