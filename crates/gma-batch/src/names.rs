//! The nearest valid name to a misspelt one, for "did you mean" hints (the same rule as the
//! scene reader's: an edit distance of at most 2, or a third of the name's length).

/// The valid name nearest to `name` (compared in lower case), if one is a plausible typo.
pub fn nearest<'k>(name: &str, valid: &[&'k str]) -> Option<&'k str> {
    let lower = name.to_lowercase();
    valid
        .iter()
        .map(|&v| (edit_distance(&lower, v), v))
        .filter(|&(d, v)| d <= 2.max(v.len() / 3))
        .min_by_key(|&(d, _)| d)
        .map(|(_, v)| v)
}

/// ` (did you mean `x`?)` or nothing.
pub(crate) fn hint(name: &str, valid: &[&str]) -> String {
    match nearest(name, valid) {
        Some(n) => format!(" (did you mean `{n}`?)"),
        None => String::new(),
    }
}

/// Levenshtein distance over characters.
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plausible_typos_get_a_suggestion_and_others_do_not() {
        let valid = ["k_c", "k_t", "sigma_cc", "plasticity"];
        assert_eq!(nearest("k_cc", &valid), Some("k_c"));
        assert_eq!(nearest("Sigma_C", &valid), Some("sigma_cc"));
        assert_eq!(nearest("plastcity", &valid), Some("plasticity"));
        assert_eq!(nearest("viscosity_modulus", &valid), None);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
        assert_eq!(hint("k_cc", &valid), " (did you mean `k_c`?)");
    }
}
