//! Bit-identity regression: seeded strain histories through every effect set and specimen,
//! digested bit by bit and compared with the digests committed in `tests/bits.digests`.
//!
//! Every step's new state, response, consistent tangent and KKT report is hashed (FNV-1a over
//! `f64::to_bits`), so any change to the arithmetic of the law — an operand order, a fused
//! expression, a different branch — changes a digest. A refactoring must keep them all; a
//! change meant to alter the numbers must say so and regenerate the file on purpose with
//! `GMA_LAW_BLESS_BITS=1 cargo test --release -p gma-law --test bits`.
//!
//! The digests are of the platform's `libm` (`atan`, `atan2`, `exp`); they were generated on
//! x86_64 Linux (glibc), the platform of CI.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::PathBuf;

use gma_law::{
    ConsistentTangent, DEFAULT_MAX_ITERATIONS, EffectSet, Effects, GmaLaw, KernelPath, KktReport,
    KktTriple, PairLaw, PairState, Params,
};

#[macro_use]
mod common;
use common::{cases, histories};

/// 64-bit FNV-1a.
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }

    fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0100_0000_01b3);
        }
    }

    fn f64(&mut self, x: f64) {
        self.bytes(&x.to_bits().to_le_bytes());
    }

    fn state(&mut self, s: &PairState) {
        for x in
            [s.tan_d_eta, s.one_minus_d_eta, s.kappa_tau, s.one_minus_d_tau, s.lambda_t, s.lambda_c]
        {
            self.f64(x);
        }
    }

    fn triple(&mut self, t: Option<KktTriple>) {
        match t {
            Some(t) => {
                self.bytes(b"some");
                self.f64(t.phi);
                self.f64(t.delta);
            }
            None => self.bytes(b"none"),
        }
    }

    fn kkt(&mut self, k: &KktReport) {
        for t in [k.lambda_c, k.lambda_t, k.d_eta, k.d_tau] {
            self.triple(t);
        }
    }
}

/// What the histories made a case do, counted per step.
#[derive(Debug, Default, Clone, Copy)]
struct Reached {
    errors: usize,
    elastic: usize,
    damage_and_compression: usize,
    damage_and_tension: usize,
    damage_alone: usize,
    tension_plasticity: usize,
    both_plastic: usize,
    tangential_damage: usize,
}

/// The digests of one case: updates (state and response), tangents, KKT reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Digests {
    update: u64,
    tangent: u64,
    kkt: u64,
}

fn run_case<E: Effects>(p: Params, max_iterations: usize) -> (Digests, Reached) {
    // The digests are the portable copy's, whatever the processor and the environment
    // (`tests/paths.rs` compares the AVX2 + FMA copy with it).
    let law = GmaLaw::<E>::new(p)
        .unwrap()
        .with_max_iterations(max_iterations)
        .with_kernel_path(KernelPath::Portable);
    let (mut du, mut dt, mut dk) = (Fnv::new(), Fnv::new(), Fnv::new());
    let mut reached = Reached::default();
    for history in histories(p.l) {
        let mut st = PairState::VIRGIN;
        for (u_eta, u_tau_sq) in history {
            match law.update(&st, u_eta, u_tau_sq) {
                Ok((new, r)) => {
                    du.state(&new);
                    for x in [r.normal_force, r.tangential_stiffness, r.energy, r.u_el] {
                        du.f64(x);
                    }
                    let t = law.tangent(&st, &new, u_eta, u_tau_sq);
                    for x in [t.dn_du_eta, t.dn_du_tau_sq, t.dkt_du_eta, t.dkt_du_tau_sq] {
                        dt.f64(x);
                    }
                    dk.kkt(&law.kkt(&st, &new, u_eta, u_tau_sq));
                    let grew = |a: f64, b: f64| b > a;
                    let damage = grew(st.tan_d_eta, new.tan_d_eta);
                    let c = grew(st.lambda_c, new.lambda_c);
                    let t = grew(st.lambda_t, new.lambda_t);
                    let tau = grew(st.kappa_tau, new.kappa_tau);
                    reached.elastic += usize::from(!damage && !c && !t && !tau);
                    reached.damage_and_compression += usize::from(damage && c);
                    reached.damage_and_tension += usize::from(damage && t);
                    reached.damage_alone += usize::from(damage && !c && !t);
                    reached.tension_plasticity += usize::from(t);
                    reached.both_plastic += usize::from(c && t);
                    reached.tangential_damage += usize::from(tau);
                    st = new;
                }
                Err(e) => {
                    // A failed step is part of the result too; the history goes on from the
                    // converged state, as the solver's step halving would.
                    du.bytes(e.to_string().as_bytes());
                    reached.errors += 1;
                }
            }
        }
    }
    (Digests { update: du.0, tangent: dt.0, kkt: dk.0 }, reached)
}

/// The case's key: the five effect flags as 0/1 in the order of `EffectSet`, and the
/// parameter set.
fn key<E: Effects>(params: &str) -> String {
    let f = E::flags();
    let bit = |b: bool| if b { '1' } else { '0' };
    let flags: String = [f.duffing, f.tension_compression, f.normal_damage]
        .into_iter()
        .chain([f.tangential_damage, f.plasticity])
        .map(bit)
        .collect();
    format!("{flags} {params}")
}

fn run_all_params<E: Effects>(out: &mut Vec<(String, Digests, Reached)>) {
    for (name, p, max_iterations) in cases() {
        let (d, r) = run_case::<E>(p, max_iterations);
        out.push((key::<E>(name), d, r));
    }
}

fn fixture() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests").join("bits.digests")
}

fn format_row(key: &str, d: &Digests) -> String {
    format!("{key} {:016x} {:016x} {:016x}", d.update, d.tangent, d.kkt)
}

#[test]
fn every_effect_set_and_specimen_gives_the_committed_bits() {
    let mut rows = Vec::new();
    every_effect_set!(run_all_params, rows; ; _ _ _ _ _);
    assert_eq!(rows.len(), 32 * cases().len());

    // The histories reach every regime of the full law (and the strong coupling its
    // two-variable plastic branch), so the digests cover every path of the update.
    let full = |params: &str| rows.iter().find(|(k, ..)| *k == format!("11111 {params}")).unwrap();
    for (name, _, max_iterations) in cases() {
        let r = full(name).2;
        assert!(r.errors == 0 || max_iterations < DEFAULT_MAX_ITERATIONS, "{name}: {r:?}");
        assert!(r.elastic > 0 && r.damage_and_compression > 0, "{name}: {r:?}");
        assert!(r.damage_and_tension > 0 && r.damage_alone > 0, "{name}: {r:?}");
        assert!(r.tension_plasticity > 0 && r.tangential_damage > 0, "{name}: {r:?}");
    }
    assert!(full("toyoura_strong_coupling").2.both_plastic > 0);

    let mut text = String::from(
        "# Digests of tests/bits.rs: effect flags (Duffing, switch, normal damage, tangential \
         damage, plasticity), parameter set,\n# then FNV-1a of the updates (state and response), \
         of the consistent tangents and of the KKT reports.\n",
    );
    for (k, d, _) in &rows {
        writeln!(text, "{}", format_row(k, d)).unwrap();
    }
    if std::env::var_os("GMA_LAW_BLESS_BITS").is_some() {
        std::fs::write(fixture(), &text).unwrap();
        return;
    }

    let committed = std::fs::read_to_string(fixture()).expect("tests/bits.digests is committed");
    let expected: BTreeMap<String, String> = committed
        .lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            let fields: Vec<&str> = l.split_whitespace().collect();
            assert_eq!(fields.len(), 5, "malformed line {l:?}");
            (format!("{} {}", fields[0], fields[1]), l.to_string())
        })
        .collect();
    assert_eq!(expected.len(), rows.len(), "the fixture has another set of cases");
    let mismatches: Vec<String> = rows
        .iter()
        .filter_map(|(k, d, _)| {
            let now = format_row(k, d);
            match expected.get(k) {
                Some(was) if *was == now => None,
                Some(was) => Some(format!("  was {was}\n  now {now}")),
                None => Some(format!("  new case {now}")),
            }
        })
        .collect();
    assert!(
        mismatches.is_empty(),
        "{} of {} cases changed bits:\n{}",
        mismatches.len(),
        rows.len(),
        mismatches.join("\n")
    );
}
