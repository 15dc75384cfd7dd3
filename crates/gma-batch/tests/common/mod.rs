//! What the batch's tests share, over the dimension: integrating, driving points along
//! straight strain paths, the tangent against central differences, and an oedometric scene.
#![allow(dead_code)]

use gma_batch::{Batch, BatchError, BatchGrid};
use gma_homogenizer::{Tensor, TensorOf};

/// A load to 22.5 MPa, an unloading to S22 = 0 and a reload to G = 0.08 at N_θ = 64.
pub const OEDO_SCENE: &str = r#"
name = "oedo"
[material]
preset = "toyoura"
[grid]
n_theta = 64
[[stage]]
kind = "load"
until = { sigma22_mpa = 22.5 }
max_step = 2e-3
[[stage]]
kind = "unload"
until = { s22 = 0.0 }
max_step = 2e-3
[[stage]]
kind = "load"
until = { strain = 0.08 }
max_step = 2e-3
"#;

/// Stresses and tangents of `N` Voigt components.
pub type Integrated<const N: usize> = (Vec<[f64; N]>, Vec<[[f64; N]; N]>);

/// Integrates and returns stress and tangent.
pub fn integrate<G, const N: usize>(
    b: &mut Batch<G>,
    strain: &[[f64; N]],
) -> Result<Integrated<N>, BatchError>
where
    G: BatchGrid,
    TensorOf<G>: Tensor<Components = [f64; N], Tangent = [[f64; N]; N]>,
{
    let mut s = vec![[0.0; N]; b.len()];
    let mut k = vec![[[0.0; N]; N]; b.len()];
    b.integrate(strain, &mut s, Some(&mut k))?;
    Ok((s, k))
}

/// Drives every point along its own straight path from the committed strain to `end` in
/// `steps` committed steps.
pub fn drive<G, const N: usize>(b: &mut Batch<G>, end: &[[f64; N]], steps: usize)
where
    G: BatchGrid,
    TensorOf<G>: Tensor<Components = [f64; N], Tangent = [[f64; N]; N]>,
{
    let start: Vec<[f64; N]> = b.strains().collect();
    for k in 1..=steps {
        let t = k as f64 / steps as f64;
        let e: Vec<[f64; N]> = start
            .iter()
            .zip(end)
            .map(|(a, z)| std::array::from_fn(|i| a[i] + t * (z[i] - a[i])))
            .collect();
        integrate(b, &e).unwrap();
        b.update().unwrap();
    }
}

/// The consistent tangent of a one-point batch against central differences of the stress
/// from the same committed state, column by column in Voigt order.
pub fn check_tangent<G, const N: usize>(name: &str, b: &mut Batch<G>, e: [f64; N])
where
    G: BatchGrid,
    TensorOf<G>: Tensor<Components = [f64; N], Tangent = [[f64; N]; N]>,
{
    let (_, k) = integrate(b, &[e]).unwrap();
    let k = k[0];
    let scale = k.iter().flatten().fold(0.0_f64, |a, v| a.max(v.abs()));
    for j in 0..N {
        let h = 1e-7;
        let (mut ep, mut em) = (e, e);
        ep[j] += h;
        em[j] -= h;
        let (sp, _) = integrate(b, &[ep]).unwrap();
        let (sm, _) = integrate(b, &[em]).unwrap();
        for i in 0..N {
            let fd = (sp[0][i] - sm[0][i]) / (2.0 * h);
            assert!(
                (fd - k[i][j]).abs() <= 1e-5 * scale,
                "{name}: K[{i}][{j}] = {:e}, central difference {fd:e} (scale {scale:e})",
                k[i][j]
            );
        }
    }
    b.revert();
}
