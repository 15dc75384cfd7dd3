//! The Abaqus user-material entry point `umat_` (Fortran convention: every argument by
//! pointer, no hidden string length read). It copies the arguments it uses out of the
//! caller's memory (checking each pointer for NULL), runs [`crate::point::integrate`] inside
//! `catch_unwind`, and writes the response back only where the caller passed a place for it;
//! a failure writes PNEWDT = 0.5 where PNEWDT is given and non-finite stresses otherwise,
//! never STATEV, and reports the reason to stderr (`docs/umat.md`, "Failures").

use std::ffi::{c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

use crate::point::{self, Failure, Increment, Response, first_report};

/// Reads `*p`, or `None` for NULL.
///
/// # Safety
/// `p` is NULL or points to a readable `T`.
// SAFETY: callers pass NULL or a pointer to a readable `T` (the contract above).
unsafe fn read<T: Copy>(p: *const T) -> Option<T> {
    // SAFETY: not NULL (checked), and readable by the caller's contract; unaligned reads
    // accept any address the caller's compiler laid out.
    (!p.is_null()).then(|| unsafe { p.read_unaligned() })
}

/// Copies `n` values from `p`, or `None` for NULL.
///
/// # Safety
/// `p` is NULL or points to `n` readable `f64`s.
// SAFETY: callers pass NULL or a pointer to `n` readable values (the contract above).
unsafe fn read_array(p: *const f64, n: usize) -> Option<Vec<f64>> {
    if p.is_null() {
        return None;
    }
    // SAFETY: not NULL (checked); the caller's contract gives `n` readable values from `p`.
    Some((0..n).map(|i| unsafe { p.add(i).read_unaligned() }).collect())
}

/// Writes `values` from `p` onwards; nothing for NULL.
///
/// # Safety
/// `p` is NULL or points to `values.len()` writable `f64`s.
// SAFETY: callers pass NULL or a pointer to `values.len()` writable values (above).
unsafe fn write_array(p: *mut f64, values: &[f64]) {
    if p.is_null() {
        return;
    }
    for (i, v) in values.iter().enumerate() {
        // SAFETY: not NULL (checked); the caller's contract gives `values.len()` writable
        // values from `p`.
        unsafe { p.add(i).write_unaligned(*v) };
    }
}

/// The caller's pointers, as `umat_` receives them (only those the UMAT reads or writes).
#[derive(Debug, Clone, Copy)]
struct Args {
    stress: *mut f64,
    statev: *mut f64,
    ddsdde: *mut f64,
    sse: *mut f64,
    spd: *mut f64,
    stran: *const f64,
    dstran: *const f64,
    ndi: *const c_int,
    nshr: *const c_int,
    ntens: *const c_int,
    nstatv: *const c_int,
    props: *const f64,
    nprops: *const c_int,
    pnewdt: *mut f64,
    noel: *const c_int,
    npt: *const c_int,
    kstep: *const c_int,
    kinc: *const c_int,
}

fn count(value: Option<c_int>, name: &str) -> Result<usize, Failure> {
    let v = value.ok_or_else(|| Failure::Config(format!("{name} is NULL: expected a count")))?;
    usize::try_from(v).map_err(|_| Failure::Config(format!("{name} = {v}: expected a count ≥ 0")))
}

/// The whole call on copies of the caller's data.
///
/// # Safety
/// Every pointer of `a` is NULL or valid for the reads and writes the UMAT interface allows.
// SAFETY: `umat_` passes the caller's pointers, each NULL or valid as the interface says.
unsafe fn call(a: &Args) -> Result<(), Failure> {
    // SAFETY: NULL or one readable value (`call`'s contract).
    let ntens = count(unsafe { read(a.ntens) }, "NTENS")?;
    if !(1..=6).contains(&ntens) {
        return Err(Failure::Config(format!(
            "NTENS = {ntens}: expected 6 (3D) or 4 (plane strain, axisymmetric)"
        )));
    }
    // SAFETY: NULL or one readable value (`call`'s contract).
    let nstatv = count(unsafe { read(a.nstatv) }, "NSTATV")?;
    // SAFETY: NULL or one readable value (`call`'s contract).
    let nprops = count(unsafe { read(a.nprops) }, "NPROPS")?;
    let null = |name: &str| Failure::Config(format!("{name} is NULL: the UMAT needs it"));
    // SAFETY: NULL or NPROPS readable values (`call`'s contract).
    let props = unsafe { read_array(a.props, nprops) }.ok_or_else(|| null("PROPS"))?;
    let umat = point::material(&props).map_err(Failure::Config)?;
    // SAFETY: NULL or NTENS readable values (`call`'s contract).
    let stran = unsafe { read_array(a.stran, ntens) }.ok_or_else(|| null("STRAN"))?;
    // SAFETY: NULL or NTENS readable values (`call`'s contract).
    let dstran = unsafe { read_array(a.dstran, ntens) }.ok_or_else(|| null("DSTRAN"))?;
    // SAFETY: NULL or NSTATV readable values (`call`'s contract).
    let statev = unsafe { read_array(a.statev, nstatv) }.ok_or_else(|| null("STATEV"))?;
    // SAFETY: NULL or one readable value each (`call`'s contract).
    let ndi_nshr = unsafe { (read(a.ndi), read(a.nshr)) };
    let inc = Increment { ntens, ndi_nshr, stran: &stran, dstran: &dstran, statev: &statev };
    let Response { stress, ddsdde, statev, sse, spd } = point::integrate(&umat, &inc)?;
    // SAFETY: each pointer is NULL (nothing is written) or writable for NTENS, NTENS², NSTATV
    // and one value by `call`'s contract.
    unsafe {
        write_array(a.stress, &stress[..ntens]);
        write_array(a.ddsdde, &ddsdde[..ntens * ntens]);
        write_array(a.statev, &statev);
        write_array(a.sse, &[sse]);
        write_array(a.spd, &[spd]);
    }
    Ok(())
}

/// The point's data for a failure message: element, point, step, increment and strains.
///
/// # Safety
/// As [`call`].
// SAFETY: as `call`: the pointers are `umat_`'s, each NULL or valid.
unsafe fn point_data(a: &Args) -> String {
    let int = |p: *const c_int| {
        // SAFETY: NULL or readable by the contract of `point_data`.
        unsafe { read(p) }.map_or_else(|| "NULL".to_owned(), |v| v.to_string())
    };
    // SAFETY: NULL or readable by the contract of `point_data`.
    let ntens = unsafe { read(a.ntens) }.and_then(|n| usize::try_from(n).ok()).unwrap_or(0);
    let array = |p: *const f64| {
        // SAFETY: NULL or NTENS readable values by the contract of `point_data`.
        unsafe { read_array(p, ntens.min(6)) }
            .map_or_else(|| "NULL".to_owned(), |v| format!("{v:?}"))
    };
    format!(
        "NOEL = {}, NPT = {}, KSTEP = {}, KINC = {}, STRAN = {}, DSTRAN = {}",
        int(a.noel),
        int(a.npt),
        int(a.kstep),
        int(a.kinc),
        array(a.stran),
        array(a.dstran)
    )
}

/// The Abaqus user-material subroutine `UMAT` for gma's 3D material (`docs/umat.md`): the
/// symbol `umat_` of a Fortran compiler, every argument by pointer; `CMNAME`'s hidden
/// length is never read (a caller that passes one passes a harmless extra argument).
///
/// Reads PROPS (the layout of `docs/umat.md`), NTENS (6, or 4 for plane strain and
/// axisymmetry), NSTATV, STRAN, DSTRAN and STATEV; writes STRESS, DDSDDE (column-major,
/// `DDSDDE(I, J) = ∂STRESS(I)/∂STRAN(J)`), STATEV, SSE and SPD. The other arguments are not
/// read and may be NULL, as may SSE, SPD and PNEWDT. On any failure STATEV is left as it
/// came, PNEWDT is set to 0.5 if given and STRESS to NaN otherwise, and the reason is written
/// to stderr (a configuration error once per distinct message). Safe to call from several
/// threads at once.
///
/// # Safety
/// Every pointer is NULL or valid as the UMAT interface defines it: STRESS, STRAN and DSTRAN
/// for NTENS values, DDSDDE for NTENS², STATEV for NSTATV, PROPS for NPROPS, the scalars for
/// one; the output arrays are not read or written by another thread during the call.
#[unsafe(no_mangle)]
#[allow(clippy::too_many_arguments, non_snake_case)]
pub unsafe extern "C" fn umat_(
    STRESS: *mut f64,
    STATEV: *mut f64,
    DDSDDE: *mut f64,
    SSE: *mut f64,
    SPD: *mut f64,
    SCD: *mut f64,
    RPL: *mut f64,
    DDSDDT: *mut f64,
    DRPLDE: *mut f64,
    DRPLDT: *mut f64,
    STRAN: *const f64,
    DSTRAN: *const f64,
    TIME: *const f64,
    DTIME: *const f64,
    TEMP: *const f64,
    DTEMP: *const f64,
    PREDEF: *const f64,
    DPRED: *const f64,
    CMNAME: *const c_char,
    NDI: *const c_int,
    NSHR: *const c_int,
    NTENS: *const c_int,
    NSTATV: *const c_int,
    PROPS: *const f64,
    NPROPS: *const c_int,
    COORDS: *const f64,
    DROT: *const f64,
    PNEWDT: *mut f64,
    CELENT: *const f64,
    DFGRD0: *const f64,
    DFGRD1: *const f64,
    NOEL: *const c_int,
    NPT: *const c_int,
    LAYER: *const c_int,
    KSPT: *const c_int,
    KSTEP: *const c_int,
    KINC: *const c_int,
) {
    let _unused = (SCD, RPL, DDSDDT, DRPLDE, DRPLDT, TIME, DTIME, TEMP, DTEMP, PREDEF, DPRED);
    let _unused = (CMNAME, COORDS, DROT, CELENT, DFGRD0, DFGRD1, LAYER, KSPT);
    let a = Args {
        stress: STRESS,
        statev: STATEV,
        ddsdde: DDSDDE,
        sse: SSE,
        spd: SPD,
        stran: STRAN,
        dstran: DSTRAN,
        ndi: NDI,
        nshr: NSHR,
        ntens: NTENS,
        nstatv: NSTATV,
        props: PROPS,
        nprops: NPROPS,
        pnewdt: PNEWDT,
        noel: NOEL,
        npt: NPT,
        kstep: KSTEP,
        kinc: KINC,
    };
    // SAFETY: `umat_`'s own contract is `call`'s.
    let outcome = catch_unwind(AssertUnwindSafe(|| unsafe { call(&a) }));
    let failure = match outcome {
        Ok(Ok(())) => return,
        Ok(Err(f)) => f,
        Err(panic) => {
            let what = panic
                .downcast_ref::<&str>()
                .map(|s| (*s).to_owned())
                .or_else(|| panic.downcast_ref::<String>().cloned())
                .unwrap_or_default();
            Failure::Point(format!("internal error (please report it): {what}"))
        }
    };
    // Nothing below can unwind out of `umat_`: the report and the writes do not panic on any
    // input (eprintln! to a closed stderr is the one exception, and is caught).
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let report = match &failure {
            Failure::Config(m) => first_report(m).then(|| format!("gma umat_: {m}")),
            // SAFETY: `umat_`'s own contract is `point_data`'s.
            Failure::Point(m) => Some(format!("gma umat_: {m} ({})", unsafe { point_data(&a) })),
        };
        if let Some(r) = report {
            eprintln!("{r}");
        }
        // SAFETY: NULL (nothing written) or writable as `umat_`'s contract says.
        let ntens = unsafe { read(a.ntens) }.and_then(|n| usize::try_from(n).ok()).unwrap_or(0);
        if a.pnewdt.is_null() {
            // SAFETY: NULL or writable for NTENS values (at most the 6 the UMAT offers).
            unsafe { write_array(a.stress, &[f64::NAN; 6][..ntens.min(6)]) };
        } else {
            // SAFETY: not NULL, writable by `umat_`'s contract.
            unsafe { write_array(a.pnewdt, &[0.5]) };
        }
    }));
}

/// `umat_` with NTENS = 6 called from Rust on slices: the stress and the column-major DDSDDE
/// of the increment `dstran` from `stran`, with `statev` updated in place; `pnewdt` is the
/// caller's PNEWDT, or None to pass NULL as Kratos does. Every argument the UMAT does not read
/// is NULL. The entry the bench, the cost example and the threads test share.
///
/// # Panics
/// If `statev` or `props` has more entries than a C `int` counts.
pub fn umat_3d(
    props: &[f64],
    stran: &[f64; 6],
    dstran: &[f64; 6],
    statev: &mut [f64],
    pnewdt: Option<&mut f64>,
) -> ([f64; 6], [f64; 36]) {
    use std::ptr::{null, null_mut};
    let count = |n: usize| c_int::try_from(n).expect("a count a C int holds");
    let (ntens, nstatv, nprops) = (6, count(statev.len()), count(props.len()));
    let (mut stress, mut ddsdde) = ([0.0; 6], [0.0; 36]);
    let pnewdt = pnewdt.map_or(null_mut(), |p| p as *mut f64);
    // SAFETY: STRESS, STRAN and DSTRAN hold NTENS = 6 values, DDSDDE 36, STATEV NSTATV and
    // PROPS NPROPS, the counts and PNEWDT one each (or NULL); every other argument is NULL,
    // which the UMAT accepts; nothing else touches these buffers during the call.
    unsafe {
        umat_(
            stress.as_mut_ptr(),
            statev.as_mut_ptr(),
            ddsdde.as_mut_ptr(),
            null_mut(),
            null_mut(),
            null_mut(),
            null_mut(),
            null_mut(),
            null_mut(),
            null_mut(),
            stran.as_ptr(),
            dstran.as_ptr(),
            null(),
            null(),
            null(),
            null(),
            null(),
            null(),
            null(),
            null(),
            null(),
            &ntens,
            &nstatv,
            props.as_ptr(),
            &nprops,
            null(),
            null(),
            pnewdt,
            null(),
            null(),
            null(),
            null(),
            null(),
            null(),
            null(),
            null(),
            null(),
        );
    }
    (stress, ddsdde)
}
