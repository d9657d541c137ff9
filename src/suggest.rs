//! "Did you mean …?" suggestions for misspelt names (block types, ports, parameters).

/// The known names closest to `name` (Jaro–Winkler similarity ≥ 0.8, or one a prefix of the
/// other), best first, at most three.
pub fn nearest<'a>(name: &str, known: impl IntoIterator<Item = &'a str>) -> Vec<&'a str> {
    let mut scored: Vec<(f64, &str)> = known
        .into_iter()
        .map(|k| (strsim::jaro_winkler(name, k), k))
        .filter(|(score, k)| {
            *score >= 0.8 || (!name.is_empty() && (k.starts_with(name) || name.starts_with(*k)))
        })
        .collect();
    scored.sort_by(|a, b| b.0.total_cmp(&a.0).then_with(|| a.1.cmp(b.1)));
    scored.dedup_by(|a, b| a.1 == b.1);
    scored.into_iter().take(3).map(|(_, k)| k).collect()
}

/// `"; did you mean `a` or `b`?"`, or `""` when nothing is close.
pub fn did_you_mean<'a>(name: &str, known: impl IntoIterator<Item = &'a str>) -> String {
    let near = nearest(name, known);
    match near.as_slice() {
        [] => String::new(),
        [one] => format!("; did you mean `{one}`?"),
        many => {
            let quoted: Vec<String> = many.iter().map(|k| format!("`{k}`")).collect();
            format!("; did you mean {}?", quoted.join(" or "))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn close_names_are_suggested_best_first() {
        let known = ["integrator", "intercept", "gain", "sum"];
        assert_eq!(nearest("integrater", known), ["integrator", "intercept"]);
        assert!(nearest("zzz", known).is_empty());
        assert_eq!(did_you_mean("gian", known), "; did you mean `gain`?");
    }
}
