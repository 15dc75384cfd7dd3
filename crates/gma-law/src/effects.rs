//! Compile-time selection of the law's effects.
//!
//! Each effect of the grain-pair law (Duffing stiffening, the tension/compression switch,
//! normal damage, tangential damage, plasticity) is a `const bool` of a type implementing
//! [`Effects`]. The law is generic over that type, so an effect that is off is removed by the
//! compiler from the per-direction kernel: no branch on it per direction, no KKT solve for
//! it, no work with zero parameters.

use std::fmt::Debug;

/// A set of effects known at compile time.
pub trait Effects: Copy + Default + Debug + Send + Sync + 'static {
    /// Quartic normal stiffening `k_ηη = k_nn k_η / L²` (Eqn. 22).
    const DUFFING: bool;
    /// The regularised switch between tension and compression values (Eqns. 21, 35, 36). Off:
    /// compression values everywhere (`k_η = k_c`, `B_η = B_c`, `B_τ = α₁ B_τ0`).
    const TENSION_COMPRESSION: bool;
    /// Normal damage `D_η` (Eqn. 49).
    const NORMAL_DAMAGE: bool;
    /// Tangential damage `D_τ` (Eqn. 57).
    const TANGENTIAL_DAMAGE: bool;
    /// Tension and compression plasticity `λ_t`, `λ_c` (Eqns. 51–52).
    const PLASTICITY: bool;

    /// The same set as runtime flags.
    fn flags() -> EffectFlags {
        EffectFlags {
            duffing: Self::DUFFING,
            tension_compression: Self::TENSION_COMPRESSION,
            normal_damage: Self::NORMAL_DAMAGE,
            tangential_damage: Self::TANGENTIAL_DAMAGE,
            plasticity: Self::PLASTICITY,
            tangential_plasticity: false,
        }
    }
}

/// The effect set with each effect given as a const parameter, in the order of [`Effects`].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct EffectSet<
    const DUFFING: bool,
    const TENSION_COMPRESSION: bool,
    const NORMAL_DAMAGE: bool,
    const TANGENTIAL_DAMAGE: bool,
    const PLASTICITY: bool,
>;

impl<const A: bool, const B: bool, const C: bool, const D: bool, const E: bool> Effects
    for EffectSet<A, B, C, D, E>
{
    const DUFFING: bool = A;
    const TENSION_COMPRESSION: bool = B;
    const NORMAL_DAMAGE: bool = C;
    const TANGENTIAL_DAMAGE: bool = D;
    const PLASTICITY: bool = E;
}

/// Every effect on: the paper's model.
pub type Full = EffectSet<true, true, true, true, true>;

/// No dissipation: the nonlinear elastic law (Duffing and the switch kept).
pub type Elastic = EffectSet<true, true, false, false, false>;

/// The effects as runtime flags (what a scene file says): the paper's five, all on by default,
/// and tangential plasticity (`docs/model.md` §11, beyond the paper), off by default. The
/// first five choose the [`Effects`] of a [`crate::GmaLaw`]; the sixth chooses the law's type,
/// [`crate::Sliding`] over that `GmaLaw`, whose state is a [`crate::SlidingState`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EffectFlags {
    /// See [`Effects::DUFFING`].
    pub duffing: bool,
    /// See [`Effects::TENSION_COMPRESSION`].
    pub tension_compression: bool,
    /// See [`Effects::NORMAL_DAMAGE`].
    pub normal_damage: bool,
    /// See [`Effects::TANGENTIAL_DAMAGE`].
    pub tangential_damage: bool,
    /// See [`Effects::PLASTICITY`].
    pub plasticity: bool,
    /// Coulomb friction with dilatancy at the contact ([`crate::Sliding`]).
    pub tangential_plasticity: bool,
}

impl EffectFlags {
    /// The names of the effects, as in scene files' `[effects]` table, in the order of
    /// [`EffectFlags::get`] and of the bits of a bitmask (bit `i` is `NAMES[i]`).
    pub const NAMES: [&'static str; 6] = [
        "duffing",
        "tension_compression",
        "normal_damage",
        "tangential_damage",
        "plasticity",
        "tangential_plasticity",
    ];

    /// The flag of effect `i` (in the order of [`EffectFlags::NAMES`]).
    ///
    /// # Panics
    /// If `i ≥ 6`.
    pub fn get(&self, i: usize) -> bool {
        *self.slots()[i]
    }

    /// Sets the flag of effect `i` (in the order of [`EffectFlags::NAMES`]).
    ///
    /// # Panics
    /// If `i ≥ 6`.
    pub fn set(&mut self, i: usize, on: bool) {
        *self.slots_mut()[i] = on;
    }

    /// The flags as a bitmask, bit `i` for [`EffectFlags::NAMES`]`[i]`.
    pub fn bits(&self) -> u32 {
        (0..6).map(|i| u32::from(self.get(i)) << i).sum()
    }

    /// The flags of a bitmask (bits above the sixth are ignored; check them first).
    pub fn from_bits(bits: u32) -> Self {
        let mut f = Self::default();
        for i in 0..6 {
            f.set(i, bits >> i & 1 == 1);
        }
        f
    }

    fn slots(&self) -> [&bool; 6] {
        [
            &self.duffing,
            &self.tension_compression,
            &self.normal_damage,
            &self.tangential_damage,
            &self.plasticity,
            &self.tangential_plasticity,
        ]
    }

    fn slots_mut(&mut self) -> [&mut bool; 6] {
        [
            &mut self.duffing,
            &mut self.tension_compression,
            &mut self.normal_damage,
            &mut self.tangential_damage,
            &mut self.plasticity,
            &mut self.tangential_plasticity,
        ]
    }
}

impl Default for EffectFlags {
    fn default() -> Self {
        Full::flags()
    }
}
