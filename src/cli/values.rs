//! Value parsers shared by the subcommands, so that every flag shows and checks its values the
//! same way: choices list their names in `--help` (`[possible values: …]`) and counts that
//! cannot be zero say so when they are.

use std::fmt::Display;
use std::str::FromStr;

use clap::builder::{PossibleValuesParser, TypedValueParser};

/// One of `names`, parsed with `T`'s [`FromStr`]; `--help` and errors list the names.
pub(crate) fn one_of<T>(
    names: impl IntoIterator<Item = &'static str>,
) -> impl TypedValueParser<Value = T>
where
    T: FromStr + Clone + Send + Sync + 'static,
    T::Err: Display,
{
    PossibleValuesParser::new(names).try_map(|name| name.parse::<T>().map_err(|e| e.to_string()))
}

/// A whole number of at least 1 (a count for which zero means nothing to do).
pub(crate) fn at_least_one<T>(text: &str) -> Result<T, String>
where
    T: FromStr + PartialOrd + From<u8>,
{
    match text.parse::<T>() {
        Ok(n) if n >= T::from(1) => Ok(n),
        _ => Err(format!(
            "expected a whole number of at least 1, got `{text}`"
        )),
    }
}

/// A default that Rust computes, as `default_value` takes it: `values` comma-separated (the
/// way list-valued flags take and show them), made `'static` once per command line.
pub(crate) fn listed<T: Display>(values: impl IntoIterator<Item = T>) -> &'static str {
    let text: Vec<String> = values.into_iter().map(|v| v.to_string()).collect();
    Box::leak(text.join(",").into_boxed_str())
}

/// The name of a choice without a `Display` (`all`, `updates`) as its serde form writes it,
/// for a `default_value`.
pub(crate) fn serde_name(value: &impl serde::Serialize) -> &'static str {
    match serde_json::to_value(value) {
        Ok(serde_json::Value::String(name)) => Box::leak(name.into_boxed_str()),
        other => unreachable!("a choice serialises as its name, not {other:?}"),
    }
}
