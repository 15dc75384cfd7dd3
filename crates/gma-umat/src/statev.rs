//! The STATEV encoding (`docs/umat.md`, "STATEV"): six values per computed direction (nine
//! with tangential plasticity: the slip's two components and the slip length follow), then
//! the trailing outputs, chosen so that an all-zero STATEV — what Abaqus and Kratos start from
//! — is the virgin state, and so that every state round-trips bit for bit.

use gma_homogenizer::{StateKind, States, StatesRef};
use gma_law::{PairState, SlidingState};

/// Values per direction of a law without tangential plasticity.
pub const PER_DIRECTION: usize = 6;

/// Values per direction with tangential plasticity: the six of [`PER_DIRECTION`], the slip
/// `u_τᵖ` (two components, m) and the slip length `γ` (m).
pub const PER_SLIDING_DIRECTION: usize = 9;

/// Values after the directions: the void ratio at the end of the increment, the stored
/// elastic energy density (J/m³) and the energy density dissipated so far (J/m³).
pub const TRAILING: usize = 3;

/// The trailing slot of the void ratio (0-based, after the directions).
pub const VOID_RATIO: usize = 0;
/// The trailing slot of the stored elastic energy density.
pub const ENERGY: usize = 1;
/// The trailing slot of the dissipated energy density.
pub const DISSIPATED: usize = 2;

/// The values per direction, with or without tangential plasticity.
pub fn per_direction(sliding: bool) -> usize {
    if sliding { PER_SLIDING_DIRECTION } else { PER_DIRECTION }
}

/// NSTATV for `n_directions` computed directions.
pub fn nstatv(n_directions: usize, sliding: bool) -> usize {
    per_direction(sliding) * n_directions + TRAILING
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
pub fn decode(slots: &[f64], first: usize, direction: usize) -> Result<PairState, String> {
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
                direction + 1
            ));
        }
    }
    Ok(s)
}

/// The six slots of a state.
pub fn encode(s: &PairState) -> [f64; PER_DIRECTION] {
    [s.tan_d_eta, s.one_minus_d_eta, s.kappa_tau, s.one_minus_d_tau, s.lambda_t, s.lambda_c]
}

/// The slip of one direction from its three slots after the normal law's six.
///
/// # Errors
/// A message naming the slot for a value no state has (not finite; a negative slip length).
fn decode_slip(slots: &[f64], pair: PairState, first: usize) -> Result<SlidingState, String> {
    let names = ["u_τᵖ,1", "u_τᵖ,2", "the slip length γ"];
    for (i, v) in slots.iter().enumerate() {
        if !(v.is_finite() && (i < 2 || *v >= 0.0)) {
            let range = if i < 2 { "finite (m)" } else { "≥ 0 (m)" };
            return Err(format!(
                "STATEV({}) = {v}: expected {} of direction {} {range}",
                first + PER_DIRECTION + i + 1,
                names[i],
                first / PER_SLIDING_DIRECTION + 1
            ));
        }
    }
    Ok(SlidingState { pair, slip: [slots[0], slots[1]], slip_length: slots[2] })
}

/// Decodes the states of `n` directions of `kind` from a STATEV (the trailing slots are not
/// read here).
///
/// # Errors
/// As [`decode`], for the first bad slot.
pub fn decode_all(statev: &[f64], kind: StateKind, n: usize) -> Result<States, String> {
    let per = kind.values();
    let mut pairs = Vec::with_capacity(n);
    for (j, slots) in statev.chunks_exact(per).take(n).enumerate() {
        pairs.push(decode(&slots[..PER_DIRECTION], j * per, j)?);
    }
    match kind {
        StateKind::Pair => Ok(States::Pair(pairs)),
        StateKind::Sliding => {
            let mut out = Vec::with_capacity(n);
            for (j, (slots, pair)) in statev.chunks_exact(per).zip(pairs).enumerate() {
                out.push(decode_slip(&slots[PER_DIRECTION..], pair, j * per)?);
            }
            Ok(States::Sliding(out))
        }
    }
}

/// Writes the states of every direction into the first slots of `statev` (6 or 9 each).
pub fn encode_all(states: StatesRef<'_>, statev: &mut [f64]) {
    states.write_values(statev);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn zeros_are_the_virgin_state_and_states_round_trip_bit_for_bit() {
        assert_eq!(decode(&[0.0; 6], 0, 0).unwrap(), PairState::VIRGIN);
        assert_eq!(decode(&encode(&PairState::VIRGIN), 0, 0).unwrap(), PairState::VIRGIN);
        let s = PairState {
            tan_d_eta: 0.3,
            one_minus_d_eta: 0.8145,
            kappa_tau: 1e-3,
            one_minus_d_tau: (-1e-3f64).exp(),
            lambda_t: 2e-9,
            lambda_c: 1e-7,
        };
        assert_eq!(decode(&encode(&s), 0, 0).unwrap(), s);
        // Damage beyond the range of f64 (1 − D = 0 with κ > 0) is not read as undamaged.
        let gone = PairState { kappa_tau: 800.0, one_minus_d_tau: 0.0, ..PairState::VIRGIN };
        assert_eq!(decode(&encode(&gone), 0, 0).unwrap().one_minus_d_tau, 0.0);
    }

    #[test]
    fn a_slot_no_state_has_is_named() {
        let m = decode(&[0.0, 0.0, 0.0, 1.5, 0.0, 0.0], 12, 2).unwrap_err();
        assert_eq!(m, "STATEV(16) = 1.5: expected 1 − D_τ of direction 3 in [0, 1] (0: undamaged)");
        let m = decode(&[0.0, 0.0, 0.0, 0.0, -1.0, 0.0], 0, 0).unwrap_err();
        assert_eq!(m, "STATEV(5) = -1: expected λ_t of direction 1 ≥ 0");
        assert!(decode(&[f64::NAN, 0.0, 0.0, 0.0, 0.0, 0.0], 0, 0).is_err());
        assert_eq!(nstatv(151, false), 909);
        assert_eq!(nstatv(151, true), 1362);
    }

    #[test]
    fn sliding_states_round_trip_and_their_slots_are_named() {
        let s = SlidingState {
            pair: PairState { lambda_c: 1e-7, ..PairState::VIRGIN },
            slip: [-2e-8, 3e-9],
            slip_length: 4e-8,
        };
        let mut statev = vec![0.0; nstatv(2, true)];
        encode_all(StatesRef::Sliding(&[SlidingState::VIRGIN, s]), &mut statev);
        assert_eq!(statev[9 + 5], 1e-7);
        assert_eq!(&statev[9 + 6..9 + 9], &[-2e-8, 3e-9, 4e-8]);
        let back = decode_all(&statev, StateKind::Sliding, 2).unwrap();
        assert_eq!(back, States::Sliding(vec![SlidingState::VIRGIN, s]));
        assert_eq!(
            decode_all(&vec![0.0; nstatv(2, true)], StateKind::Sliding, 2).unwrap(),
            States::Sliding(vec![SlidingState::VIRGIN; 2]),
            "zeros are the virgin state"
        );
        statev[9 + 8] = -1.0;
        let m = decode_all(&statev, StateKind::Sliding, 2).unwrap_err();
        assert_eq!(m, "STATEV(18) = -1: expected the slip length γ of direction 2 ≥ 0 (m)");
        statev[9 + 8] = 4e-8;
        statev[9 + 4] = -1.0;
        let m = decode_all(&statev, StateKind::Sliding, 2).unwrap_err();
        assert_eq!(m, "STATEV(14) = -1: expected λ_t of direction 2 ≥ 0");
    }
}
