//! Reading a parsed TOML table key by key, so that every error names its full key path, the
//! value found and what was expected, and unknown keys come back with the nearest valid one.

use toml::{Table, Value};

use crate::SceneError;

/// One TOML table with the path that leads to it (`""`, `"material"`, `"stage[2].until"`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Section<'a> {
    pub path: &'a str,
    pub table: &'a Table,
}

/// The dotted key of `key` inside the section at `path`.
pub(crate) fn join(path: &str, key: &str) -> String {
    if path.is_empty() { key.to_owned() } else { format!("{path}.{key}") }
}

/// The type of a TOML value, as a user would name it.
fn type_name(v: &Value) -> &'static str {
    match v {
        Value::String(_) => "a string",
        Value::Integer(_) => "an integer",
        Value::Float(_) => "a number",
        Value::Boolean(_) => "a boolean",
        Value::Datetime(_) => "a date",
        Value::Array(_) => "an array",
        Value::Table(_) => "a table",
    }
}

/// A value for an error message: its TOML form, shortened.
pub(crate) fn show(v: &Value) -> String {
    let s = match v {
        Value::Table(_) => "{ … }".to_owned(),
        other => other.to_string(),
    };
    if s.chars().count() > 60 {
        format!("{}…", s.chars().take(60).collect::<String>())
    } else {
        s
    }
}

/// The Levenshtein distance between two keys.
/// A number as a person writes it: plain where that is short, in exponent form where it is
/// very small or very large (`1e-300`, not three hundred zeros).
pub(crate) fn number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e7).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// The Levenshtein distance between two names, over characters.
pub(crate) fn edit_distance(a: &str, b: &str) -> usize {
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

/// The valid name nearest to `key` (compared in lower case), if it is near enough to be a
/// plausible typo: an edit distance of at most 2, or a third of the valid name's length. The
/// one rule of every "did you mean" in gma (scene keys, CSV columns, parameter and effect
/// names).
pub fn nearest<'k>(key: &str, valid: &[&'k str]) -> Option<&'k str> {
    let lower = key.to_lowercase();
    valid
        .iter()
        .map(|&v| (edit_distance(&lower, v), v))
        .filter(|&(d, v)| d <= 2.max(v.len() / 3))
        .min_by_key(|&(d, _)| d)
        .map(|(_, v)| v)
}

impl<'a> Section<'a> {
    pub fn new(path: &'a str, table: &'a Table) -> Self {
        Self { path, table }
    }

    fn key(&self, key: &str) -> String {
        join(self.path, key)
    }

    fn wrong_type(&self, key: &str, v: &Value, expected: &str) -> SceneError {
        SceneError::WrongType {
            key: self.key(key),
            value: show(v),
            found: type_name(v),
            expected: expected.to_owned(),
        }
    }

    /// Refuses any key that is not in `valid`, suggesting the nearest valid one.
    pub fn only(&self, valid: &[&str]) -> Result<(), SceneError> {
        for key in self.table.keys() {
            if !valid.contains(&key.as_str()) {
                return Err(SceneError::UnknownKey {
                    key: self.key(key),
                    suggestion: nearest(key, valid).map(|s| self.key(s)),
                    valid: valid.join(", "),
                });
            }
        }
        Ok(())
    }

    pub fn has(&self, key: &str) -> bool {
        self.table.contains_key(key)
    }

    /// A number (integers are accepted), which must be finite.
    pub fn f64(&self, key: &str, expected: &str) -> Result<Option<f64>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Float(x)) if x.is_finite() => Ok(Some(*x)),
            Some(Value::Integer(i)) => Ok(Some(*i as f64)),
            Some(v @ Value::Float(_)) => Err(SceneError::Invalid {
                key: self.key(key),
                value: show(v),
                expected: format!("a finite number: {expected}"),
            }),
            Some(v) => Err(self.wrong_type(key, v, &format!("a number: {expected}"))),
        }
    }

    pub fn required_f64(&self, key: &str, expected: &str) -> Result<f64, SceneError> {
        self.f64(key, expected)?.ok_or_else(|| SceneError::Missing {
            key: self.key(key),
            expected: format!("a number: {expected}"),
        })
    }

    pub fn usize(&self, key: &str, expected: &str) -> Result<Option<usize>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(v @ Value::Integer(i)) => {
                usize::try_from(*i).map(Some).map_err(|_| SceneError::Invalid {
                    key: self.key(key),
                    value: show(v),
                    expected: format!("a non-negative integer: {expected}"),
                })
            }
            Some(v) => Err(self.wrong_type(key, v, &format!("an integer: {expected}"))),
        }
    }

    pub fn bool(&self, key: &str) -> Result<Option<bool>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Boolean(b)) => Ok(Some(*b)),
            Some(v) => Err(self.wrong_type(key, v, "true or false")),
        }
    }

    pub fn str(&self, key: &str, expected: &str) -> Result<Option<&'a str>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::String(s)) => Ok(Some(s)),
            Some(v) => Err(self.wrong_type(key, v, &format!("a string: {expected}"))),
        }
    }

    /// A string that must be one of `choices`.
    pub fn choice(
        &self,
        key: &str,
        choices: &[&'static str],
    ) -> Result<Option<&'static str>, SceneError> {
        let expected = format!(
            "one of {}",
            choices.iter().map(|c| format!("\"{c}\"")).collect::<Vec<_>>().join(", ")
        );
        let Some(s) = self.str(key, &expected)? else { return Ok(None) };
        match choices.iter().find(|&&c| c == s) {
            Some(&c) => Ok(Some(c)),
            None => Err(SceneError::Invalid {
                key: self.key(key),
                value: format!("\"{s}\""),
                expected: match nearest(s, choices) {
                    Some(n) => format!("{expected} (did you mean \"{n}\"?)"),
                    None => expected,
                },
            }),
        }
    }

    pub fn table(&self, key: &str) -> Result<Option<&'a Table>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Table(t)) => Ok(Some(t)),
            Some(v) => Err(self.wrong_type(key, v, "a table")),
        }
    }

    pub fn f64_array(&self, key: &str, expected: &str) -> Result<Option<Vec<f64>>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::Float(x) if x.is_finite() => Ok(*x),
                    Value::Integer(n) => Ok(*n as f64),
                    other => Err(SceneError::WrongType {
                        key: format!("{}[{i}]", self.key(key)),
                        value: show(other),
                        found: type_name(other),
                        expected: format!("a finite number: {expected}"),
                    }),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(v) => Err(self.wrong_type(key, v, &format!("an array of numbers: {expected}"))),
        }
    }

    pub fn str_array(&self, key: &str, expected: &str) -> Result<Option<Vec<&'a str>>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::String(s) => Ok(s.as_str()),
                    other => Err(SceneError::WrongType {
                        key: format!("{}[{i}]", self.key(key)),
                        value: show(other),
                        found: type_name(other),
                        expected: format!("a string: {expected}"),
                    }),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(v) => Err(self.wrong_type(key, v, &format!("an array of strings: {expected}"))),
        }
    }

    /// An array of tables (`[[stage]]`).
    pub fn tables(&self, key: &str) -> Result<Option<Vec<&'a Table>>, SceneError> {
        match self.table.get(key) {
            None => Ok(None),
            Some(Value::Array(items)) => items
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::Table(t) => Ok(t),
                    other => Err(SceneError::WrongType {
                        key: format!("{}[{i}]", self.key(key)),
                        value: show(other),
                        found: type_name(other),
                        expected: "a table ([[stage]])".to_owned(),
                    }),
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
            Some(v) => Err(self.wrong_type(key, v, "an array of tables ([[stage]] sections)")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn edit_distance_counts_single_edits() {
        assert_eq!(edit_distance("duffing", "duffing"), 0);
        assert_eq!(edit_distance("dufing", "duffing"), 1);
        assert_eq!(edit_distance("n_teta", "n_theta"), 1);
        assert_eq!(edit_distance("abc", "cab"), 2);
        assert_eq!(edit_distance("", "four"), 4);
    }

    #[test]
    fn nearest_suggests_only_plausible_typos() {
        let valid = ["duffing", "plasticity", "normal_damage"];
        assert_eq!(nearest("dufing", &valid), Some("duffing"));
        assert_eq!(nearest("Plasticty", &valid), Some("plasticity"));
        assert_eq!(nearest("viscosity", &valid), None);
        // CSV columns and parameter names, as gma-fit and gma-batch use it.
        let columns = ["sigma_kpa", "sigma_mpa", "strain_percent", "strain", "void_ratio"];
        assert_eq!(nearest("sigma_kPa", &columns), Some("sigma_kpa"));
        assert_eq!(nearest("strain_pct", &columns), Some("strain_percent"));
        assert_eq!(nearest("voidratio", &columns), Some("void_ratio"));
        assert_eq!(nearest("temperature", &columns), None);
        assert_eq!(nearest("k_cc", &["k_c", "k_t", "sigma_cc"]), Some("k_c"));
    }
}
