//! A batch's committed state as bytes (checkpoint and restore, pickling): a JSON header with
//! the material and the sizes, then the committed strains, stresses, energies and
//! per-direction states as little-endian `f64`, so a restore is bit-exact.
//!
//! Layout: `GMABATCH`, the format version (`u32` LE), the header length (`u64` LE), the
//! header (JSON: `spec`, `n_points`, `n_directions`), then `3n` strain, `3n` stress and `n`
//! energy values and `6 n m` state values (`tan_d_eta, one_minus_d_eta, kappa_tau,
//! one_minus_d_tau, lambda_t, lambda_c` per direction). A pending trial is not saved.

use gma_kinematics::Sym2;
use gma_law::PairState;
use serde::{Deserialize, Serialize};

use crate::batch::check_strain;
use crate::{Batch, BatchError, BatchMaterial, BatchSpec, strain_to_voigt};

const MAGIC: &[u8; 8] = b"GMABATCH";
const VERSION: u32 = 1;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Header {
    spec: BatchSpec,
    n_points: usize,
    n_directions: usize,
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

    fn sym2(&mut self) -> Result<Sym2, BatchError> {
        Ok(Sym2 { xx: self.f64()?, yy: self.f64()?, xy: self.f64()? })
    }
}

fn push_sym2(out: &mut Vec<u8>, s: &Sym2) {
    for v in [s.xx, s.yy, s.xy] {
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

impl Batch {
    /// The committed state as bytes (see the module docs for the layout); a pending trial is
    /// not included.
    pub fn save(&self) -> Vec<u8> {
        let header = Header {
            spec: self.material().spec().clone(),
            n_points: self.len(),
            n_directions: self.n_directions(),
        };
        let json = serde_json::to_vec(&header).expect("plain numbers and flags serialise");
        let (strain, stress, energy, states) = self.committed_parts();
        let mut out = Vec::with_capacity(20 + json.len() + 8 * (7 * self.len() + 6 * states.len()));
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&VERSION.to_le_bytes());
        out.extend_from_slice(&(json.len() as u64).to_le_bytes());
        out.extend_from_slice(&json);
        for s in strain {
            push_sym2(&mut out, s);
        }
        for s in stress {
            push_sym2(&mut out, s);
        }
        for e in energy {
            out.extend_from_slice(&e.to_le_bytes());
        }
        for s in states {
            for v in [
                s.tan_d_eta,
                s.one_minus_d_eta,
                s.kappa_tau,
                s.one_minus_d_tau,
                s.lambda_t,
                s.lambda_c,
            ] {
                out.extend_from_slice(&v.to_le_bytes());
            }
        }
        out
    }

    /// A batch from bytes written by [`Batch::save`], with its own material (parallel over
    /// points).
    ///
    /// # Errors
    /// [`BatchError::Invalid`] for bytes that are not a batch state, are truncated, or hold
    /// values no run can produce (non-finite, negative plastic variables, …).
    pub fn from_bytes(bytes: &[u8]) -> Result<Self, BatchError> {
        let (header, body) = read_header(bytes)?;
        let material = BatchMaterial::new(header.spec.clone())?;
        let mut batch = Batch::new(material, header.n_points)?;
        batch.read_body(&header, body)?;
        Ok(batch)
    }

    /// Restores the committed state from bytes written by [`Batch::save`] for a batch of the
    /// same material and size; any pending trial is discarded.
    ///
    /// # Errors
    /// As [`Batch::from_bytes`], and [`BatchError::Invalid`] when the state is of another
    /// material or size. The batch is unchanged on error.
    pub fn load(&mut self, bytes: &[u8]) -> Result<(), BatchError> {
        let (header, body) = read_header(bytes)?;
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

    fn read_body(&mut self, header: &Header, body: &[u8]) -> Result<(), BatchError> {
        let (n, m) = (self.len(), self.n_directions());
        if header.n_directions != m {
            return Err(bad(format!(
                "{m} directions per point for N_θ = {} (it holds {})",
                header.spec.n_theta, header.n_directions
            )));
        }
        let expected = 8 * (7 * n + 6 * n * m);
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
            let g = r.sym2()?;
            check_strain(i, &strain_to_voigt(&g))?;
            strain.push(g);
        }
        let mut stress = Vec::with_capacity(n);
        for i in 0..n {
            let s = r.sym2()?;
            if !s.is_finite() {
                return Err(BatchError::invalid(
                    format!("stress[{i}]"),
                    format!("{s:?}"),
                    "finite",
                ));
            }
            stress.push(s);
        }
        let mut energy = Vec::with_capacity(n);
        for i in 0..n {
            let e = r.f64()?;
            if !(e.is_finite() && e >= 0.0) {
                return Err(BatchError::invalid(format!("energy[{i}]"), e, "a finite energy ≥ 0"));
            }
            energy.push(e);
        }
        let mut states = Vec::with_capacity(n * m);
        for k in 0..n * m {
            let s = PairState {
                tan_d_eta: r.f64()?,
                one_minus_d_eta: r.f64()?,
                kappa_tau: r.f64()?,
                one_minus_d_tau: r.f64()?,
                lambda_t: r.f64()?,
                lambda_c: r.f64()?,
            };
            check_state(k / m, k % m, &s)?;
            states.push(s);
        }
        self.set_committed(strain, stress, energy, states);
        Ok(())
    }
}

fn read_header(bytes: &[u8]) -> Result<(Header, &[u8]), BatchError> {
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
    let header: Header = serde_json::from_slice(&bytes[20..20 + len])
        .map_err(|e| bad(format!("a valid header ({e})")))?;
    Ok((header, &bytes[20 + len..]))
}
