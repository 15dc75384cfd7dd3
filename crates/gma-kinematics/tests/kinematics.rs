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
