//! The UMAT's computation on safe slices: the materials built once per distinct PROPS (a
//! thread-safe cache behind `OnceLock`), the caller's components mapped to gma's Voigt order,
//! one step of the 3D material from the committed STATEV, and the response in the caller's
//! order (stress, column-major DDSDDE, trial STATEV, energies). No pointer is read here.

use std::collections::{HashMap, HashSet};
use std::sync::{Arc, Mutex, OnceLock, PoisonError};

use gma_batch::{BatchGrid, BatchMaterial, SolidGrid, voigt_to_tensor};

use crate::props::{self, ShearOrder, UmatMaterial};
use crate::statev::{self, DISSIPATED, ENERGY, TRAILING, VOID_RATIO};

/// A material built from one PROPS array: its description and the sequential 3D material
/// (a finite-element code calls the UMAT from its own threads, one point per call).
#[derive(Debug)]
pub struct Umat {
    /// What PROPS describes.
    pub description: UmatMaterial,
    material: BatchMaterial<SolidGrid>,
}

impl Umat {
    /// Builds the material of `description`.
    ///
    /// # Errors
    /// The factory's message for parameters it refuses.
    pub fn new(description: UmatMaterial) -> Result<Self, String> {
        let material = BatchMaterial::solid(description.spec.clone())
            .map_err(|e| format!("the material of PROPS: {e}"))?;
        Ok(Self { description, material })
    }

    /// The built material (the same a `gma_batch::Batch` of this spec integrates with).
    pub fn material(&self) -> &BatchMaterial<SolidGrid> {
        &self.material
    }
}

type Entry = Arc<OnceLock<Result<Arc<Umat>, String>>>;

/// The materials of every distinct PROPS seen, keyed by the bits of PROPS. Each is built once
/// (the first caller builds it outside the map's lock; concurrent callers of the same PROPS
/// wait for that build), and shared read-only afterwards.
static MATERIALS: OnceLock<Mutex<HashMap<Vec<u64>, Entry>>> = OnceLock::new();

/// The material of `props`, built on first use and shared afterwards.
///
/// # Errors
/// The message of [`props::parse`] or of the factory (the same message on every call).
pub fn material(props: &[f64]) -> Result<Arc<Umat>, String> {
    let key: Vec<u64> = props.iter().map(|v| v.to_bits()).collect();
    let entry = {
        let map = MATERIALS.get_or_init(|| Mutex::new(HashMap::new()));
        let mut map = map.lock().unwrap_or_else(PoisonError::into_inner);
        Arc::clone(map.entry(key).or_default())
    };
    entry.get_or_init(|| props::parse(props).and_then(Umat::new).map(Arc::new)).clone()
}

/// The messages of configuration errors already written to stderr: a bad PROPS or NSTATV is
/// the same at every point and iteration, and is reported once.
static REPORTED: OnceLock<Mutex<HashSet<String>>> = OnceLock::new();

/// At most this many distinct configuration messages are remembered (and then no more
/// written), so a caller that passes ever new bad PROPS cannot grow the set without bound.
const MAX_REPORTED: usize = 256;

/// Whether `message` is new (and so to be written); remembers it.
pub(crate) fn first_report(message: &str) -> bool {
    let set = REPORTED.get_or_init(|| Mutex::new(HashSet::new()));
    let mut set = set.lock().unwrap_or_else(PoisonError::into_inner);
    set.len() < MAX_REPORTED && set.insert(message.to_owned())
}

/// Why a call produced no response.
#[derive(Debug, Clone, PartialEq)]
pub enum Failure {
    /// The call's configuration (PROPS, NTENS, NDI/NSHR, NSTATV, a NULL argument the UMAT
    /// needs): the same at every point, reported once.
    Config(String),
    /// This point's increment (a bad STATEV, a strain that is no deformation, a failed
    /// update): reported with the point's data every time.
    Point(String),
}

impl Failure {
    /// The message.
    pub fn message(&self) -> &str {
        match self {
            Self::Config(m) | Self::Point(m) => m,
        }
    }
}

/// One call's input, in the caller's order and units.
#[derive(Debug, Clone, Copy)]
pub struct Increment<'a> {
    /// NTENS: 6 (3D) or 4 (11 22 33 12: plane strain, or axisymmetric with the hoop strain
    /// as ε33).
    pub ntens: usize,
    /// NDI and NSHR where the caller gives them.
    pub ndi_nshr: (Option<i32>, Option<i32>),
    /// STRAN, the strain at the start of the increment (engineering shears).
    pub stran: &'a [f64],
    /// DSTRAN, the strain increment.
    pub dstran: &'a [f64],
    /// STATEV at the start of the increment (the committed states).
    pub statev: &'a [f64],
}

/// One call's output, in the caller's order.
#[derive(Debug, Clone, PartialEq)]
pub struct Response {
    /// STRESS (the first NTENS entries): the second Piola–Kirchhoff stress, Pa, tension
    /// positive.
    pub stress: [f64; 6],
    /// DDSDDE column-major, `ddsdde[i + j·NTENS] = ∂STRESS(i)/∂STRAN(j)` (the first NTENS²
    /// entries).
    pub ddsdde: [f64; 36],
    /// STATEV at the end of the increment (trial states and outputs).
    pub statev: Vec<f64>,
    /// SSE: the stored elastic energy density (J/m³).
    pub sse: f64,
    /// SPD: the energy density dissipated so far, this increment included (J/m³).
    pub spd: f64,
}

/// The caller's component `c` as gma's Voigt index, for NTENS = 4 or 6.
fn gma_index(ntens: usize, order: ShearOrder, c: usize) -> usize {
    if ntens == 4 { c } else { order.to_gma()[c] }
}

fn check_shape(umat: &Umat, inc: &Increment<'_>) -> Result<(), Failure> {
    let config = |m: String| Err(Failure::Config(m));
    let (ndi, nshr) = match inc.ntens {
        6 => (3, 3),
        4 => (3, 1),
        n => {
            return config(format!(
                "NTENS = {n}: expected 6 (3D: 11 22 33 and three shears) or 4 (plane strain or \
                 axisymmetric: 11 22 33 12); plane stress (NTENS = 3) is not offered"
            ));
        }
    };
    if let Some(d) = inc.ndi_nshr.0.filter(|d| *d != ndi) {
        return config(format!("NDI = {d}: expected {ndi} with NTENS = {}", inc.ntens));
    }
    if let Some(s) = inc.ndi_nshr.1.filter(|s| *s != nshr) {
        return config(format!("NSHR = {s}: expected {nshr} with NTENS = {}", inc.ntens));
    }
    let want = umat.description.nstatv();
    if inc.statev.len() != want {
        let m = umat.description.n_directions();
        return config(format!(
            "NSTATV = {}: expected {want} for the Lebedev rule of {} points ({m} computed \
             directions × {} + {TRAILING}; `gma umat props` prints it)",
            inc.statev.len(),
            umat.description.points,
            umat.description.per_direction()
        ));
    }
    Ok(())
}

/// The strain `STRAN + DSTRAN` as gma's Voigt strain, a message naming a non-finite entry.
fn end_strain(umat: &Umat, inc: &Increment<'_>) -> Result<[f64; 6], Failure> {
    let mut e = [0.0; 6];
    for c in 0..inc.ntens {
        let v = inc.stran[c] + inc.dstran[c];
        if !v.is_finite() {
            return Err(Failure::Point(format!(
                "STRAN({0}) + DSTRAN({0}) = {1} + {2}: expected finite strains",
                c + 1,
                inc.stran[c],
                inc.dstran[c]
            )));
        }
        e[gma_index(inc.ntens, umat.description.order, c)] = v;
    }
    Ok(e)
}

/// One increment of the material of `umat` from the committed states in `inc.statev`.
///
/// # Errors
/// [`Failure::Config`] for a shape that does not fit the material, [`Failure::Point`] for a
/// bad STATEV, a strain that is no deformation or an update that failed.
///
/// # Panics
/// If `stran` or `dstran` has fewer than NTENS entries (the FFI layer reads exactly NTENS).
pub fn integrate(umat: &Umat, inc: &Increment<'_>) -> Result<Response, Failure> {
    check_shape(umat, inc)?;
    let e = end_strain(umat, inc)?;
    let g = voigt_to_tensor::<SolidGrid>(&e);
    if let Some(why) = SolidGrid::deformation_error(&g) {
        return Err(Failure::Point(format!(
            "the strain STRAN + DSTRAN (gma's order ε11 ε22 ε33 γ12 γ13 γ23: {e:?}) is not the \
             Green–St-Venant strain of a deformation: {why}"
        )));
    }
    let m = umat.description.n_directions();
    let material = umat.material.material().as_ref();
    let per = umat.description.per_direction();
    let committed =
        statev::decode_all(inc.statev, material.state_kind(), m).map_err(Failure::Point)?;
    // The one trailing output that is read: the dissipation so far, which SPD continues.
    let before = inc.statev[per * m + DISSIPATED];
    if !(before.is_finite() && before >= 0.0) {
        return Err(Failure::Point(format!(
            "STATEV({}) = {before}: expected the energy density dissipated so far, finite and ≥ 0 \
             (0 to start with)",
            per * m + DISSIPATED + 1
        )));
    }
    let mut trial = committed.clone();
    let h = material.step(&g, committed.as_ref(), trial.as_mut()).map_err(|err| {
        Failure::Point(format!("the update failed at the strain (gma's order) {e:?}: {err}"))
    })?;
    let (committed, trial) = (committed.as_ref(), trial.as_ref());
    let tangent = SolidGrid::tangent_to_voigt(&material.tangent(&g, committed, trial));
    let (dissipated, _) = material.dissipation(&g, committed, trial);

    let (n, order) = (inc.ntens, umat.description.order);
    let s = h.stress.components();
    let mut out = Response {
        stress: [0.0; 6],
        ddsdde: [0.0; 36],
        statev: vec![0.0; inc.statev.len()],
        sse: h.energy,
        spd: before + dissipated,
    };
    for r in 0..n {
        out.stress[r] = s[gma_index(n, order, r)];
        for c in 0..n {
            out.ddsdde[r + c * n] = tangent[gma_index(n, order, r)][gma_index(n, order, c)];
        }
    }
    statev::encode_all(trial, &mut out.statev);
    let tail = &mut out.statev[per * m..];
    tail[VOID_RATIO] =
        (1.0 + umat.description.initial_void_ratio) * g.stretch_determinant().sqrt() - 1.0;
    tail[ENERGY] = out.sse;
    tail[DISSIPATED] = out.spd;
    if !(s.iter().all(|v| v.is_finite()) && out.ddsdde.iter().all(|v| v.is_finite())) {
        return Err(Failure::Point(format!(
            "the update at the strain (gma's order) {e:?} gave a non-finite stress or tangent"
        )));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn props() -> Vec<f64> {
        vec![1.0, 2.0, 26.0, 31.0, 0.0, 1.0]
    }

    #[test]
    fn one_props_is_one_material_shared_by_every_caller() {
        let a = material(&props()).unwrap();
        let b = material(&props()).unwrap();
        assert!(Arc::ptr_eq(&a, &b));
        let mut other = props();
        other[5] = 0.0;
        assert!(!Arc::ptr_eq(&a, &material(&other).unwrap()));
        let bad = material(&[1.0, 9.0, 26.0, 31.0, 0.0, 0.0]).unwrap_err();
        assert!(bad.starts_with("PROPS(2) = 9"), "{bad}");
    }

    #[test]
    fn kratos_order_swaps_the_last_two_shears_in_stress_and_tangent() {
        let kratos = material(&props()).unwrap();
        let mut abaqus_props = props();
        abaqus_props[5] = 0.0;
        let abaqus = material(&abaqus_props).unwrap();
        let z = vec![0.0; kratos.description.nstatv()];
        let e_abaqus = [-1e-3, -2e-4, -3e-4, 2e-4, 3e-4, -1e-4];
        let e_kratos = [-1e-3, -2e-4, -3e-4, 2e-4, -1e-4, 3e-4];
        let zero = [0.0; 6];
        let inc = |e| Increment {
            ntens: 6,
            ndi_nshr: (Some(3), Some(3)),
            stran: e,
            dstran: &zero,
            statev: &z,
        };
        let a = integrate(&abaqus, &inc(&e_abaqus)).unwrap();
        let k = integrate(&kratos, &inc(&e_kratos)).unwrap();
        let p = [0, 1, 2, 3, 5, 4];
        for r in 0..6 {
            assert_eq!(k.stress[r], a.stress[p[r]]);
            for c in 0..6 {
                assert_eq!(k.ddsdde[r + 6 * c], a.ddsdde[p[r] + 6 * p[c]]);
            }
        }
        assert_eq!(k.statev, a.statev, "the states do not depend on the caller's order");
    }

    #[test]
    fn shapes_that_do_not_fit_are_configuration_errors() {
        let u = material(&props()).unwrap();
        let z = vec![0.0; u.description.nstatv()];
        let zero = [0.0; 6];
        let inc = Increment {
            ntens: 6,
            ndi_nshr: (None, None),
            stran: &zero,
            dstran: &zero,
            statev: &z[1..],
        };
        let Failure::Config(m) = integrate(&u, &inc).unwrap_err() else { panic!() };
        assert!(m.starts_with("NSTATV = 80: expected 81 for the Lebedev rule of 26 points"), "{m}");
        let Failure::Config(m) =
            integrate(&u, &Increment { ntens: 3, statev: &z, ..inc }).unwrap_err()
        else {
            panic!()
        };
        assert!(m.starts_with("NTENS = 3: expected 6"), "{m}");
        let Failure::Config(m) =
            integrate(&u, &Increment { ndi_nshr: (Some(2), None), statev: &z, ..inc }).unwrap_err()
        else {
            panic!()
        };
        assert_eq!(m, "NDI = 2: expected 3 with NTENS = 6");
        let bad = [0.0, -0.5, 0.0, 0.0, 0.0, 0.0];
        let Failure::Point(m) =
            integrate(&u, &Increment { stran: &bad, statev: &z, ..inc }).unwrap_err()
        else {
            panic!()
        };
        assert!(m.contains("1 + 2 ε22 = 0e0 ≤ 0"), "{m}");
        let mut spent = z.clone();
        spent[80] = f64::NAN;
        let Failure::Point(m) = integrate(&u, &Increment { statev: &spent, ..inc }).unwrap_err()
        else {
            panic!()
        };
        assert!(m.starts_with("STATEV(81) = NaN: expected the energy density dissipated"), "{m}");
        assert!(first_report("a message seen once"));
        assert!(!first_report("a message seen once"));
    }
}
