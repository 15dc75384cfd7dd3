//! Tests of the kinematics against hand values, identities and objectivity.

use gma_kinematics::{KinematicsError, Mat2, Oedometer, Sym2, UnitDirection};
use proptest::prelude::*;

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

#[test]
fn oedometer_hand_values() {
    // S = 0.1 m, ū = −0.01 m: ū/S = −0.1, G22 = −0.1 + 0.005 = −0.095, G = 0.095.
    let map = Oedometer::new(0.1).unwrap();
    let st = map.at_piston(-0.01).unwrap();
    assert!(close(st.vertical_strain, 0.095, 1e-15));
    assert!(close(st.strain.yy, -0.095, 1e-15));
    assert_eq!(st.strain.xx, 0.0);
    assert_eq!(st.strain.xy, 0.0);
    // And back.
    let back = map.at_vertical_strain(0.095).unwrap();
    assert!(close(back.ubar, -0.01, 1e-14));
    // The Green strain of F = diag(1, 0.9) is the same tensor.
    let g = st.deformation_gradient().green_strain().unwrap();
    assert!(close(g.yy, -0.095, 1e-15) && g.xx == 0.0 && g.xy == 0.0);
}

#[test]
fn oedometer_rejects_non_deformations() {
    let map = Oedometer::new(0.1).unwrap();
    assert_eq!(
        map.at_vertical_strain(0.5),
        Err(KinematicsError::VerticalStrainOutOfRange { value: 0.5 })
    );
    assert!(matches!(map.at_vertical_strain(f64::NAN), Err(KinematicsError::NotFinite { .. })));
    assert!(matches!(map.at_piston(-0.1), Err(KinematicsError::NonPositiveJacobian { .. })));
    assert!(matches!(Oedometer::new(-1.0), Err(KinematicsError::InvalidSide { .. })));
    assert!(matches!(
        Mat2::diag(1.0, -0.5).green_strain(),
        Err(KinematicsError::NonPositiveJacobian { .. })
    ));
}

#[test]
fn small_strain_keeps_relative_accuracy() {
    // For G = 1e-12 the map ū/S = −G − G²/2 − … must not be lost to cancellation.
    let map = Oedometer::new(0.1).unwrap();
    let st = map.at_vertical_strain(1e-12).unwrap();
    assert!(close(st.ubar_over_side, -1e-12, 1e-11));
    let back = map.at_piston(st.ubar).unwrap();
    assert!(close(back.vertical_strain, 1e-12, 1e-12));
}

#[test]
fn pair_displacements_of_the_oedometer_by_hand() {
    // G = diag(0, −g), L = 0.01: u_η = −L g sin²θ; |Gc|² = g² sin²θ, so
    // u_τ² = 4L²(g² sin²θ − g² sin⁴θ) = 4L² g² sin²θ cos²θ.
    let (g, l) = (0.05, 0.01);
    let strain = Sym2::new(0.0, -g, 0.0);
    for theta in [0.0, 0.3, std::f64::consts::FRAC_PI_4, 1.2, std::f64::consts::FRAC_PI_2, 2.5] {
        let d = UnitDirection::new(theta);
        let (u_eta, u_tau_sq) = d.pair_displacements(&strain, l);
        let (s, c) = f64::sin_cos(theta);
        assert!(close(u_eta, -l * g * s * s, 1e-15), "u_eta at {theta}");
        assert!(close(u_tau_sq, 4.0 * l * l * g * g * s * s * c * c, 1e-14), "u_tau² at {theta}");
    }
    // At 45°: u_η = −L g / 2 = −2.5e-4 m, u_τ = 2 L g / 2 = 5e-4 m.
    let (u_eta, u_tau_sq) =
        UnitDirection::new(std::f64::consts::FRAC_PI_4).pair_displacements(&strain, l);
    assert!(close(u_eta, -2.5e-4, 1e-14));
    assert!(close(u_tau_sq.sqrt(), 5e-4, 1e-14));
}

fn strain_strategy() -> impl Strategy<Value = Sym2> {
    (-0.4..0.4f64, -0.4..0.4f64, -0.3..0.3f64).prop_map(|(a, b, c)| Sym2::new(a, b, c))
}

proptest! {
    #[test]
    fn tangential_displacement_is_never_negative(g in strain_strategy(), theta in 0.0..7.0f64) {
        let (_, u_tau_sq) = UnitDirection::new(theta).pair_displacements(&g, 0.01);
        prop_assert!(u_tau_sq >= 0.0);
        // It equals the textbook form 4L²(|Gc|² − (cᵀGc)²) up to round-off.
        let d = UnitDirection::new(theta);
        let gc = d.apply(&g);
        let q = d.normal_strain(&g);
        let textbook = 4e-4 * (gc[0] * gc[0] + gc[1] * gc[1] - q * q);
        prop_assert!((u_tau_sq - textbook).abs() <= 1e-15 * 4e-4 * (1.0 + gc[0].abs() + gc[1].abs()).powi(2));
    }

    #[test]
    fn green_strain_is_objective(
        a11 in 0.5..1.5f64, a12 in -0.3..0.3f64, a21 in -0.3..0.3f64, a22 in 0.5..1.5f64,
        angle in -3.2..3.2f64,
    ) {
        let f = Mat2 { a11, a12, a21, a22 };
        let g = f.green_strain().unwrap();
        let g_rotated = Mat2::rotation(angle).mul(&f).green_strain().unwrap();
        prop_assert!((g.xx - g_rotated.xx).abs() < 1e-14);
        prop_assert!((g.yy - g_rotated.yy).abs() < 1e-14);
        prop_assert!((g.xy - g_rotated.xy).abs() < 1e-14);
    }

    #[test]
    fn oedometer_round_trip(g in -2.0..0.499f64) {
        let map = Oedometer::new(0.1).unwrap();
        let st = map.at_vertical_strain(g).unwrap();
        let back = map.at_piston(st.ubar).unwrap();
        prop_assert!((back.vertical_strain - g).abs() <= 1e-14 * (1.0 + g.abs()));
        let f = st.deformation_gradient().green_strain().unwrap();
        prop_assert!((f.yy + g).abs() <= 1e-14 * (1.0 + g.abs()));
    }
}

/// 3D (`docs/model.md` §10.1): the pair displacements through the cross product equal the
/// defining expression `4L²(|Gn|² − (nᵀGn)²)`, reduce to the plane's on `n3 = 0`, and the
/// Green strain of a rotation is zero while a rotated strain keeps `u_τ²` of the rotated
/// direction.
#[test]
fn three_dimensional_projections_agree_with_their_definitions_and_with_the_plane() {
    use gma_kinematics::{Mat3, Sym3, UnitVector};
    let l = 0.01;
    let g = Sym3::new([-0.013, 0.004, -0.041, 0.0027, -0.0011, 0.0033]);
    for (i, angles) in [(0.3f64, 1.1f64), (2.0, 0.2), (-1.3, 2.9), (0.0, 0.5)].iter().enumerate() {
        let (theta, phi) = *angles;
        let n = UnitVector::new([phi.sin() * theta.cos(), phi.sin() * theta.sin(), phi.cos()]);
        let gn = n.apply(&g);
        let q = n.normal_strain(&g);
        let defining = 4.0 * l * l * (gn.iter().map(|v| v * v).sum::<f64>() - q * q);
        let (u_eta, u_tau_sq) = n.pair_displacements(&g, l);
        assert!((u_eta - l * q).abs() <= 1e-18, "case {i}");
        assert!((u_tau_sq - defining).abs() <= 1e-12 * defining.abs(), "case {i}");
        // Objectivity of the projections: (R n, R G Rᵀ) has the same (u_η, u_τ²).
        let r = Mat3::rotation([0.6, 0.0, 0.8], 0.7 + i as f64);
        let rn = UnitVector::new(r.apply(n.components()));
        let (a, b) = rn.pair_displacements(&g.transform(&r), l);
        assert!((a - u_eta).abs() <= 1e-15 * u_eta.abs().max(1e-12), "case {i}");
        assert!((b - u_tau_sq).abs() <= 1e-12 * u_tau_sq, "case {i}");
    }
    // On the plane n3 = 0 with G13 = G23 = 0, the plane's numbers.
    let g2 = gma_kinematics::Sym2::new(g.xx, g.yy, g.xy);
    let plane = Sym3::new([g.xx, g.yy, g.zz, g.xy, 0.0, 0.0]);
    for theta in [0.0, 0.4, 1.9, 3.3] {
        let c = gma_kinematics::UnitDirection::new(theta);
        let n = UnitVector::new([c.c1, c.c2, 0.0]);
        let (a2, b2) = c.pair_displacements(&g2, l);
        let (a3, b3) = n.pair_displacements(&plane, l);
        assert_eq!(a2.to_bits(), a3.to_bits(), "θ = {theta}");
        assert!((b2 - b3).abs() <= 1e-15 * b2, "θ = {theta}: {b2:e} vs {b3:e}");
    }
    // The Green strain of a rotation vanishes; that of a stretch is ½(λ² − 1).
    let r = Mat3::rotation([0.0, 0.6, 0.8], 1.2);
    assert!(r.green_strain().unwrap().components().iter().all(|v| v.abs() < 1e-15));
    let s = Mat3::diag(1.0, 0.9, 1.2).green_strain().unwrap();
    assert!((s.yy - 0.5 * (0.81 - 1.0)).abs() < 1e-16 && (s.zz - 0.5 * (1.44 - 1.0)).abs() < 1e-15);
    assert!(Mat3::diag(1.0, -0.9, 1.0).green_strain().is_err());
    assert!(Sym3::new([0.0, 0.0, -0.49, 0.0, 0.0, 0.0]).is_deformation());
    assert!(!Sym3::new([0.0, 0.0, -0.5, 0.0, 0.0, 0.0]).is_deformation());
}
