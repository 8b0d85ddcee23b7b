//! The scene-file names of the volume's closed sets (modes, crop regions, filters): one lookup
//! each way over a table of `(name, value)`, so every set parses and prints alike.

/// The value named `name` in `table`.
#[must_use]
pub(crate) fn parse<T: Copy>(table: &[(&str, T)], name: &str) -> Option<T> {
    table.iter().find(|(n, _)| *n == name).map(|&(_, v)| v)
}

/// The name of `value` in `table` (every value of a closed set is in its table; `fallback`
/// only keeps the lookup total).
#[must_use]
pub(crate) fn name_of<T: Copy + PartialEq>(
    table: &[(&'static str, T)],
    value: T,
    fallback: &'static str,
) -> &'static str {
    table
        .iter()
        .find(|(_, v)| *v == value)
        .map_or(fallback, |&(n, _)| n)
}
