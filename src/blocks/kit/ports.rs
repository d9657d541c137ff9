//! Port names shared by the block families.

/// The name of the `i`-th (0-based) numbered port: `numbered("in", 0)` is `in1`, as in Simulink.
pub(crate) fn numbered(prefix: &str, i: usize) -> String {
    format!("{prefix}{}", i + 1)
}
