//! Command-line overrides of a scene's keys (`gma run --set k_c=3.1e8`): each `KEY=VALUE`
//! replaces one key of the TOML text before the scene is read, so the value is validated by
//! the scene reader like one written in the file.

use toml::{Table, Value};

use crate::SceneError;
use crate::read::nearest;

/// The tables a `--set` key may name (`section.key`); a bare key is a `[material]` key.
pub const SET_SECTIONS: [&str; 6] = ["material", "geometry", "grid", "effects", "solver", "output"];

/// The scene text `text` with every `KEY=VALUE` of `sets` applied, in order, as if the file
/// said so. `KEY` is `section.key` for a key of one of [`SET_SECTIONS`], or a bare `key` of
/// `[material]` (`k_c`, `preset`, `scale_with_k_c`, …); `VALUE` is a TOML value (`3.1e8`,
/// `true`, `360`, `"masado"`; a bare word is taken as a string). The key itself is checked
/// when the result is read ([`crate::Scene::from_toml`] names `material.k_c` and suggests
/// the nearest valid key); comments of the file are not kept.
///
/// # Errors
/// [`SceneError::Syntax`] for text that is not TOML; [`SceneError::Invalid`] (naming
/// `--set` and the argument) for an argument without `=`, with an empty key or value, with a
/// section that is not one of [`SET_SECTIONS`], or whose section is not a table in the file.
pub fn apply_sets(text: &str, sets: &[String]) -> Result<String, SceneError> {
    if sets.is_empty() {
        return Ok(text.to_owned());
    }
    let mut table: Table =
        text.parse().map_err(|e: toml::de::Error| SceneError::Syntax { message: e.to_string() })?;
    for arg in sets {
        let bad = |expected: String| SceneError::Invalid {
            key: "--set".into(),
            value: format!("\"{arg}\""),
            expected,
        };
        let Some((key, value)) = arg.split_once('=') else {
            return Err(bad("KEY=VALUE, e.g. k_c=3.1e8 or grid.n_theta=720".into()));
        };
        let (key, value) = (key.trim(), value.trim());
        if key.is_empty() || value.is_empty() {
            return Err(bad("KEY=VALUE with a key and a value, e.g. k_c=3.1e8".into()));
        }
        let (section, name) = key.split_once('.').unwrap_or(("material", key));
        if !SET_SECTIONS.contains(&section) || name.is_empty() || name.contains('.') {
            let hint = nearest(section, &SET_SECTIONS)
                .map(|s| format!(" (did you mean `{s}.{name}`?)"))
                .unwrap_or_default();
            return Err(bad(format!(
                "a key of [material] (k_c) or section.key with section one of {}{hint}",
                SET_SECTIONS.join(", ")
            )));
        }
        let parsed = parse_value(value);
        let entry = table.entry(section.to_owned()).or_insert_with(|| Value::Table(Table::new()));
        let Value::Table(t) = entry else {
            return Err(bad(format!("`{section}` to be a table in the scene to set `{name}` in")));
        };
        t.insert(name.to_owned(), parsed);
    }
    Ok(table.to_string())
}

/// A command-line value as TOML: a number, boolean, quoted string or array as written, else
/// the bare word as a string (`preset=masado`).
fn parse_value(value: &str) -> Value {
    let wrapped = format!("v = {value}");
    match wrapped.parse::<Table>() {
        Ok(mut t) => t.remove("v").unwrap_or_else(|| Value::String(value.to_owned())),
        Err(_) => Value::String(value.to_owned()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Scene;

    const SCENE: &str = "name = \"s\"\n[material]\npreset = \"toyoura\"\n[[stage]]\n\
                         kind = \"load\"\nuntil = { strain = 0.01 }\n";

    fn scene(sets: &[&str]) -> Result<Scene, SceneError> {
        let sets: Vec<String> = sets.iter().map(|s| (*s).to_owned()).collect();
        Scene::from_toml(&apply_sets(SCENE, &sets)?)
    }

    #[test]
    fn sets_act_as_if_the_file_said_so() {
        let s = scene(&["k_c=3.1e8", "grid.n_theta=72", "material.preset=masado"]).unwrap();
        assert_eq!(s.params.k_c, 3.1e8);
        assert_eq!(s.n_theta, 72);
        // The other parameters are masado's (k_t is a k_c-tied one, left as the preset's).
        assert_eq!(s.params.k_t, gma_law::Specimen::Masado.params().k_t);
        let scaled = scene(&["k_c=3.1e8", "scale_with_k_c=true"]).unwrap();
        assert_eq!(scaled.params, gma_law::Specimen::Toyoura.params().scaled_to_k_c(3.1e8));
        // Later sets win.
        assert_eq!(scene(&["k_c=1e8", "k_c=2e8"]).unwrap().params.k_c, 2e8);
    }

    #[test]
    fn bad_sets_name_the_key_and_the_value() {
        let message = |sets: &[&str]| scene(sets).unwrap_err().to_string();
        assert_eq!(
            message(&["k_c"]),
            "`--set` = \"k_c\": expected KEY=VALUE, e.g. k_c=3.1e8 or grid.n_theta=720"
        );
        assert!(message(&["k_c=abc"]).contains("`material.k_c` = \"abc\""));
        assert!(message(&["k_c=-1"]).contains("`material.k_c` = -1"));
        let unknown = message(&["kc=3e8"]);
        assert!(
            unknown.contains("`material.kc`") && unknown.contains("`material.k_c`"),
            "{unknown}"
        );
        let section = message(&["gird.n_theta=72"]);
        assert!(section.contains("\"gird.n_theta=72\"") && section.contains("grid.n_theta"));
    }
}
