//! The nearest valid name to a misspelt one (column names, keys, parameter names), for the
//! "did you mean" part of error messages.

/// The Levenshtein distance between two names.
fn edit_distance(a: &str, b: &str) -> usize {
    let b: Vec<char> = b.chars().collect();
    let mut row: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.chars().enumerate() {
        let mut diagonal = row[0];
        row[0] = i + 1;
        for (j, &cb) in b.iter().enumerate() {
            let above = row[j + 1];
            row[j + 1] = (above + 1).min(row[j] + 1).min(diagonal + usize::from(ca != cb));
            diagonal = above;
        }
    }
    row[b.len()]
}

/// The valid name nearest to `name` (case-insensitive), if it is near enough to be a typo.
pub(crate) fn nearest<'k>(name: &str, valid: &[&'k str]) -> Option<&'k str> {
    let lower = name.to_lowercase();
    valid
        .iter()
        .map(|&v| (edit_distance(&lower, v), v))
        .filter(|&(d, v)| d <= 2.max(v.len() / 3))
        .min_by_key(|&(d, _)| d)
        .map(|(_, v)| v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn suggests_only_plausible_typos() {
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        let valid = ["sigma_kpa", "sigma_mpa", "strain_percent", "strain", "void_ratio"];
        assert_eq!(nearest("sigma_kPa", &valid), Some("sigma_kpa"));
        assert_eq!(nearest("strain_pct", &valid), Some("strain_percent"));
        assert_eq!(nearest("voidratio", &valid), Some("void_ratio"));
        assert_eq!(nearest("temperature", &valid), None);
    }
}
