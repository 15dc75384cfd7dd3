//! Case 5, tension: extension paths (`G22 > 0`), where `k_t = 0.1 k_c` and `B_t = 0.1 B_c`
//! make damage run away quickly; and the unloading from compression in which `λ_t` grows
//! while the contact is still compressed (`docs/model.md` §3).
//!
//! Asserts: the invariants at every step and direction; at equal `|G22|` (with `u ≫ α`) the
//! vertical direction's `tan(πD/2)` is more than 5 times larger in extension than in
//! compression, and between 60 % and 105 % of the ratio `B_η(−u)/B_η(u)` that damage alone
//! would give (plasticity only lowers it); the extended specimen carries a tensile `S22`, and
//! an extension to `G = −0.1` damages more than twice as much as a compression to `0.1`; and
//! on the unloading to `S22 = 0`, `λ_t` grows in some direction at a step where that
//! direction's `u_el` is still negative.

use gma_hardcases::{PointAudit, Stats, linspace, log_case};
use gma_homogenizer::Homogenizer;
use gma_solver::{Program, Stage, Stop};

use crate::common::{full, max_of, quadrant, run_checked, toyoura};

#[test]
fn extension_damages_much_faster_than_compression() {
    let law = full(toyoura());
    let grid = quadrant(72);
    let mut stats = Stats::default();
    let mut ratio = Vec::new();
    let p = toyoura();
    for g22 in [1e-2, 2e-2, 5e-2] {
        let mut ext = PointAudit::new(Homogenizer::new(&law, &grid));
        let mut comp = PointAudit::new(Homogenizer::new(&law, &grid));
        let path = linspace(0.0, g22, 50);
        let he = ext.vertical_path(&path.iter().map(|g| -g).collect::<Vec<_>>()[1..]).unwrap();
        comp.vertical_path(&path[1..]).unwrap_or_else(|v| panic!("{v}"));
        let s22 = he.last().unwrap().stress.yy;
        // The last node of the quadrant grid is θ = 90°, the direction of the extension.
        let (e, c) = (ext.states().last().unwrap(), comp.states().last().unwrap());
        eprintln!(
            "|G22| = {g22:e}: vertical D_eta extension {:.6e} vs compression {:.6e}, \
             tan ratio {:.3}, lambda_t {:e}, S22 {s22:e}, max D_eta ext {:.4}",
            e.d_eta(),
            c.d_eta(),
            e.tan_d_eta / c.tan_d_eta,
            e.lambda_t,
            max_of(ext.states(), |s| s.d_eta())
        );
        assert!(s22 > 0.0, "an extended specimen carries tension: S22 = {s22:e}");
        // Damage alone at u ≫ α gives tan(πD/2) = (|u|/B_η(u)) √(1 + k_nn u²/(2L²)): the ratio
        // of the two is that of the B_η, from the regularised switch. Plasticity (λ_t ≈ 10 % of
        // u in extension, λ_c in compression) lowers it.
        let u = p.l * g22;
        let h = |u: f64| 0.5 + (u / p.alpha).atan() / std::f64::consts::PI;
        let b = |u: f64| p.b_c + (p.b_t - p.b_c) * h(u);
        let expected = b(-u) / b(u);
        eprintln!("   expected ratio from B_eta alone {expected:.3}");
        ratio.push((e.tan_d_eta / c.tan_d_eta, expected));
        stats.merge(ext.stats());
        stats.merge(comp.stats());
    }
    for &(r, expected) in &ratio {
        // Plasticity only lowers the ratio (λ_t takes part of the extension out of u_el), and
        // takes at most 40 % of it over these strains.
        assert!(
            r > 0.6 * expected && r < 1.05 * expected,
            "tan D ratio {r} vs {expected} from B_eta"
        );
        assert!(r > 5.0, "extension not much more damaging: {ratio:?}");
    }
    log_case("c05 tension (extension)", &stats, &format!("tan D ratios {ratio:.2?}"));
}

#[test]
fn extension_stage_runs_through_the_material_point() {
    // The material point drives an extension as an unloading stage below G = 0.
    let law = full(toyoura());
    let program = Program::new([Stage::unload(Stop::Strain(-0.1), 1e-3)]);
    let (h, states, stats) = run_checked(&law, &quadrant(72), &program);
    let max_d = max_of(&states, |s| s.d_eta());
    let compression = Program::new([Stage::load(Stop::Strain(0.1), 1e-3)]);
    let (hc, states_c, stats_c) = run_checked(&law, &quadrant(72), &compression);
    let max_c = max_of(&states_c, |s| s.d_eta());
    eprintln!(
        "extension to G = -0.1: S22 = {:e}, max D_eta = {max_d}; compression to 0.1: S22 = {:e}, max D_eta = {max_c}",
        h.stage_end(0).stress.yy,
        hc.stage_end(0).stress.yy
    );
    assert!(
        max_d > 2.0 * max_c,
        "extension damaged no faster than compression: {max_d} vs {max_c}"
    );
    let mut stats = stats;
    stats.merge(&stats_c);
    assert!(h.stage(0)[1..].iter().all(|p| p.stress.yy > 0.0));
    log_case("c05 tension (material point)", &stats, &format!("max D_eta {max_d:.4}"));
}

#[test]
fn lambda_t_grows_while_the_contact_is_still_compressed() {
    let law = full(toyoura());
    let grid = quadrant(72);
    let program =
        Program::new([Stage::load(Stop::Strain(0.1), 2e-3), Stage::unload(Stop::S22Zero, 5e-4)]);
    let (h, _, stats) = run_checked(&law, &grid, &program);
    // Replay the unloading and look at each direction's λ_t and u_el.
    let mut audit = PointAudit::new(Homogenizer::new(&law, &grid));
    let mut found = Vec::new();
    for (n, p) in h.points[1..].iter().enumerate() {
        let before = audit.states().to_vec();
        audit.step_to(&p.strain).unwrap();
        if p.stage != 1 {
            continue;
        }
        for (i, (old, new)) in before.iter().zip(audit.states()).enumerate() {
            let node = grid.nodes()[i];
            let (u_eta, uts) = node.direction.pair_displacements(&p.strain, law.params().l);
            let r = gma_law::PairLaw::response(&law, new, u_eta, uts);
            if new.lambda_t > old.lambda_t && r.u_el < 0.0 {
                found.push((n + 1, node.direction.theta.to_degrees(), r.u_el));
            }
        }
    }
    eprintln!(
        "lambda_t grew with u_el < 0 at {} direction-steps, first {:?}",
        found.len(),
        found.first()
    );
    assert!(!found.is_empty(), "λ_t never grew in compression during the unloading");
    log_case(
        "c05 tension (lambda_t in compression)",
        &stats,
        &format!("{} direction-steps", found.len()),
    );
}
