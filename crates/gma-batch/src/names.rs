//! "Did you mean" hints for misspelt parameter and effect names, by the one rule of every such
//! hint in gma ([`gma_scene::nearest`]).

use gma_scene::nearest;

/// ` (did you mean `x`?)` or nothing.
pub(crate) fn hint(name: &str, valid: &[&str]) -> String {
    match nearest(name, valid) {
        Some(n) => format!(" (did you mean `{n}`?)"),
        None => String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plausible_typo_gets_a_hint_and_another_name_none() {
        let valid = ["k_c", "k_t", "sigma_cc", "plasticity"];
        assert_eq!(hint("k_cc", &valid), " (did you mean `k_c`?)");
        assert_eq!(hint("viscosity_modulus", &valid), "");
    }
}
