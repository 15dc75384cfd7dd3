//! The per-direction states of a material point, erased over the law that owns them: the
//! paper's 48-byte [`PairState`] of the laws without sliding, or the 72-byte [`SlidingState`]
//! of tangential plasticity (`docs/model.md` §11, beyond the paper).
//!
//! Everything above the homogenizer holds a `&dyn Material` and is compiled once; the state
//! buffers it passes are therefore one of two kinds, chosen at run time with the law
//! ([`StateKind`]). [`States`] owns them, [`StatesRef`] and [`StatesMut`] borrow them, and
//! the law's own type is recovered with [`DirectionState`] where the material calls the law
//! (one match per step, none per direction). A material given states of the other kind
//! panics, as it does for states of another grid: that is a bug of the caller, never of input.

use std::fmt::Debug;
use std::ops::Range;

use gma_law::{PairState, SlidingState};
use serde::{Deserialize, Serialize};

/// Which state a material's law carries per direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum StateKind {
    /// [`PairState`]: the laws without tangential plasticity.
    Pair,
    /// [`SlidingState`]: the laws with tangential plasticity.
    Sliding,
}

impl StateKind {
    /// The kind of a law with (`true`) or without tangential plasticity.
    pub fn of_sliding(sliding: bool) -> Self {
        if sliding { Self::Sliding } else { Self::Pair }
    }

    /// The number of `f64`s of one state ([`PairState`]: 6, [`SlidingState`]: 9).
    pub fn values(self) -> usize {
        match self {
            Self::Pair => 6,
            Self::Sliding => 9,
        }
    }
}

/// The per-direction states of one or several material points, of one kind. Serialised as
/// the plain list of states (untagged): a list of [`PairState`]s reads back as
/// [`States::Pair`], so files written before tangential plasticity existed still read.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum States {
    /// States of a law without tangential plasticity.
    Pair(Vec<PairState>),
    /// States of a law with tangential plasticity.
    Sliding(Vec<SlidingState>),
}

/// Borrowed per-direction states of one kind.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum StatesRef<'a> {
    /// States of a law without tangential plasticity.
    Pair(&'a [PairState]),
    /// States of a law with tangential plasticity.
    Sliding(&'a [SlidingState]),
}

/// Mutably borrowed per-direction states of one kind.
#[derive(Debug, PartialEq)]
pub enum StatesMut<'a> {
    /// States of a law without tangential plasticity.
    Pair(&'a mut [PairState]),
    /// States of a law with tangential plasticity.
    Sliding(&'a mut [SlidingState]),
}

/// A per-direction state type a material may carry: the bridge between the erased buffers
/// and the law's own `State`.
pub trait DirectionState: Copy + Default + Debug + PartialEq + Send + Sync + 'static {
    /// The kind of this state.
    const KIND: StateKind;
    /// The undamaged, unyielded state.
    const VIRGIN: Self;

    /// The state of the normal law and the damage.
    fn pair(&self) -> &PairState;
    /// The states, if `s` is of this kind.
    fn slice(s: StatesRef<'_>) -> Option<&[Self]>;
    /// The states, if `s` is of this kind.
    fn slice_mut(s: StatesMut<'_>) -> Option<&mut [Self]>;
    /// The erased view of `s`.
    fn wrap(s: &[Self]) -> StatesRef<'_>;
    /// The erased mutable view of `s`.
    fn wrap_mut(s: &mut [Self]) -> StatesMut<'_>;
    /// The erased owner of `v`.
    fn own(v: Vec<Self>) -> States;
    /// The state's values in its flat layout ([`StateKind::values`] of them): `tan_d_eta,
    /// one_minus_d_eta, kappa_tau, one_minus_d_tau, lambda_t, lambda_c`, then for sliding
    /// `slip_1, slip_2, slip_length` (m).
    ///
    /// # Panics
    /// If `out` is shorter than [`StateKind::values`].
    fn write_values(&self, out: &mut [f64]);
    /// The state of values in the layout of [`DirectionState::write_values`], unchecked.
    ///
    /// # Panics
    /// If `v` is shorter than [`StateKind::values`].
    fn from_values(v: &[f64]) -> Self;
}

fn pair_values(s: &PairState, out: &mut [f64]) {
    out[..6].copy_from_slice(&[
        s.tan_d_eta,
        s.one_minus_d_eta,
        s.kappa_tau,
        s.one_minus_d_tau,
        s.lambda_t,
        s.lambda_c,
    ]);
}

fn pair_of(v: &[f64]) -> PairState {
    PairState {
        tan_d_eta: v[0],
        one_minus_d_eta: v[1],
        kappa_tau: v[2],
        one_minus_d_tau: v[3],
        lambda_t: v[4],
        lambda_c: v[5],
    }
}

/// The methods of [`DirectionState`] that only name the enums' variant.
macro_rules! variant_views {
    ($variant:ident) => {
        fn slice(s: StatesRef<'_>) -> Option<&[Self]> {
            match s {
                StatesRef::$variant(s) => Some(s),
                _ => None,
            }
        }
        fn slice_mut(s: StatesMut<'_>) -> Option<&mut [Self]> {
            match s {
                StatesMut::$variant(s) => Some(s),
                _ => None,
            }
        }
        fn wrap(s: &[Self]) -> StatesRef<'_> {
            StatesRef::$variant(s)
        }
        fn wrap_mut(s: &mut [Self]) -> StatesMut<'_> {
            StatesMut::$variant(s)
        }
        fn own(v: Vec<Self>) -> States {
            States::$variant(v)
        }
    };
}

impl DirectionState for PairState {
    const KIND: StateKind = StateKind::Pair;
    const VIRGIN: Self = PairState::VIRGIN;

    variant_views!(Pair);

    fn pair(&self) -> &PairState {
        self
    }
    fn write_values(&self, out: &mut [f64]) {
        pair_values(self, out);
    }
    fn from_values(v: &[f64]) -> Self {
        pair_of(v)
    }
}

impl DirectionState for SlidingState {
    const KIND: StateKind = StateKind::Sliding;
    const VIRGIN: Self = SlidingState::VIRGIN;

    variant_views!(Sliding);

    fn pair(&self) -> &PairState {
        &self.pair
    }
    fn write_values(&self, out: &mut [f64]) {
        pair_values(&self.pair, out);
        out[6..9].copy_from_slice(&[self.slip[0], self.slip[1], self.slip_length]);
    }
    fn from_values(v: &[f64]) -> Self {
        SlidingState { pair: pair_of(v), slip: [v[6], v[7]], slip_length: v[8] }
    }
}

impl States {
    /// `n` virgin states of `kind`.
    pub fn virgin(kind: StateKind, n: usize) -> Self {
        match kind {
            StateKind::Pair => Self::Pair(vec![PairState::VIRGIN; n]),
            StateKind::Sliding => Self::Sliding(vec![SlidingState::VIRGIN; n]),
        }
    }

    /// The borrowed view.
    pub fn as_ref(&self) -> StatesRef<'_> {
        match self {
            Self::Pair(v) => StatesRef::Pair(v),
            Self::Sliding(v) => StatesRef::Sliding(v),
        }
    }

    /// The mutable view.
    pub fn as_mut(&mut self) -> StatesMut<'_> {
        match self {
            Self::Pair(v) => StatesMut::Pair(v),
            Self::Sliding(v) => StatesMut::Sliding(v),
        }
    }

    /// The kind.
    pub fn kind(&self) -> StateKind {
        self.as_ref().kind()
    }

    /// The number of states.
    pub fn len(&self) -> usize {
        self.as_ref().len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The normal law's state of direction `i` (of either kind).
    ///
    /// # Panics
    /// If `i` is out of range.
    pub fn pair(&self, i: usize) -> &PairState {
        match self {
            Self::Pair(v) => &v[i],
            Self::Sliding(v) => &v[i].pair,
        }
    }

    /// The states of the normal law (copies; the slip of sliding states left out).
    pub fn pair_states(&self) -> Vec<PairState> {
        self.as_ref().pairs().copied().collect()
    }

    /// Every state's values, state after state, in the layout of
    /// [`DirectionState::write_values`].
    pub fn to_values(&self) -> Vec<f64> {
        self.as_ref().to_values()
    }

    /// The states of `kind` of flat `values` ([`States::to_values`]), unchecked.
    ///
    /// # Panics
    /// If the number of values is not a multiple of [`StateKind::values`].
    pub fn from_values(kind: StateKind, values: &[f64]) -> Self {
        let k = kind.values();
        assert_eq!(values.len() % k, 0, "{k} values per state");
        match kind {
            StateKind::Pair => Self::Pair(values.chunks(k).map(PairState::from_values).collect()),
            StateKind::Sliding => {
                Self::Sliding(values.chunks(k).map(SlidingState::from_values).collect())
            }
        }
    }

    /// The states of `v` in a buffer of `kind`, if `v` holds only the normal law's part:
    /// the states of a law without sliding, and the virgin slip for a sliding kind.
    pub fn from_pairs(kind: StateKind, v: Vec<PairState>) -> Self {
        match kind {
            StateKind::Pair => Self::Pair(v),
            StateKind::Sliding => Self::Sliding(
                v.into_iter().map(|pair| SlidingState { pair, ..SlidingState::VIRGIN }).collect(),
            ),
        }
    }
}

impl From<Vec<PairState>> for States {
    fn from(v: Vec<PairState>) -> Self {
        Self::Pair(v)
    }
}

impl From<Vec<SlidingState>> for States {
    fn from(v: Vec<SlidingState>) -> Self {
        Self::Sliding(v)
    }
}

impl<'a> From<&'a [PairState]> for StatesRef<'a> {
    fn from(s: &'a [PairState]) -> Self {
        Self::Pair(s)
    }
}

impl<'a> From<&'a Vec<PairState>> for StatesRef<'a> {
    fn from(s: &'a Vec<PairState>) -> Self {
        Self::Pair(s)
    }
}

impl<'a> From<&'a [SlidingState]> for StatesRef<'a> {
    fn from(s: &'a [SlidingState]) -> Self {
        Self::Sliding(s)
    }
}

impl<'a> From<&'a Vec<SlidingState>> for StatesRef<'a> {
    fn from(s: &'a Vec<SlidingState>) -> Self {
        Self::Sliding(s)
    }
}

impl<'a> From<&'a mut [PairState]> for StatesMut<'a> {
    fn from(s: &'a mut [PairState]) -> Self {
        Self::Pair(s)
    }
}

impl<'a> From<&'a mut Vec<PairState>> for StatesMut<'a> {
    fn from(s: &'a mut Vec<PairState>) -> Self {
        Self::Pair(s)
    }
}

impl<'a> From<&'a mut [SlidingState]> for StatesMut<'a> {
    fn from(s: &'a mut [SlidingState]) -> Self {
        Self::Sliding(s)
    }
}

impl<'a> From<&'a mut Vec<SlidingState>> for StatesMut<'a> {
    fn from(s: &'a mut Vec<SlidingState>) -> Self {
        Self::Sliding(s)
    }
}

impl<'a> StatesRef<'a> {
    /// The kind.
    pub fn kind(&self) -> StateKind {
        match self {
            Self::Pair(_) => StateKind::Pair,
            Self::Sliding(_) => StateKind::Sliding,
        }
    }

    /// The number of states.
    pub fn len(&self) -> usize {
        match self {
            Self::Pair(s) => s.len(),
            Self::Sliding(s) => s.len(),
        }
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The normal law's state of direction `i`.
    ///
    /// # Panics
    /// If `i` is out of range.
    pub fn pair(&self, i: usize) -> &'a PairState {
        match *self {
            Self::Pair(s) => &s[i],
            Self::Sliding(s) => &s[i].pair,
        }
    }

    /// The normal law's states, in order.
    pub fn pairs(self) -> impl ExactSizeIterator<Item = &'a PairState> + 'a {
        (0..self.len()).map(move |i| self.pair(i))
    }

    /// The states of `range`.
    ///
    /// # Panics
    /// If `range` is out of bounds.
    pub fn range(self, range: Range<usize>) -> Self {
        match self {
            Self::Pair(s) => Self::Pair(&s[range]),
            Self::Sliding(s) => Self::Sliding(&s[range]),
        }
    }

    /// The law's own states, if they are of `S`'s kind.
    pub fn of<S: DirectionState>(self) -> Option<&'a [S]> {
        S::slice(self)
    }

    /// Writes every state's values, state after state, into the first
    /// `len × kind.values()` entries of `out` ([`DirectionState::write_values`]).
    ///
    /// # Panics
    /// If `out` is shorter.
    pub fn write_values(self, out: &mut [f64]) {
        fn all<S: DirectionState>(s: &[S], out: &mut [f64]) {
            let k = S::KIND.values();
            assert!(out.len() >= k * s.len(), "{k} values per state");
            for (s, o) in s.iter().zip(out.chunks_exact_mut(k)) {
                s.write_values(o);
            }
        }
        match self {
            Self::Pair(s) => all(s, out),
            Self::Sliding(s) => all(s, out),
        }
    }

    /// Every state's values, state after state ([`StatesRef::write_values`]).
    pub fn to_values(self) -> Vec<f64> {
        let mut out = vec![0.0; self.kind().values() * self.len()];
        self.write_values(&mut out);
        out
    }

    /// An owned copy.
    pub fn to_states(self) -> States {
        match self {
            Self::Pair(s) => States::Pair(s.to_vec()),
            Self::Sliding(s) => States::Sliding(s.to_vec()),
        }
    }
}

impl StatesMut<'_> {
    /// The same states, read-only.
    pub fn as_ref(&self) -> StatesRef<'_> {
        match self {
            Self::Pair(s) => StatesRef::Pair(s),
            Self::Sliding(s) => StatesRef::Sliding(s),
        }
    }

    /// The kind.
    pub fn kind(&self) -> StateKind {
        self.as_ref().kind()
    }

    /// The number of states.
    pub fn len(&self) -> usize {
        self.as_ref().len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// A shorter-lived mutable view of the same states.
    pub fn reborrow(&mut self) -> StatesMut<'_> {
        match self {
            Self::Pair(s) => StatesMut::Pair(s),
            Self::Sliding(s) => StatesMut::Sliding(s),
        }
    }

    /// The states of `range`.
    ///
    /// # Panics
    /// If `range` is out of bounds.
    pub fn range(&mut self, range: Range<usize>) -> StatesMut<'_> {
        match self {
            Self::Pair(s) => StatesMut::Pair(&mut s[range]),
            Self::Sliding(s) => StatesMut::Sliding(&mut s[range]),
        }
    }

    /// Copies `from` into these states.
    ///
    /// # Panics
    /// If the kinds or the lengths differ.
    pub fn copy_from(&mut self, from: StatesRef<'_>) {
        match (self, from) {
            (Self::Pair(to), StatesRef::Pair(from)) => to.copy_from_slice(from),
            (Self::Sliding(to), StatesRef::Sliding(from)) => to.copy_from_slice(from),
            (to, from) => {
                panic!("states of kind {:?} copied into {:?}", from.kind(), to.kind())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn views_recover_the_law_state_of_their_kind_only() {
        let mut s = States::virgin(StateKind::Sliding, 3);
        assert_eq!(s.kind(), StateKind::Sliding);
        assert!(PairState::slice(s.as_ref()).is_none());
        assert_eq!(SlidingState::slice(s.as_ref()).map(<[_]>::len), Some(3));
        if let StatesMut::Sliding(v) = s.as_mut() {
            v[1].slip_length = 2.0;
            v[1].pair.lambda_c = 0.5;
        }
        assert_eq!(s.pair(1).lambda_c, 0.5);
        assert_eq!(s.as_ref().range(1..3).pair(0).lambda_c, 0.5);
        assert_eq!(s.pair_states()[1].lambda_c, 0.5);
        let back = States::from_pairs(StateKind::Sliding, s.pair_states());
        assert_eq!(SlidingState::slice(back.as_ref()).unwrap()[1].slip_length, 0.0);
        assert_eq!(StateKind::Sliding.values(), 9);
        let flat = s.to_values();
        assert_eq!(flat.len(), 27);
        assert_eq!((flat[9 + 5], flat[9 + 8]), (0.5, 2.0), "λ_c and γ of direction 1");
        assert_eq!(States::from_values(StateKind::Sliding, &flat), s);
    }

    #[test]
    #[should_panic(expected = "copied into")]
    fn copying_across_kinds_is_a_bug() {
        let mut a = States::virgin(StateKind::Pair, 2);
        let b = States::virgin(StateKind::Sliding, 2);
        a.as_mut().copy_from(b.as_ref());
    }
}
