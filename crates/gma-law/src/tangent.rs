//! The consistent tangent of one converged grain-pair update: how the normal force and the
//! damaged tangential stiffness of the *discrete* update change with the pair displacements
//! (docs/model.md §2–3), for Newton iterations on the homogenised stress.
//!
//! The update solves the active KKT conditions `r(x; u_η) = 0` for the active variables
//! `x ⊂ (λ_c, λ_t, y = tan(πD_η/2))`; the implicit function theorem gives
//! `dx/du_η = −(∂r/∂x)⁻¹ ∂r/∂u_η`, and from it `dN/du_η`. The active set is read off the
//! converged states: a variable is active when it grew over the step. `D_τ` has a closed
//! form and is differentiated directly.
//!
//! The frozen coefficients, `f′`, the plastic potential and its slopes and the plastic
//! Jacobian come from the law's own definitions ([`crate::coefficients`],
//! [`crate::residuals`]), so the tangent and the update cannot disagree on them. The rows are
//! the unweighted thresholds of the KKT table (the damage row without the `cos²(πD/2)` the
//! damage solve uses: at a root both give the same derivatives). The active system is at most
//! 3×3 and lives on the stack.

use gma_kinematics::solve_small;
use std::f64::consts::FRAC_2_PI;

use crate::residuals::NormalPoint;
use crate::{Effects, GmaLaw, PairLaw, PairState};

/// Derivatives of one direction's converged response with respect to its pair displacements.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PairTangent {
    /// `∂N/∂u_η` of the normal force of the update.
    pub dn_du_eta: f64,
    /// `∂N/∂(u_τ²)`: zero, since `D_τ` does not feed back into the normal problem; kept so
    /// callers need not know it.
    pub dn_du_tau_sq: f64,
    /// `∂((1 − D_τ)k_τ)/∂u_η` (through `B_τ(u_el)` while tangential damage grows).
    pub dkt_du_eta: f64,
    /// `∂((1 − D_τ)k_τ)/∂(u_τ²)`.
    pub dkt_du_tau_sq: f64,
    /// `(1 − D_τ)k_τ` of the converged state itself, the tangential stiffness of the response
    /// (the same bits as [`crate::PairResponse::tangential_stiffness`]), which the
    /// homogenised tangent multiplies with the geometric term: here so that it need not
    /// evaluate the response for it.
    pub tangential_stiffness: f64,
}

/// A law that can differentiate its converged update.
pub trait ConsistentTangent: PairLaw {
    /// The tangent of the update from `old` that produced `new` at `(u_η, u_τ²)`.
    fn tangent(
        &self,
        old: &Self::State,
        new: &Self::State,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> PairTangent;

    /// The tangent of the update given the tangential components `u_tau` too
    /// ([`PairLaw::update_tangential`]): the derivatives of the normal force and of the
    /// tangential force's components. The default is that of the spring without slip, from
    /// [`Self::tangent`]: `T = (1 − D_τ)k_τ u_tau` with `u_τ² = |u_tau|²`.
    fn tangent_tangential(
        &self,
        old: &Self::State,
        new: &Self::State,
        u_eta: f64,
        u_tau_sq: f64,
        u_tau: [f64; 2],
    ) -> TangentialTangent {
        let d = self.tangent(old, new, u_eta, u_tau_sq);
        let k = d.tangential_stiffness;
        let dq = [2.0 * u_tau[0], 2.0 * u_tau[1]];
        let mut j = [[0.0; 3]; 3];
        j[0] = [d.dn_du_eta, d.dn_du_tau_sq * dq[0], d.dn_du_tau_sq * dq[1]];
        for a in 0..2 {
            j[a + 1][0] = u_tau[a] * d.dkt_du_eta;
            for b in 0..2 {
                j[a + 1][b + 1] = u_tau[a] * d.dkt_du_tau_sq * dq[b] + if a == b { k } else { 0.0 };
            }
        }
        TangentialTangent { j }
    }
}

/// The derivatives of one direction's normal force and tangential force components with
/// respect to its pair displacements: `j[row][column]`, rows `(N, T₁, T₂)`, columns
/// `(u_η, u_τ,1, u_τ,2)` (components in the direction's tangent basis; docs/model.md §11).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TangentialTangent {
    /// The Jacobian `∂(N, T₁, T₂)/∂(u_η, u_τ,1, u_τ,2)`.
    pub j: [[f64; 3]; 3],
}

/// The active variables of an update, as indices into `(λ_c, λ_t, y)`, in that order.
#[derive(Debug, Clone, Copy)]
struct ActiveSet {
    index: [usize; 3],
    len: usize,
}

impl ActiveSet {
    fn new(active: [bool; 3]) -> Self {
        let mut set = Self { index: [0; 3], len: 0 };
        for (i, on) in active.into_iter().enumerate() {
            if on {
                set.index[set.len] = i;
                set.len += 1;
            }
        }
        set
    }

    fn as_slice(&self) -> &[usize] {
        &self.index[..self.len]
    }
}

impl<E: Effects> ConsistentTangent for GmaLaw<E> {
    fn tangent(&self, old: &PairState, new: &PairState, u_eta: f64, u_tau_sq: f64) -> PairTangent {
        let p = self.params();
        let n = self.normal_at(u_eta, new.lambda_t, new.lambda_c);
        let (u, c) = (n.u_el, &n.coef);
        let a = new.one_minus_d_eta;
        let y = new.tan_d_eta;
        // f(u_el) with u² rounded once, as the committed tangent has always had it
        // (`Frozen::force` rounds k_ηη u·u instead; they differ in the last bit).
        let f = u * (c.k_eta + c.k_eta_eta * (u * u));
        let fp = c.force_slope::<false>(u);
        // d(1 − D)/dy.
        let a_y = -FRAC_2_PI / (1.0 + y * y);

        let active = ActiveSet::new([
            E::PLASTICITY && new.lambda_c > old.lambda_c,
            E::PLASTICITY && new.lambda_t > old.lambda_t,
            E::NORMAL_DAMAGE && new.tan_d_eta > old.tan_d_eta,
        ]);

        // Nothing moved (an elastic step): no system, and `dx = 0` as the solve of an empty
        // one gives.
        let dx =
            if active.len == 0 { [0.0; 3] } else { self.active_rates(new, &n, f, fp, a_y, active) };
        let [dlc, dlt, dy] = dx;
        let du_el = 1.0 + dlc - dlt;
        let dn_du_eta = a_y * dy * f + a * fp * du_el;

        let kt = new.one_minus_d_tau * p.k_tau;
        let (dkt_du_eta, dkt_du_tau_sq) =
            if E::TANGENTIAL_DAMAGE && new.kappa_tau > old.kappa_tau && u_tau_sq > 0.0 {
                // κ = √(u_τ²) / B_τ(u_el), (1 − D_τ) k_τ = k_τ e^{−κ}.
                let s = u_tau_sq.sqrt();
                let dkappa_du = -s * c.db_tau / (c.b_tau * c.b_tau) * du_el;
                let dkappa_ds = 0.5 / (s * c.b_tau);
                (-kt * dkappa_du, -kt * dkappa_ds)
            } else {
                (0.0, 0.0)
            };
        PairTangent {
            dn_du_eta,
            dn_du_tau_sq: 0.0,
            dkt_du_eta,
            dkt_du_tau_sq,
            tangential_stiffness: kt,
        }
    }
}

/// [`solve_small`] of the leading `n × n` block, `n ≤ 3`, with the one- and two-variable
/// systems (the common active sets: one plastic variable, or one with damage) written out:
/// the same operations in the same order, pivot choice and singularity tests included, so the
/// same bits (a test below compares them), without the general elimination's loops and row
/// swaps.
#[inline(always)]
fn solve_active(n: usize, a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let singular = |pivot: f64| pivot == 0.0 || !pivot.is_finite();
    match n {
        1 => {
            if singular(a[0][0]) {
                return None;
            }
            let x = b[0] / a[0][0];
            x.is_finite().then_some([x, 0.0, 0.0])
        }
        2 => {
            // `solve_small`'s pivot: the last row of the largest magnitude in the column.
            let swap = a[1][0].abs().total_cmp(&a[0][0].abs()) != std::cmp::Ordering::Less;
            let (r0, r1, b0, b1) =
                if swap { (a[1], a[0], b[1], b[0]) } else { (a[0], a[1], b[0], b[1]) };
            if singular(r0[0]) {
                return None;
            }
            let f = r1[0] / r0[0];
            let a11 = r1[1] - f * r0[1];
            let b1 = b1 - f * b0;
            if singular(a11) {
                return None;
            }
            let x1 = b1 / a11;
            let x0 = (b0 - r0[1] * x1) / r0[0];
            (x0.is_finite() && x1.is_finite()).then_some([x0, x1, 0.0])
        }
        _ => solve_small(n, a, b),
    }
}

impl<E: Effects> GmaLaw<E> {
    /// The rates `d(λ_c, λ_t, y)/du_η` of the active variables of a converged update at its
    /// normal point `n` (`f = f(u_el)`, `fp = f′(u_el)`, `a_y = d(1 − D)/dy`), zero for the
    /// others: the implicit function theorem on the active rows of the KKT table.
    #[inline(always)]
    fn active_rates(
        &self,
        new: &PairState,
        n: &NormalPoint,
        f: f64,
        fp: f64,
        a_y: f64,
        active: ActiveSet,
    ) -> [f64; 3] {
        let (u, c) = (n.u_el, &n.coef);
        let a = new.one_minus_d_eta;
        let y = new.tan_d_eta;
        let u2 = u * u;
        // ψ′(u_el) with u² rounded once, as f.
        let dpsi = f + u2 * (0.5 * c.dk_eta + 0.25 * c.dk_eta_eta * u2);
        // Residual partials in the order (u_η; λ_c, λ_t, y), the rows of docs/model.md §3.
        let slopes = self.potential_slopes::<false>(new.lambda_t, new.lambda_c);
        let potential = self.plastic_potential::<false>(new.lambda_t, new.lambda_c);
        let j = self.plastic_jacobian(a, fp);
        // ∂φ_D/∂u_el at fixed D: ψ′ − ½ y² d(k_η B_η²)/du_el.
        let g = dpsi - y * y * c.damage_resistance_slope::<false>();
        // Rows: residual r_c, r_t, r_D; columns: ∂/∂u_η, ∂/∂λ_c, ∂/∂λ_t, ∂/∂y.
        let rows = [
            [-fp, j.cc, j.ct, -a_y * slopes.c],
            [fp, j.ct, j.tt, -a_y * slopes.t],
            [
                g,
                g + 2.0 * a * slopes.c,
                -g + 2.0 * a * slopes.t,
                2.0 * a_y * potential - 2.0 * c.damage_resistance::<false>() * y,
            ],
        ];
        let mut jac = [[0.0; 3]; 3];
        let mut rhs = [0.0; 3];
        for (i, &ri) in active.as_slice().iter().enumerate() {
            rhs[i] = -rows[ri][0];
            for (j, &cj) in active.as_slice().iter().enumerate() {
                jac[i][j] = rows[ri][cj + 1];
            }
        }
        // The strictly monotone KKT residuals make the active Jacobian regular; should round-off
        // make it singular, no variable is taken to move rather than a NaN.
        let x = solve_active(active.len, jac, rhs).unwrap_or([0.0; 3]);
        let mut dx = [0.0; 3];
        for (i, &v) in active.as_slice().iter().enumerate() {
            dx[v] = x[i];
        }
        dx
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EffectSet, Elastic, Full, Specimen};

    /// The written-out solves give `solve_small`'s bits, pivot ties, singular and non-finite
    /// systems included.
    #[test]
    fn solve_active_gives_the_bits_of_solve_small() {
        let mut seed = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 4.0 - 2.0
        };
        let special = [0.0, -0.0, 1.0, -1.0, f64::INFINITY, f64::NAN, 1e-300, 1e300];
        for case in 0..20_000 {
            let mut a = [[0.0; 3]; 3];
            let mut b = [0.0; 3];
            for (row, bi) in a.iter_mut().zip(&mut b) {
                for v in row.iter_mut() {
                    *v = next();
                }
                *bi = next();
            }
            // Ties of the pivot's magnitude, zeros and non-finite entries now and then.
            if case % 5 == 0 {
                a[1][0] = -a[0][0];
            }
            if case % 7 == 0 {
                let k = (case / 7) % special.len();
                a[case % 2][(case / 2) % 2] = special[k];
            }
            for n in 1..=2 {
                let want = solve_small(n, a, b).map(|x| x.map(f64::to_bits));
                let got = solve_active(n, a, b).map(|x| x.map(f64::to_bits));
                assert_eq!(got, want, "n = {n}, a = {a:?}, b = {b:?}");
            }
        }
    }

    /// Central differences of the update's normal force and tangential stiffness.
    fn finite_difference<E: Effects>(
        law: &GmaLaw<E>,
        old: &PairState,
        u_eta: f64,
        u_tau_sq: f64,
    ) -> PairTangent {
        let h_u = 1e-4 * u_eta.abs().max(1e-5);
        // At u_τ² = 0 the tangential response is not differentiable in u_τ² (κ ∝ √(u_τ²));
        // the check then uses a forward difference of the normal force only.
        let h_s = 1e-4 * u_tau_sq.abs().max(1e-14);
        let s_minus = if u_tau_sq > 0.0 { u_tau_sq - h_s } else { u_tau_sq };
        let s_div = if u_tau_sq > 0.0 { 2.0 * h_s } else { h_s };
        let at = |u: f64, s: f64| law.update(old, u, s).unwrap().1;
        let (up, um) = (at(u_eta + h_u, u_tau_sq), at(u_eta - h_u, u_tau_sq));
        let (sp, sm) = (at(u_eta, u_tau_sq + h_s), at(u_eta, s_minus));
        PairTangent {
            dn_du_eta: (up.normal_force - um.normal_force) / (2.0 * h_u),
            dn_du_tau_sq: (sp.normal_force - sm.normal_force) / s_div,
            dkt_du_eta: (up.tangential_stiffness - um.tangential_stiffness) / (2.0 * h_u),
            dkt_du_tau_sq: if u_tau_sq > 0.0 {
                (sp.tangential_stiffness - sm.tangential_stiffness) / s_div
            } else {
                0.0
            },
            tangential_stiffness: at(u_eta, u_tau_sq).tangential_stiffness,
        }
    }

    /// Drives a direction along `path`, then compares the tangent of the last step with
    /// finite differences, each derivative relative to its own natural scale.
    fn check<E: Effects>(path: &[(f64, f64)], what: &str) {
        let p = Specimen::Toyoura.params();
        let law = GmaLaw::<E>::new(p).unwrap();
        let mut st = PairState::VIRGIN;
        for &(u, s) in &path[..path.len() - 1] {
            st = law.update(&st, u, s).unwrap().0;
        }
        let (u, s) = path[path.len() - 1];
        let (new, _) = law.update(&st, u, s).unwrap();
        let t = law.tangent(&st, &new, u, s);
        let fd = finite_difference(&law, &st, u, s);
        // Scales: a normal stiffness k_c, a tangential one k_τ per metre and per m².
        let checks = [
            ("dN/du_eta", t.dn_du_eta, fd.dn_du_eta, p.k_c),
            ("dN/du_tau^2", t.dn_du_tau_sq, fd.dn_du_tau_sq, p.k_c / p.l),
            ("dkt/du_eta", t.dkt_du_eta, fd.dkt_du_eta, p.k_tau / p.l),
            ("dkt/du_tau^2", t.dkt_du_tau_sq, fd.dkt_du_tau_sq, p.k_tau / (p.l * p.l)),
        ];
        let response = law.update(&st, u, s).unwrap().1;
        assert_eq!(t.tangential_stiffness, response.tangential_stiffness, "{what}");
        assert_eq!(t.tangential_stiffness, fd.tangential_stiffness, "{what}");
        for (name, analytic, numeric, scale) in checks {
            let err = (analytic - numeric).abs() / scale.max(numeric.abs());
            assert!(
                err < 1e-5,
                "{what}: {name} analytic {analytic:e} vs FD {numeric:e} (err {err:e})"
            );
        }
    }

    #[test]
    fn tangent_matches_finite_differences_in_every_regime() {
        // Virgin compression: λ_c and D_η grow together, D_τ grows through u_τ.
        check::<Full>(&[(-2e-4, 1e-9), (-4e-4, 4e-9)], "full, virgin loading");
        // Unloading from a yielded state: nothing active but the frozen switch.
        check::<Full>(&[(-4e-4, 1e-9), (-3e-4, 1e-10)], "full, unloading");
        // Unloading further: λ_t grows while the contact is in compression.
        check::<Full>(&[(-4e-4, 0.0), (-1e-5, 0.0)], "full, tension plasticity");
        // Tension: damage with the switch at its steep part.
        check::<Full>(&[(3e-5, 1e-10)], "full, tension");
        check::<Elastic>(&[(-3e-4, 1e-9)], "elastic");
        check::<EffectSet<false, false, true, true, false>>(&[(-3e-4, 2e-9)], "damage only");
        check::<EffectSet<true, true, false, false, true>>(&[(-3e-4, 0.0)], "plastic only");
        check::<EffectSet<false, true, true, false, true>>(&[(-2e-4, 0.0)], "no Duffing");
    }

    #[test]
    fn elastic_tangent_is_the_closed_form() {
        // Linear spring, no switch: N = k_c u, dN/du = k_c exactly.
        let p = Specimen::Toyoura.params();
        let law = GmaLaw::<EffectSet<false, false, false, false, false>>::new(p).unwrap();
        let (new, _) = law.update(&PairState::VIRGIN, -1e-4, 1e-9).unwrap();
        let t = law.tangent(&PairState::VIRGIN, &new, -1e-4, 1e-9);
        assert_eq!(t.dn_du_eta, p.k_c);
        assert_eq!(t.dkt_du_tau_sq, 0.0);
    }
}
