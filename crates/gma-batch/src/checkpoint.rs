//! A batch's committed state as bytes (checkpoint and restore, pickling): a JSON header with
//! the dimension, the material and the sizes, then the committed strains, stresses, energies,
//! dissipated energies and per-direction states as little-endian `f64`, so a restore is
//! bit-exact. Written once over the dimension.
//!
//! Layout: `GMABATCH`, the format version (`u32` LE), the header length (`u64` LE), the
//! header (JSON: `dimension`, `spec`, `n_points`, `n_directions`), then `c n` strain and
//! `c n` stress components (`c` = 3 in the plane, 6 in space, the crate's tensor order), `n`
//! energy and `n` dissipated-energy values, and `6 n m` state values (`tan_d_eta,
//! one_minus_d_eta, kappa_tau, one_minus_d_tau, lambda_t, lambda_c` per direction), or
//! `9 n m` with tangential plasticity (then `slip_1, slip_2, slip_length` too; the spec's
//! effects say which). A pending trial is not saved. Version 1 (2D, before the dissipated energy) is refused.

use gma_homogenizer::{StateKind, States};
use gma_homogenizer::{Tensor, TensorOf};
use gma_law::PairState;
use serde::{Deserialize, Serialize};

use crate::batch::{CommittedOwned, check_strain};
use crate::dimension::tensor_to_voigt;
use crate::{Batch, BatchError, BatchGrid, BatchMaterial};

const MAGIC: &[u8; 8] = b"GMABATCH";
const VERSION: u32 = 2;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header<S> {
    dimension: usize,
    spec: S,
    n_points: usize,
    n_directions: usize,
}

/// The header's dimension alone, read before its spec.
#[derive(Deserialize)]
struct DimensionOnly {
    dimension: usize,
}

fn bad(expected: impl Into<String>) -> BatchError {
    BatchError::invalid("state", "the bytes given", expected)
}

/// Reads `f64`s from a byte slice, front to back.
struct Reader<'a> {
    bytes: &'a [u8],
}

impl Reader<'_> {
    fn take(&mut self, n: usize) -> Result<&[u8], BatchError> {
        if self.bytes.len() < n {
            return Err(bad("a complete batch state (the data is truncated)"));
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }

    fn f64(&mut self) -> Result<f64, BatchError> {
        let b = self.take(8)?;
        Ok(f64::from_le_bytes(b.try_into().map_err(|_| bad("8-byte values"))?))
    }

    fn tensor<T: Tensor>(&mut self) -> Result<T, BatchError> {
        let mut c = T::default().components();
        for v in c.as_mut() {
            *v = self.f64()?;
        }
        Ok(T::from_components(c))
    }
}

fn push_tensor<T: Tensor>(out: &mut Vec<u8>, s: &T) {
    for v in s.components().as_ref() {
        out.extend_from_slice(&v.to_le_bytes());
    }
}

fn check_state(point: usize, direction: usize, s: &PairState) -> Result<(), BatchError> {
    let ok = s.is_finite()
        && s.tan_d_eta >= 0.0
        && s.one_minus_d_eta > 0.0
        && s.one_minus_d_eta <= 1.0
        && s.kappa_tau >= 0.0
        && s.one_minus_d_tau > 0.0
        && s.one_minus_d_tau <= 1.0
        && s.lambda_t >= 0.0
        && s.lambda_c >= 0.0;
    if ok {
        Ok(())
    } else {
        Err(BatchError::invalid(
            format!("state of point {point}, direction {direction}"),
            format!("{s:?}"),
            "finite internal variables with D in [0, 1) and λ ≥ 0",
        ))
    }
}

/// The dimension (2 or 3) of the batch whose state `bytes` are, so that a front end knows
/// which material to restore it with.
///
/// # Errors
/// [`BatchError::Invalid`] for bytes that are not a batch state of this format version.
pub fn state_dimension(bytes: &[u8]) -> Result<usize, BatchError> {
    let (json, _) = split(bytes)?;
    let d: DimensionOnly =
        serde_json::from_slice(json).map_err(|e| bad(format!("a valid header ({e})")))?;
    Ok(d.dimension)
}

impl<G: BatchGrid> Batch<G> {
    /// The committed state as bytes (see the module docs for the layout); a pending trial is
    /// not included.
    pub fn save(&self) -> Vec<u8> {
        let header = Header {
            dimension: G::DIMENSION,
            spec: self.material().spec().clone(),
            n_points: self.len(),
            n_directions: self.n_directions(),
        };
        let json = serde_json::to_vec(&header).expect("plain numbers and flags serialise");
        let c = self.committed_parts();
        let k = TensorOf::<G>::default().components().as_ref().len();
        let values = c.states.to_values();
        let mut out =
            Vec::with_capacity(20 + json.len() + 8 * ((2 * k + 2) * self.len()) + 8 * values.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        for s in c.strain.iter().chain(c.stress) {
            push_tensor(&mut out, s);
        }
        for e in c.energy.iter().chain(c.dissipated) {
            out.extend_from_slice(&e.to_le_bytes());
        }
        for v in values {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// A batch of this dimension from bytes written by [`Batch::save`], with its own material
    /// (parallel over points); [`Batch::from_bytes`] in the plane.
    ///
    /// # Errors
    /// [`BatchError::Invalid`] for bytes that are not a batch state of this dimension, are
    /// truncated, or hold values no run can produce (non-finite, negative plastic variables,
    /// a negative dissipated energy, …).
    pub fn restore(bytes: &[u8]) -> Result<Self, BatchError> {
        let (header, body) = read_header::<G>(bytes)?;
        let material = BatchMaterial::<G>::from_spec(header.spec.clone())?;
        let mut batch = Batch::new(material, header.n_points)?;
        batch.read_body(&header, body)?;
        Ok(batch)
    }

    /// Restores the committed state from bytes written by [`Batch::save`] for a batch of the
    /// same material and size; any pending trial is discarded.
    ///
    /// # Errors
    /// As [`Batch::restore`], and [`BatchError::Invalid`] when the state is of another
    /// material or size. The batch is unchanged on error.
    pub fn load(&mut self, bytes: &[u8]) -> Result<(), BatchError> {
        let (header, body) = read_header::<G>(bytes)?;
        if &header.spec != self.material().spec() {
            return Err(bad(format!(
                "the state of a batch of this material ({:?}), not of {:?}",
                self.material().spec(),
                header.spec
            )));
        }
        if header.n_points != self.len() {
            return Err(bad(format!(
                "the state of {} points, as this batch has (it holds {})",
                self.len(),
                header.n_points
            )));
        }
        self.read_body(&header, body)
    }

    fn read_body(&mut self, header: &Header<G::Spec>, body: &[u8]) -> Result<(), BatchError> {
        let (n, m) = (self.len(), self.n_directions());
        if header.n_directions != m {
            return Err(bad(format!(
                "{m} directions per point for this material's grid (it holds {})",
                header.n_directions
            )));
        }
        let k = TensorOf::<G>::default().components().as_ref().len();
        let kind = self.material().material().state_kind();
        let per = kind.values();
        let expected = 8 * ((2 * k + 2) * n + per * n * m);
        if body.len() != expected {
            return Err(bad(format!(
                "{expected} bytes of values after the header for {n} points of {m} directions \
                 (it has {})",
                body.len()
            )));
        }
        let mut r = Reader { bytes: body };
        let mut strain = Vec::with_capacity(n);
        for i in 0..n {
            let g: TensorOf<G> = r.tensor()?;
            check_strain::<G>(i, &tensor_to_voigt::<G>(&g))?;
            strain.push(g);
        }
        let mut stress = Vec::with_capacity(n);
        for i in 0..n {
            let s: TensorOf<G> = r.tensor()?;
            if !s.finite() {
                return Err(BatchError::invalid(
                    format!("stress[{i}]"),
                    format!("{s:?}"),
                    "finite",
                ));
            }
            stress.push(s);
        }
        let mut energies = [Vec::with_capacity(n), Vec::with_capacity(n)];
        for (name, values) in ["energy", "dissipated"].into_iter().zip(&mut energies) {
            for i in 0..n {
                let e = r.f64()?;
                if !(e.is_finite() && e >= 0.0) {
                    return Err(BatchError::invalid(
                        format!("{name}[{i}]"),
                        e,
                        "a finite energy ≥ 0",
                    ));
                }
                values.push(e);
            }
        }
        let [energy, dissipated] = energies;
        let mut values = Vec::with_capacity(per * n * m);
        for _ in 0..per * n * m {
            values.push(r.f64()?);
        }
        let states = States::from_values(kind, &values);
        for j in 0..n * m {
            check_state(j / m, j % m, states.pair(j))?;
            if kind == StateKind::Sliding {
                let slip = &values[j * per + 6..(j + 1) * per];
                if !(slip.iter().all(|v| v.is_finite()) && slip[2] >= 0.0) {
                    return Err(BatchError::invalid(
                        format!("state of point {}, direction {}", j / m, j % m),
                        format!("slip {slip:?}"),
                        "a finite slip (m) and a slip length ≥ 0",
                    ));
                }
            }
        }
        self.set_committed(CommittedOwned { strain, stress, energy, dissipated, states });
        Ok(())
    }
}

impl Batch {
    /// A plane batch from bytes written by [`Batch::save`] ([`Batch::restore`]).
    ///
    /// # Errors
    /// As [`Batch::restore`].
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, BatchError> {
        Self::restore(bytes)
    }
}

/// The header's JSON and the body.
fn split(bytes: &[u8]) -> Result<(&[u8], &[u8]), BatchError> {
    if bytes.len() < 20 || &bytes[..8] != MAGIC {
        return Err(bad("bytes written by Batch.save_state() (they start with GMABATCH)"));
    }
    let version = u32::from_le_bytes(bytes[8..12].try_into().map_err(|_| bad("a version"))?);
    if version != VERSION {
        return Err(bad(format!("format version {VERSION} (these bytes are version {version})")));
    }
    let len = u64::from_le_bytes(bytes[12..20].try_into().map_err(|_| bad("a length"))?);
    let len = usize::try_from(len).map_err(|_| bad("a header length that fits in memory"))?;
    if bytes.len() - 20 < len {
        return Err(bad("a complete header (the data is truncated)"));
    }
    Ok((&bytes[20..20 + len], &bytes[20 + len..]))
}

fn read_header<G: BatchGrid>(bytes: &[u8]) -> Result<(Header<G::Spec>, &[u8]), BatchError> {
    let dimension = state_dimension(bytes)?;
    if dimension != G::DIMENSION {
        return Err(bad(format!(
            "the state of a {}D batch (these bytes are of a {dimension}D batch)",
            G::DIMENSION
        )));
    }
    let (json, body) = split(bytes)?;
    let header: Header<G::Spec> =
        serde_json::from_slice(json).map_err(|e| bad(format!("a valid header ({e})")))?;
    Ok((header, body))
}
