//! The STATEV encoding (`docs/umat.md`, "STATEV"): six values per computed direction, then
//! the trailing outputs, chosen so that an all-zero STATEV — what Abaqus and Kratos start from
//! — is the virgin state, and so that every state round-trips bit for bit.

use gma_law::PairState;

/// Values per direction.
pub const PER_DIRECTION: usize = 6;

/// Values after the directions: the void ratio at the end of the increment, the stored
/// elastic energy density (J/m³) and the energy density dissipated so far (J/m³).
pub const TRAILING: usize = 3;

/// The trailing slot of the void ratio (0-based, after the directions).
pub const VOID_RATIO: usize = 0;
/// The trailing slot of the stored elastic energy density.
pub const ENERGY: usize = 1;
/// The trailing slot of the dissipated energy density.
pub const DISSIPATED: usize = 2;

/// NSTATV for `n_directions` computed directions.
pub fn nstatv(n_directions: usize) -> usize {
    PER_DIRECTION * n_directions + TRAILING
}

/// `1 − D` from its slot: a zero with a zero companion (`tan(πD/2)` or `κ`) is the virgin
/// `1 − D = 1`; any other value is `1 − D` itself (which lies in `(0, 1]` and is zero only
/// where the damage variable has overflowed, with a non-zero companion).
fn one_minus(slot: f64, companion: f64) -> f64 {
    if slot == 0.0 && companion == 0.0 { 1.0 } else { slot }
}

/// The state of one direction from its six slots.
///
/// # Errors
/// A message naming the slot (1-based, as STATEV(i)) for a value no state has: not finite,
/// a negative damage or plastic variable, `1 − D` outside `[0, 1]`.
pub fn decode(slots: &[f64], first: usize) -> Result<PairState, String> {
    debug_assert_eq!(slots.len(), PER_DIRECTION);
    let s = PairState {
        tan_d_eta: slots[0],
        one_minus_d_eta: one_minus(slots[1], slots[0]),
        kappa_tau: slots[2],
        one_minus_d_tau: one_minus(slots[3], slots[2]),
        lambda_t: slots[4],
        lambda_c: slots[5],
    };
    let names = ["tan(πD_η/2)", "1 − D_η", "κ_τ", "1 − D_τ", "λ_t", "λ_c"];
    for (i, v) in slots.iter().enumerate() {
        let ok = v.is_finite() && *v >= 0.0 && (i % 2 == 0 || i > 3 || *v <= 1.0);
        if !ok {
            let range = if i == 1 || i == 3 { "in [0, 1] (0: undamaged)" } else { "≥ 0" };
            return Err(format!(
                "STATEV({}) = {v}: expected {} of direction {} {range}",
                first + i + 1,
                names[i],
                first / PER_DIRECTION + 1
            ));
        }
    }
    Ok(s)
}

/// The six slots of a state.
pub fn encode(s: &PairState) -> [f64; PER_DIRECTION] {
    [s.tan_d_eta, s.one_minus_d_eta, s.kappa_tau, s.one_minus_d_tau, s.lambda_t, s.lambda_c]
}

/// Decodes the states of every direction from a STATEV of `states.len()` directions (the
/// trailing slots are not read here).
///
/// # Errors
/// As [`decode`], for the first bad slot.
pub fn decode_all(statev: &[f64], states: &mut [PairState]) -> Result<(), String> {
    for (j, (s, slots)) in states.iter_mut().zip(statev.chunks_exact(PER_DIRECTION)).enumerate() {
        *s = decode(slots, j * PER_DIRECTION)?;
    }
    Ok(())
}

/// Writes the states of every direction into the first `6 n` slots of `statev`.
pub fn encode_all(states: &[PairState], statev: &mut [f64]) {
    for (s, slots) in states.iter().zip(statev.chunks_exact_mut(PER_DIRECTION)) {
        slots.copy_from_slice(&encode(s));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeros_are_the_virgin_state_and_states_round_trip_bit_for_bit() {
        assert_eq!(decode(&[0.0; 6], 0).unwrap(), PairState::VIRGIN);
        assert_eq!(decode(&encode(&PairState::VIRGIN), 0).unwrap(), PairState::VIRGIN);
        let s = PairState {
            tan_d_eta: 0.3,
            one_minus_d_eta: 0.8145,
            kappa_tau: 1e-3,
            one_minus_d_tau: (-1e-3f64).exp(),
            lambda_t: 2e-9,
            lambda_c: 1e-7,
        };
        assert_eq!(decode(&encode(&s), 0).unwrap(), s);
        // Damage beyond the range of f64 (1 − D = 0 with κ > 0) is not read as undamaged.
        let gone = PairState { kappa_tau: 800.0, one_minus_d_tau: 0.0, ..PairState::VIRGIN };
        assert_eq!(decode(&encode(&gone), 0).unwrap().one_minus_d_tau, 0.0);
    }

    #[test]
    fn a_slot_no_state_has_is_named() {
        let m = decode(&[0.0, 0.0, 0.0, 1.5, 0.0, 0.0], 12).unwrap_err();
        assert_eq!(m, "STATEV(16) = 1.5: expected 1 − D_τ of direction 3 in [0, 1] (0: undamaged)");
        let m = decode(&[0.0, 0.0, 0.0, 0.0, -1.0, 0.0], 0).unwrap_err();
        assert_eq!(m, "STATEV(5) = -1: expected λ_t of direction 1 ≥ 0");
        assert!(decode(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], 0).is_err());
        assert_eq!(nstatv(151), 909);
    }
}
