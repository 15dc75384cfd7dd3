//! The library as C sees it: C drivers (`tests/c/`) compiled by this test with the system's C
//! compiler against `include/gma.h` and the freshly built `libgma_umat.so`, run, and compared
//! with gma's own 3D material point — `gma_solver::SolidPoint` on a drained triaxial path and
//! `gma_batch::Batch<SolidGrid>` on every path — to 1e-10 relative, tangent included; the
//! failure cases get their message and no crash.

use std::path::{Path, PathBuf};
use std::process::Command;

use gma_batch::{Batch, SolidGrid, tensor_to_voigt};
use gma_solver::{Quantity, SolidPoint, SolidStage};
use gma_umat::material;

const TOL: f64 = 1e-10;

/// The directory of the test binary, which holds the `libgma_umat.so` built with it.
fn deps() -> PathBuf {
    std::env::current_exe().unwrap().parent().unwrap().to_path_buf()
}

/// Compiles `tests/c/<name>.c` against the header and the library into an executable of its
/// own for the test `tag` (tests run in parallel); returns it.
fn compile(name: &str, tag: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let lib = deps();
    assert!(lib.join("libgma_umat.so").exists(), "no libgma_umat.so in {}", lib.display());
    let exe = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-{tag}"));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".to_owned());
    let out = Command::new(&cc)
        .args(["-std=c99", "-O1", "-Wall", "-Wextra", "-Werror", "-o"])
        .arg(&exe)
        .arg(dir.join("tests/c").join(format!("{name}.c")))
        .arg("-I")
        .arg(dir.join("include"))
        .arg("-L")
        .arg(&lib)
        .arg(format!("-Wl,-rpath,{}", lib.display()))
        .args(["-lgma_umat", "-lm"])
        .output()
        .unwrap_or_else(|e| panic!("cannot run the C compiler `{cc}`: {e}"));
    assert!(out.status.success(), "{cc} failed:\n{}", String::from_utf8_lossy(&out.stderr));
    exe
}

/// Runs a driver with `arg`; returns its stdout and stderr (and fails the test if it failed).
///
/// The driver finds the library through its RUNPATH, which the dynamic loader consults only
/// after `LD_LIBRARY_PATH`; `cargo test` puts `target/release` on that path, where an older
/// `libgma_umat.so` from an earlier `cargo build` may lie. So the child's `LD_LIBRARY_PATH` is
/// the test binary's own directory, and the driver runs the library built with this test.
fn run(exe: &Path, arg: &str) -> (String, String) {
    let out = Command::new(exe).arg(arg).env("LD_LIBRARY_PATH", deps()).output().unwrap();
    let (stdout, stderr) = (
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    );
    assert!(out.status.success(), "{} {arg} failed:\n{stdout}\n{stderr}", exe.display());
    (stdout, stderr)
}

/// The rows of the driver's output that start with `tag`, as numbers.
fn rows(out: &str, tag: &str) -> Vec<Vec<f64>> {
    out.lines()
        .filter_map(|l| l.strip_prefix(tag).filter(|r| r.starts_with(' ')))
        .map(|r| r.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect()
}

/// `max |a − b| / max |b|` (0 for two zero vectors).
fn relative(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    let scale = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = a.iter().zip(b).fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    if scale == 0.0 { diff } else { diff / scale }
}

/// What gma's batch gives along `path` (Voigt strains in gma's order): per step the stress,
/// the tangent, the energy and the dissipated energy.
struct Reference {
    stress: Vec<[f64; 6]>,
    tangent: Vec<[[f64; 6]; 6]>,
    energy: Vec<f64>,
    dissipated: Vec<f64>,
}

fn batch_along(props: &[f64], path: &[[f64; 6]]) -> Reference {
    let umat = material(props).unwrap();
    let mut b: Batch<SolidGrid> = Batch::new(umat.material().clone(), 1).unwrap();
    let mut r = Reference { stress: vec![], tangent: vec![], energy: vec![], dissipated: vec![] };
    for e in path {
        let (mut s, mut k) = ([[0.0; 6]], [[[0.0; 6]; 6]]);
        b.integrate(&[*e], &mut s, Some(&mut k)).unwrap();
        b.update().unwrap();
        r.stress.push(s[0]);
        r.tangent.push(k[0]);
        r.energy.push(b.energy()[0]);
        r.dissipated.push(b.dissipated()[0]);
    }
    r
}

/// Writes the driver's path file: PROPS, NSTATV, NTENS and the strains in the caller's
/// order (`to_caller[c]` = gma's index of the caller's component `c`).
fn path_file(
    name: &str,
    props: &[f64],
    ntens: usize,
    to_caller: &[usize],
    path: &[[f64; 6]],
) -> PathBuf {
    let nstatv = material(props).unwrap().description.nstatv();
    let mut text = format!("{}\n", props.len());
    for p in props {
        text.push_str(&format!("{p:e}\n"));
    }
    text.push_str(&format!("{nstatv} {ntens} {}\n", path.len()));
    for e in path {
        let line: Vec<String> = to_caller[..ntens].iter().map(|&g| format!("{:e}", e[g])).collect();
        text.push_str(&line.join(" "));
        text.push('\n');
    }
    let file = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}.path"));
    std::fs::write(&file, text).unwrap();
    file
}

/// Runs the UMAT driver along `path` and checks every step against the batch; returns the
/// largest relative differences of stress and tangent.
fn check_path(name: &str, props: &[f64], ntens: usize, path: &[[f64; 6]]) -> (f64, f64) {
    let order = material(props).unwrap().description.order;
    let map = if ntens == 4 { [0, 1, 2, 3, 4, 5] } else { order.to_gma() };
    let file = path_file(name, props, ntens, &map, path);
    let (out, _) = run(&compile("umat_driver", name), file.to_str().unwrap());
    let reference = batch_along(props, path);
    let (s, d, v, e) = (rows(&out, "S"), rows(&out, "D"), rows(&out, "V"), rows(&out, "E"));
    assert_eq!(s.len(), path.len(), "{out}");
    let e0 = material(props).unwrap().description.initial_void_ratio;
    let (mut worst_s, mut worst_k) = (0.0f64, 0.0f64);
    for step in 0..path.len() {
        let want_s: Vec<f64> = (0..ntens).map(|c| reference.stress[step][map[c]]).collect();
        // DDSDDE is column-major: entry (r, c) at r + c·NTENS.
        let mut want_k = vec![0.0; ntens * ntens];
        for r in 0..ntens {
            for c in 0..ntens {
                want_k[r + c * ntens] = reference.tangent[step][map[r]][map[c]];
            }
        }
        worst_s = worst_s.max(relative(&s[step], &want_s));
        worst_k = worst_k.max(relative(&d[step], &want_k));
        assert!(relative(&e[step], &[reference.energy[step], reference.dissipated[step]]) <= TOL);
        let g = gma_batch::voigt_to_tensor::<SolidGrid>(&path[step]);
        let void_ratio = (1.0 + e0) * g.stretch_determinant().sqrt() - 1.0;
        assert!((v[step][0] - void_ratio).abs() <= 1e-14, "void ratio at step {step}");
        assert_eq!(v[step][1..], e[step][..], "STATEV's energies are SSE and SPD");
    }
    assert!(worst_s <= TOL && worst_k <= TOL, "{name}: stress {worst_s:e}, tangent {worst_k:e}");
    let last = reference.dissipated.last().copied().unwrap_or(0.0);
    println!(
        "{name}: {} steps, stress {worst_s:e}, tangent {worst_k:e}, dissipated {last:e} J/m³",
        path.len()
    );
    (worst_s, worst_k)
}

fn toyoura(points: f64, order: f64) -> Vec<f64> {
    vec![1.0, 2.0, points, 31.0, 0.0, order]
}

#[test]
fn an_oedometric_path_through_the_c_umat_is_the_batch_to_1e_10() {
    // Loading to ε11 = −3 %, unloading to −1 % and reloading to −4 %: damage, plasticity and
    // their unloading branches.
    let mut path = vec![];
    for (from, to, n) in [(0.0, -0.03, 60), (-0.03, -0.01, 20), (-0.01, -0.04, 60)] {
        for i in 1..=n {
            let e11 = from + (to - from) * f64::from(i) / f64::from(n);
            path.push([e11, 0.0, 0.0, 0.0, 0.0, 0.0]);
        }
    }
    let props = toyoura(302.0, 0.0);
    check_path("oedometric", &props, 6, &path);
    // The batch's dissipation grew: the path is not elastic.
    assert!(batch_along(&props, &path).dissipated.last().unwrap() > &0.0);
}

#[test]
fn a_drained_triaxial_path_through_the_c_umat_is_the_solid_point_to_1e_10() {
    triaxial_through_the_umat("triaxial", &toyoura(302.0, 0.0));
}

#[test]
fn with_tangential_plasticity_the_triaxial_path_is_the_solid_point_to_1e_10() {
    // PROPS(4) = 63: every effect and sliding; nine STATEV values per direction.
    let mut props = toyoura(302.0, 0.0);
    props[3] = 63.0;
    assert_eq!(material(&props).unwrap().description.nstatv(), 9 * 151 + 3);
    triaxial_through_the_umat("triaxial-sliding", &props);
}

/// Drained triaxial loading, unloading and reloading of the solid point of `props`, then the
/// same strains through the C UMAT driver against the batch and the point.
fn triaxial_through_the_umat(name: &str, props: &[f64]) {
    let props = props.to_vec();
    let umat = material(&props).unwrap();
    let m = umat.material().material().as_ref();
    let mut point = SolidPoint::new(m, umat.description.initial_void_ratio).unwrap();
    let stages = [
        SolidStage::isotropic(100.0, 2e-3),
        SolidStage::drained_triaxial(-0.2, 2e-3).until(Quantity::QKpa, 200.0),
        SolidStage::drained_triaxial(0.0, 2e-3).until(Quantity::QKpa, 20.0),
        SolidStage::drained_triaxial(-0.2, 2e-3).until(Quantity::QKpa, 250.0),
    ];
    let history = point.run(&stages).unwrap();
    let points = &history.points[1..];
    let path: Vec<[f64; 6]> =
        points.iter().map(|p| tensor_to_voigt::<SolidGrid>(&p.strain)).collect();
    check_path(name, &props, 6, &path);
    // The UMAT's stresses are the material point's own S.
    let sp = format!("{name}-sp");
    let file = path_file(&sp, &props, 6, &[0, 1, 2, 3, 4, 5], &path);
    let (out, _) = run(&compile("umat_driver", &sp), file.to_str().unwrap());
    let mut worst = 0.0f64;
    for (s, p) in rows(&out, "S").iter().zip(points) {
        worst = worst.max(relative(s, &p.stress.components()));
    }
    let (dissipated, last) = (rows(&out, "E").last().unwrap()[1], points.last().unwrap());
    assert!(worst <= TOL, "stress against SolidPoint: {worst:e}");
    assert!((dissipated - last.dissipated).abs() <= TOL * last.dissipated);
    println!("{name} against SolidPoint: {} steps, stress {worst:e}", points.len());
}

#[test]
fn kratos_order_and_plane_strain_through_the_c_umat_are_the_batch_to_1e_10() {
    // Every component moving, so that γ13 ≠ γ23 tells the orders apart.
    let path: Vec<[f64; 6]> = (1..=40)
        .map(|i| {
            let t = f64::from(i) / 40.0;
            [-0.01 * t, -0.004 * t, -0.002 * t * t, 0.003 * t, -0.002 * t, 0.001 * t]
        })
        .collect();
    check_path("kratos-order", &toyoura(110.0, 1.0), 6, &path);
    check_path("abaqus-order", &toyoura(110.0, 0.0), 6, &path);
    // Plane strain, NTENS = 4 (11 22 33 12) with ε33 = 0: σ33 is returned.
    let plane: Vec<[f64; 6]> = path.iter().map(|e| [e[0], e[1], 0.0, e[3], 0.0, 0.0]).collect();
    check_path("plane-strain", &toyoura(110.0, 0.0), 4, &plane);
}

#[test]
fn bad_props_and_a_wrong_nstatv_get_their_message_and_no_crash() {
    let (out, err) = run(&compile("umat_driver", "bad"), "--bad");
    assert!(out.contains("badprops stress0_is_nan 1 statev_zero 1"), "{out}");
    assert!(out.contains("nstatv pnewdt 0.5 stress0 1 statev_zero 1"), "{out}");
    assert!(out.contains("strain pnewdt 0.5 statev_zero 1"), "{out}");
    assert!(out.contains("nulls survived statev_zero 1"), "{out}");
    let bad_preset =
        "gma umat_: PROPS(2) = 9: expected the preset: 1 glass_beads, 2 toyoura or 3 masado";
    assert_eq!(err.matches(bad_preset).count(), 1, "reported once:\n{err}");
    assert!(
        err.contains("gma umat_: NSTATV = 80: expected 81 for the Lebedev rule of 26 points"),
        "{err}"
    );
    assert!(err.contains("1 + 2 ε22 = ") && err.contains("NOEL = 8, NPT = 1"), "{err}");
    assert!(
        err.contains("gma umat_: NTENS is NULL") && err.contains("gma umat_: PROPS is NULL"),
        "{err}"
    );
}

#[test]
fn the_c_api_integrates_updates_reverts_and_reads_as_the_batch() {
    let (out, _) = run(&compile("capi_driver", "capi"), "");
    assert!(out.contains("bad_toml null 1 error `material.preset` = \"toyora\""), "{out}");
    let spec_props = toyoura(50.0, 0.0);
    let nd = material(&spec_props).unwrap().description.n_directions();
    assert!(out.contains(&format!("directions {nd} points 2")), "{out}");
    let (s, k) = (rows(&out, "S"), rows(&out, "K"));
    // The same material through the batch: the TOML's is the UMAT's (Lebedev 50, toyoura).
    let umat = material(&spec_props).unwrap();
    let mut b: Batch<SolidGrid> = Batch::new(umat.material().clone(), 2).unwrap();
    for step in 1..=3 {
        let t = -1e-3 * step as f64;
        let e = [[t, 0.0, 0.0, 0.0, 0.0, 0.0], [t, 0.0, 0.0, -0.4 * t, 0.0, 0.2 * t]];
        let (mut ss, mut kk) = ([[0.0; 6]; 2], [[[0.0; 6]; 6]; 2]);
        b.integrate(&e, &mut ss, Some(&mut kk)).unwrap();
        b.update().unwrap();
        assert!(relative(&s[step - 1], ss.as_flattened()) <= TOL, "stress at step {step}");
        let flat: Vec<f64> = kk.iter().flat_map(|m| m.as_flattened().to_vec()).collect();
        assert!(relative(&k[step - 1], &flat) <= TOL, "tangent at step {step} (row-major)");
    }
    assert!(out.contains("update_after_revert 1"), "{out}");
    let committed: Vec<f64> = b.stresses().flatten().collect();
    assert!(out.contains("read_stress 0"));
    assert!(
        relative(&rows(&out, "C")[0], &committed) <= TOL,
        "the revert kept the committed stress"
    );
    let d: Vec<f64> = b.field(gma_batch::Field::DEta);
    assert_eq!(rows(&out, "F")[0], d);
    assert!(out.contains("read_wrong_len 1 len = 3: expected 2 values of energy"), "{out}");
    assert!(out.contains("read_unknown 1 name = \"D_etta\": expected"), "{out}");
    assert!(out.contains("not_a_deformation 1 strain[0]"), "{out}");
    assert!(out.contains("null_batch 1"), "{out}");
}
