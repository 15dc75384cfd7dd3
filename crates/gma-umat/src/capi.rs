//! The C API (`include/gma.h`, `docs/umat.md`, "The C API"): for codes that are not shaped
//! like a UMAT, the MGIS model of a material and a batch of points of gma's 3D material —
//! make a material from a TOML text, a batch of `n` points, integrate with the consistent
//! tangent, update or revert, read fields — with an error code on every fallible call and
//! the message of this thread's last error. Every function checks its pointers for NULL and
//! catches panics, so none unwinds into C.

use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

use gma_batch::{Batch, BatchMaterial, Field, Parallelism, SceneSource, SolidGrid, SolidSpec};

/// Success.
pub const GMA_OK: c_int = 0;
/// Bad input (a NULL pointer, a bad TOML text, a strain that is not a deformation, a wrong
/// length, an unknown field): nothing changed.
pub const GMA_INVALID: c_int = 1;
/// Some points could not be integrated: no committed state changed and no trial is pending.
pub const GMA_INTEGRATION_FAILED: c_int = 2;
/// `gma_batch_update` without a successful integration since the last update or revert.
pub const GMA_NOTHING_PENDING: c_int = 3;
/// An internal error (a bug: please report it with the message).
pub const GMA_INTERNAL: c_int = 4;

/// A material of gma's 3D model (opaque), made by [`gma_material_from_toml`].
#[derive(Debug)]
pub struct GmaMaterial {
    material: BatchMaterial<SolidGrid>,
}

/// A batch of material points of one material (opaque), made by [`gma_batch_new`].
#[derive(Debug)]
pub struct GmaBatch {
    batch: Batch<SolidGrid>,
}

thread_local! {
    /// The message of this thread's last failed call (each thread sees its own, as with
    /// `errno`): never shared between threads.
    static LAST_ERROR: RefCell<CString> = RefCell::new(CString::default());
}

fn set_error(message: &str) {
    let c = CString::new(message.replace('\0', "\\0")).unwrap_or_default();
    LAST_ERROR.with(|e| *e.borrow_mut() = c);
}

/// Runs `f`, turning an error into its code (and this thread's last error) and a panic into
/// [`GMA_INTERNAL`].
fn guarded(f: impl FnOnce() -> Result<(), (c_int, String)>) -> c_int {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(Ok(())) => GMA_OK,
        Ok(Err((code, message))) => {
            set_error(&message);
            code
        }
        Err(_) => {
            set_error("internal error: a panic in gma (please report it)");
            GMA_INTERNAL
        }
    }
}

fn invalid(message: impl Into<String>) -> (c_int, String) {
    (GMA_INVALID, message.into())
}

fn null(name: &str) -> (c_int, String) {
    invalid(format!("{name} is NULL"))
}

/// The message of the calling thread's last failed call, as a NUL-terminated UTF-8 string
/// ("" if none has failed). It stays valid until the thread's next failing call; never free
/// it.
#[unsafe(no_mangle)]
pub extern "C" fn gma_last_error() -> *const c_char {
    LAST_ERROR.with(|e| e.borrow().as_ptr())
}

/// The material of a TOML text: the tables of a 3D scene without stages (`name`,
/// `dimension = 3`, `[material]`, `[effects]`, `[grid]`, `[solver]`; `docs/scenes.md`).
/// Returns NULL on error (see [`gma_last_error`]). Free it with [`gma_material_free`].
///
/// # Safety
/// `toml` is NULL or a NUL-terminated string.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_material_from_toml(toml: *const c_char) -> *mut GmaMaterial {
    let mut out = std::ptr::null_mut();
    guarded(|| {
        if toml.is_null() {
            return Err(null("toml"));
        }
        // SAFETY: not NULL (checked), NUL-terminated by the contract.
        let text = unsafe { CStr::from_ptr(toml) }
            .to_str()
            .map_err(|e| invalid(format!("toml: not UTF-8 ({e})")))?;
        let scene = gma_batch::load_scene(SceneSource::Toml(text), &[])
            .map_err(|e| invalid(e.to_string()))?;
        let spec = SolidSpec::from_scene(&scene).map_err(|e| invalid(e.to_string()))?;
        let material = BatchMaterial::solid(spec).map_err(|e| invalid(e.to_string()))?;
        out = Box::into_raw(Box::new(GmaMaterial { material }));
        Ok(())
    });
    out
}

/// Frees a material (NULL: nothing). Batches made from it stay valid.
///
/// # Safety
/// `material` is NULL or a pointer from [`gma_material_from_toml`] not freed before.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_material_free(material: *mut GmaMaterial) {
    if !material.is_null() {
        // SAFETY: made by `Box::into_raw` in `gma_material_from_toml`, freed once (contract).
        drop(unsafe { Box::from_raw(material) });
    }
}

/// The number of computed directions per point (0 for NULL).
///
/// # Safety
/// `material` is NULL or a live material.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_material_n_directions(material: *const GmaMaterial) -> usize {
    // SAFETY: NULL or a live material (contract).
    unsafe { material.as_ref() }.map_or(0, |m| m.material.n_directions())
}

/// A batch of `n_points` virgin points of `material`, integrated in parallel over points
/// (see [`gma_batch_set_parallel`]). Returns NULL on error. Free it with [`gma_batch_free`].
///
/// # Safety
/// `material` is NULL or a live material.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_batch_new(
    material: *const GmaMaterial,
    n_points: usize,
) -> *mut GmaBatch {
    let mut out = std::ptr::null_mut();
    guarded(|| {
        // SAFETY: NULL or a live material (contract).
        let m = unsafe { material.as_ref() }.ok_or_else(|| null("material"))?;
        let batch = Batch::new(m.material.clone(), n_points).map_err(|e| invalid(e.to_string()))?;
        out = Box::into_raw(Box::new(GmaBatch { batch }));
        Ok(())
    });
    out
}

/// Frees a batch (NULL: nothing).
///
/// # Safety
/// `batch` is NULL or a pointer from [`gma_batch_new`] not freed before.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_batch_free(batch: *mut GmaBatch) {
    if !batch.is_null() {
        // SAFETY: made by `Box::into_raw` in `gma_batch_new`, freed once (contract).
        drop(unsafe { Box::from_raw(batch) });
    }
}

/// The number of points (0 for NULL).
///
/// # Safety
/// `batch` is NULL or a live batch.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_batch_n_points(batch: *const GmaBatch) -> usize {
    // SAFETY: NULL or a live batch (contract).
    unsafe { batch.as_ref() }.map_or(0, |b| b.batch.len())
}

/// Integrates points one after the other (`parallel` = 0) or on all cores (otherwise); the
/// results are the same bits.
///
/// # Safety
/// `batch` is NULL or a live batch not used by another thread during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_batch_set_parallel(batch: *mut GmaBatch, parallel: c_int) -> c_int {
    guarded(|| {
        // SAFETY: NULL or a live batch, not shared during the call (contract).
        let b = unsafe { batch.as_mut() }.ok_or_else(|| null("batch"))?;
        b.batch.set_parallelism(if parallel == 0 {
            Parallelism::Sequential
        } else {
            Parallelism::Rayon
        });
        Ok(())
    })
}

/// From the committed states, the trial states of every point at the end-of-step strains
/// `strain` (`6 n` values: per point `ε11 ε22 ε33 γ12 γ13 γ23`, engineering shears of the
/// Green–St-Venant strain). Writes `6 n` stresses (`S11 S22 S33 S12 S13 S23`, second
/// Piola–Kirchhoff, Pa, tension positive) and, unless `tangent` is NULL, `36 n` tangent
/// entries, row-major per point: `tangent[36 p + 6 i + j] = ∂S_i/∂ε_j`. On failure no
/// committed state changes, no trial is pending and the outputs are unspecified.
///
/// # Safety
/// `batch` is NULL or a live batch not used by another thread during the call; `strain` and
/// `stress` are NULL or hold `6 n` values, `tangent` NULL or `36 n`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_batch_integrate(
    batch: *mut GmaBatch,
    strain: *const f64,
    stress: *mut f64,
    tangent: *mut f64,
) -> c_int {
    guarded(|| {
        // SAFETY: NULL or a live batch, not shared during the call (contract).
        let b = unsafe { batch.as_mut() }.ok_or_else(|| null("batch"))?;
        let n = b.batch.len();
        if strain.is_null() {
            return Err(null("strain"));
        }
        if stress.is_null() {
            return Err(null("stress"));
        }
        // SAFETY: not NULL (checked); `6 n` readable values by the contract; `[f64; 6]` has
        // the alignment of `f64`, which the caller's `double` array has.
        let e = unsafe { std::slice::from_raw_parts(strain.cast::<[f64; 6]>(), n) };
        let mut s = vec![[0.0; 6]; n];
        let mut k = if tangent.is_null() { None } else { Some(vec![[[0.0; 6]; 6]; n]) };
        b.batch.integrate(e, &mut s, k.as_deref_mut()).map_err(|err| {
            let code = match err {
                gma_batch::BatchError::Integration { .. } => GMA_INTEGRATION_FAILED,
                _ => GMA_INVALID,
            };
            (code, err.to_string())
        })?;
        // SAFETY: not NULL (checked); `6 n` writable values by the contract.
        let out = unsafe { std::slice::from_raw_parts_mut(stress, 6 * n) };
        out.copy_from_slice(s.as_flattened());
        if let Some(k) = k {
            // SAFETY: not NULL (this branch); `36 n` writable values by the contract.
            let out = unsafe { std::slice::from_raw_parts_mut(tangent, 36 * n) };
            for (o, kp) in out.chunks_exact_mut(36).zip(&k) {
                o.copy_from_slice(kp.as_flattened());
            }
        }
        Ok(())
    })
}

/// Commits the trial states of the last successful integration.
///
/// # Safety
/// `batch` is NULL or a live batch not used by another thread during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_batch_update(batch: *mut GmaBatch) -> c_int {
    guarded(|| {
        // SAFETY: NULL or a live batch, not shared during the call (contract).
        let b = unsafe { batch.as_mut() }.ok_or_else(|| null("batch"))?;
        b.batch.update().map_err(|e| (GMA_NOTHING_PENDING, e.to_string()))
    })
}

/// Discards the trial states of the last integration (nothing if none is pending).
///
/// # Safety
/// `batch` is NULL or a live batch not used by another thread during the call.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_batch_revert(batch: *mut GmaBatch) -> c_int {
    guarded(|| {
        // SAFETY: NULL or a live batch, not shared during the call (contract).
        let b = unsafe { batch.as_mut() }.ok_or_else(|| null("batch"))?;
        b.batch.revert();
        Ok(())
    })
}

/// Writes `values` into `out` of `len` entries, checking the length.
///
/// # Safety
/// `out` is NULL or holds `len` writable values.
// SAFETY: callers pass NULL or a buffer of `len` writable values (the contract above).
unsafe fn write_out(
    out: *mut f64,
    len: usize,
    values: &[f64],
    what: &str,
) -> Result<(), (c_int, String)> {
    if out.is_null() {
        return Err(null("out"));
    }
    if len != values.len() {
        return Err(invalid(format!("len = {len}: expected {} values of {what}", values.len())));
    }
    // SAFETY: not NULL (checked); `len` writable values by the contract.
    unsafe { std::slice::from_raw_parts_mut(out, len) }.copy_from_slice(values);
    Ok(())
}

/// A quantity of every point's committed state into `out` (`len` values, checked):
/// `"stress"` (`6 n`, Pa), `"strain"` (`6 n`), `"energy"` (`n`, stored elastic energy
/// density, J/m³), `"dissipated"` (`n`, J/m³ dissipated so far), or a per-direction field
/// (`n × n_directions`, point after point): `"U"` (J/m², before the quadrature weight),
/// `"D_eta"`, `"D_tau"`, `"lambda_c"` (m), `"lambda_t"` (m).
///
/// # Safety
/// `batch` is NULL or a live batch; `name` NULL or NUL-terminated; `out` NULL or `len`
/// writable values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn gma_batch_read(
    batch: *const GmaBatch,
    name: *const c_char,
    out: *mut f64,
    len: usize,
) -> c_int {
    guarded(|| {
        // SAFETY: NULL or a live batch (contract).
        let b = &unsafe { batch.as_ref() }.ok_or_else(|| null("batch"))?.batch;
        if name.is_null() {
            return Err(null("name"));
        }
        // SAFETY: not NULL (checked), NUL-terminated by the contract.
        let name = unsafe { CStr::from_ptr(name) }.to_string_lossy();
        let values: Vec<f64> = match name.as_ref() {
            "stress" => b.stresses().flatten().collect(),
            "strain" => b.strains().flatten().collect(),
            "energy" => b.energy().to_vec(),
            "dissipated" => b.dissipated().to_vec(),
            other => {
                let field =
                    Field::ALL.into_iter().find(|f| f.name() == other).ok_or_else(|| {
                        invalid(format!(
                            "name = \"{other}\": expected stress, strain, energy, dissipated, U, \
                         D_eta, D_tau, lambda_c or lambda_t"
                        ))
                    })?;
                b.field(field)
            }
        };
        // SAFETY: NULL or `len` writable values (contract).
        unsafe { write_out(out, len, &values, &name) }
    })
}
