//! Quadrature over the unit sphere of grain-pair directions: Lebedev rules, a Gauss–Legendre ×
//! uniform-azimuth product rule and user-given sets, with their exact symmetry reductions
//! (`docs/sphere.md`).
//!
//! A [`SphereGrid`] holds the nodes `n_j` and weights `w_j` (`dΩ`, no `1/4π`: a full rule's
//! weights sum to 4π) of a rule `Σ_j w_j f(n_j) ≈ ∫ f dΩ`, possibly reduced by a symmetry of
//! the integrand ([`SphereReduction`]): the computed nodes then stand for whole orbits of the
//! full rule and carry the orbit's total weight.
//!
//! # Why the reductions are exact
//!
//! Let `P` be a sign flip `diag(s1, s2, s3)`, `s_i = ±1`, and `f` an integrand with
//! `f(P n) = f(n)` for every node. If the rule is invariant under `P` (each node `n_k` has
//! its image `P n_k` among the nodes, with the same weight), the nodes fall into orbits
//! `{P n_k}` of equal weight, and `Σ_k w_k f(n_k) = Σ_orbits (Σ_{k ∈ orbit} w_k) f(rep)`
//! for any representative `rep` of each orbit: the reduced rule gives the full rule's sum,
//! up to the round-off of adding in another order.
//!
//! * [`SphereReduction::Antipodal`], `P = −I`: `n` and `−n` are the same grain pair. The
//!   pair's inputs `u_η = L nᵀGn` and `u_τ² = 4L²(|Gn|² − (nᵀGn)²)` are even in `n`, and so
//!   is its stress contribution (built from `n ⊗ n` and `n ⊗ Gn`): every integrand of the
//!   model is antipodally even, for every loading. Exact always.
//! * [`SphereReduction::Octant`], all eight `P`: when `G` stays diagonal along the whole path
//!   (principal axes on the coordinate axes: oedometric, isotropic, triaxial) `PGP = G`, so
//!   `(Pn)ᵀG(Pn) = nᵀGn` and `|G P n| = |P G n| = |Gn|`. Direction `Pn` sees the inputs of `n`
//!   at every step; if the initial state is the same for every direction (isotropic), the
//!   law is deterministic and both histories are the same. A stress or tangent component
//!   whose per-direction integrand is even in every coordinate (`S11`, `S22`, `S33`, the
//!   energy, `∂S_ii/∂G_jj`, `∂S_ij/∂G_ij`) is then a function of `(n1², n2², n3²)` and the
//!   reduced rule gives the full rule's value; a component odd in some coordinate
//!   (`S12`, `S13`, `S23`, …) changes sign under that flip and sums to exactly zero over the
//!   full rule, so the consumer sets it to zero instead of summing it. Not exact for a shear
//!   strain or an anisotropic initial state.
//!
//! A rule or given set that is not invariant under the flips a reduction needs (to 1e-12 in
//! direction and, relatively, in weight) is refused.

use std::collections::HashMap;
use std::fmt;
use std::sync::OnceLock;

use serde::{Deserialize, Serialize};

/// How far a direction's norm may differ from 1, and how far a flipped node may lie from its
/// image (max-norm), or its weight from the image's weight (relative).
pub const SPHERE_TOLERANCE: f64 = 1e-12;

/// The largest product rule offered, in nodes (`polar × azimuthal`).
pub const MAX_PRODUCT_NODES: usize = 1 << 24;

/// The most Gauss–Legendre nodes a product rule may have (degree 8191; Newton on the
/// recurrence costs `O(polar²)`).
pub const MAX_PRODUCT_POLAR: usize = 4096;

/// One node: a unit direction and its weight (weights of a full rule sum to 4π: `dΩ`, no
/// `1/4π`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SphereNode {
    /// The unit direction `n`.
    pub n: [f64; 3],
    /// The weight, including the multiplicity of a reduction.
    pub weight: f64,
}

/// Which exact symmetry of the directional sum a sphere grid uses (see the module
/// documentation for the proofs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SphereReduction {
    /// Every node of the rule.
    Full,
    /// `n` and `−n` are the same pair: one node per antipodal pair (in the closed upper
    /// hemisphere), weight doubled. Exact for every loading.
    Antipodal,
    /// One node per orbit of the eight sign flips `(±n1, ±n2, ±n3)`, in the closed positive
    /// octant, with the orbit's total weight. Exact while `G` stays diagonal and the initial
    /// state is isotropic, for the components even in every coordinate (the others vanish).
    Octant,
}

/// Which rule a sphere grid is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum SphereRule {
    /// A Lebedev rule from SciPy's tables (`docs/sphere.md`).
    Lebedev {
        /// Its number of points.
        points: usize,
    },
    /// Gauss–Legendre in `cos θ` × the uniform rule in the azimuth `φ`.
    Product {
        /// Gauss–Legendre nodes in `cos θ`.
        polar: usize,
        /// Uniform azimuths `φ_k = 2πk/azimuthal`.
        azimuthal: usize,
    },
    /// A user-given set of directions and weights.
    Given,
}

/// Where a bad node is: a line of a node file (1-based) or an index of a node list (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum NodeAt {
    /// Line of the text given to [`SphereGrid::parse_nodes`], counted from 1.
    Line(usize),
    /// Index into the list given to [`SphereGrid::from_nodes`], counted from 0.
    Node(usize),
}

impl fmt::Display for NodeAt {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Line(l) => write!(f, "line {l}"),
            Self::Node(i) => write!(f, "node {i}"),
        }
    }
}

/// Errors in building a sphere grid or reading a node file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SphereGridError {
    /// No Lebedev rule has that many points.
    #[error(
        "lebedev points = {points}: no Lebedev rule of that size; expected an offered size, \
         nearest {}; offered: {}",
        nearest(*.below, *.above),
        offered()
    )]
    UnknownLebedevSize {
        /// The requested size.
        points: usize,
        /// The largest offered size below it.
        below: Option<usize>,
        /// The smallest offered size above it.
        above: Option<usize>,
    },
    /// SciPy has that rule, but some of its weights are negative.
    #[error(
        "lebedev points = {points}: the rule of that size (degree {degree}) has {negative} \
         negative weights and is not offered; expected an offered size, nearest {}",
        nearest(*.below, *.above)
    )]
    NegativeLebedevWeights {
        /// The requested size.
        points: usize,
        /// The rule's degree.
        degree: usize,
        /// How many of its weights are negative.
        negative: usize,
        /// The largest offered size below it.
        below: Option<usize>,
        /// The smallest offered size above it.
        above: Option<usize>,
    },
    /// A product rule count is zero.
    #[error("product rule {field} = 0: expected at least 1")]
    ProductZero {
        /// `polar` or `azimuthal`.
        field: &'static str,
    },
    /// Too many Gauss–Legendre nodes.
    #[error("product rule polar = {polar}: expected at most {max}", max = MAX_PRODUCT_POLAR)]
    ProductPolarTooLarge {
        /// Gauss–Legendre nodes.
        polar: usize,
    },
    /// A product rule is too large.
    #[error(
        "product rule polar × azimuthal = {polar} × {azimuthal}: expected at most \
         {max} nodes",
        max = MAX_PRODUCT_NODES
    )]
    ProductTooLarge {
        /// Gauss–Legendre nodes.
        polar: usize,
        /// Azimuths.
        azimuthal: usize,
    },
    /// An odd number of azimuths does not allow the reduction.
    #[error(
        "product rule azimuthal = {azimuthal} is odd: the {reduction:?} reduction needs an even \
         count (the azimuths must map onto themselves under φ → φ + π and φ → π − φ)"
    )]
    OddAzimuthal {
        /// The count.
        azimuthal: usize,
        /// The requested reduction.
        reduction: SphereReduction,
    },
    /// A set without nodes.
    #[error("the direction set has no node: expected at least one `n1 n2 n3 weight`")]
    Empty,
    /// A line of a node file without four fields.
    #[error("line {line}: {found} fields: expected 4 (n1 n2 n3 weight)")]
    Fields {
        /// The line, from 1.
        line: usize,
        /// How many fields it has.
        found: usize,
    },
    /// A field that is not a number.
    #[error("line {line}: {field} = {text:?} is not a number")]
    Number {
        /// The line, from 1.
        line: usize,
        /// `n1`, `n2`, `n3` or `weight`.
        field: &'static str,
        /// The text found.
        text: String,
    },
    /// A direction that is not a unit vector.
    #[error(
        "{at}: direction {n:?} has norm {norm}: expected a unit vector (|n| = 1 to within \
         {tol:e}; directions are not normalised for you)",
        tol = SPHERE_TOLERANCE
    )]
    NotUnit {
        /// Where.
        at: NodeAt,
        /// The direction.
        n: [f64; 3],
        /// Its norm.
        norm: f64,
    },
    /// A weight that is not finite and positive.
    #[error("{at}: weight = {weight}: expected a finite positive number")]
    Weight {
        /// Where.
        at: NodeAt,
        /// The weight.
        weight: f64,
    },
    /// Two nodes with the same direction.
    #[error(
        "{first} and {second} have the same direction {n:?} (to {tol:e}): expected \
         distinct directions (merge them into one node with the summed weight)",
        tol = SPHERE_TOLERANCE
    )]
    Duplicate {
        /// The first node.
        first: NodeAt,
        /// The second node.
        second: NodeAt,
        /// The direction.
        n: [f64; 3],
    },
    /// A node whose flipped image is not in the set.
    #[error(
        "the {reduction:?} reduction needs a set invariant under n → {}: node {node} \
         (n = {n:?}) has no image in the set to {tol:e}",
        flip_text(*.flip),
        tol = SPHERE_TOLERANCE
    )]
    NotInvariant {
        /// The requested reduction.
        reduction: SphereReduction,
        /// The full node, from 0.
        node: usize,
        /// Its direction.
        n: [f64; 3],
        /// The sign flip.
        flip: [i8; 3],
    },
    /// A node whose image has another weight.
    #[error(
        "the {reduction:?} reduction needs a set invariant under n → {}: node {node} has \
         weight {weight} but its image, node {image}, has {image_weight} (expected equal to \
         {tol:e} relative)",
        flip_text(*.flip),
        tol = SPHERE_TOLERANCE
    )]
    WeightNotInvariant {
        /// The requested reduction.
        reduction: SphereReduction,
        /// The full node, from 0.
        node: usize,
        /// The sign flip.
        flip: [i8; 3],
        /// Its weight.
        weight: f64,
        /// The image node, from 0.
        image: usize,
        /// The image's weight.
        image_weight: f64,
    },
    /// Two nodes that are images of each other only up to twice the tolerance.
    #[error(
        "the {reduction:?} reduction: node {node} is an image of node {other}'s orbit only to \
         about {tol:e}: expected exact images or clearly distinct directions",
        tol = SPHERE_TOLERANCE
    )]
    AmbiguousOrbit {
        /// The requested reduction.
        reduction: SphereReduction,
        /// The full node, from 0.
        node: usize,
        /// The first node of the other orbit.
        other: usize,
    },
    /// A serialized grid that lists nodes for a rule that computes its own.
    #[error("a {rule:?} grid lists nodes: expected nodes only for a given set")]
    UnexpectedNodes {
        /// The rule.
        rule: SphereRule,
    },
    /// An embedded Lebedev table that does not read (a corrupted build).
    #[error("the embedded Lebedev table of {points} points: {message}")]
    EmbeddedTable {
        /// Its size.
        points: usize,
        /// What is wrong.
        message: String,
    },
}

fn nearest(below: Option<usize>, above: Option<usize>) -> String {
    match (below, above) {
        (Some(b), Some(a)) => format!("{b} below and {a} above"),
        (Some(b), None) => format!("{b} below (none above)"),
        (None, Some(a)) => format!("{a} above (none below)"),
        (None, None) => "none".to_string(),
    }
}

fn offered() -> String {
    let sizes: Vec<String> = LEBEDEV.iter().map(|t| t.points.to_string()).collect();
    sizes.join(", ")
}

fn flip_text(flip: [i8; 3]) -> String {
    let c: Vec<String> =
        (0..3).map(|i| format!("{}n{}", if flip[i] < 0 { "−" } else { "" }, i + 1)).collect();
    format!("({})", c.join(", "))
}

/// One embedded Lebedev table.
struct LebedevTable {
    points: usize,
    degree: usize,
    text: &'static str,
}

macro_rules! lebedev_tables {
    ($(($points:literal, $degree:literal, $file:literal)),* $(,)?) => {
        /// The offered Lebedev rules (every weight positive), by size.
        const LEBEDEV: &[LebedevTable] = &[$(LebedevTable {
            points: $points,
            degree: $degree,
            text: include_str!(concat!("../data/lebedev/", $file)),
        }),*];
        /// Their sizes.
        const LEBEDEV_SIZES: &[usize] = &[$($points),*];
    };
}

lebedev_tables![
    (6, 3, "lebedev_0006.txt"),
    (14, 5, "lebedev_0014.txt"),
    (26, 7, "lebedev_0026.txt"),
    (38, 9, "lebedev_0038.txt"),
    (50, 11, "lebedev_0050.txt"),
    (86, 15, "lebedev_0086.txt"),
    (110, 17, "lebedev_0110.txt"),
    (146, 19, "lebedev_0146.txt"),
    (170, 21, "lebedev_0170.txt"),
    (194, 23, "lebedev_0194.txt"),
    (302, 29, "lebedev_0302.txt"),
    (350, 31, "lebedev_0350.txt"),
    (434, 35, "lebedev_0434.txt"),
    (590, 41, "lebedev_0590.txt"),
    (770, 47, "lebedev_0770.txt"),
    (974, 53, "lebedev_0974.txt"),
    (1202, 59, "lebedev_1202.txt"),
    (1454, 65, "lebedev_1454.txt"),
    (1730, 71, "lebedev_1730.txt"),
    (2030, 77, "lebedev_2030.txt"),
    (2354, 83, "lebedev_2354.txt"),
    (2702, 89, "lebedev_2702.txt"),
    (3074, 95, "lebedev_3074.txt"),
    (3470, 101, "lebedev_3470.txt"),
    (3890, 107, "lebedev_3890.txt"),
    (4334, 113, "lebedev_4334.txt"),
    (4802, 119, "lebedev_4802.txt"),
    (5294, 125, "lebedev_5294.txt"),
    (5810, 131, "lebedev_5810.txt"),
];

/// SciPy's rules with negative weights: `(points, degree, negative weights)`.
const REFUSED_LEBEDEV: &[(usize, usize, usize)] = &[(74, 13, 8), (230, 25, 6), (266, 27, 18)];

/// The parsed tables, each read once on first use.
static LEBEDEV_NODES: [OnceLock<Result<Vec<SphereNode>, SphereGridError>>; LEBEDEV_SIZES.len()] =
    [const { OnceLock::new() }; LEBEDEV_SIZES.len()];

fn lebedev_nodes(index: usize) -> Result<&'static [SphereNode], SphereGridError> {
    let table = &LEBEDEV[index];
    let parsed = LEBEDEV_NODES[index].get_or_init(|| {
        let nodes = SphereGrid::parse_nodes(table.text).map_err(|e| {
            SphereGridError::EmbeddedTable { points: table.points, message: e.to_string() }
        })?;
        if nodes.len() != table.points {
            return Err(SphereGridError::EmbeddedTable {
                points: table.points,
                message: format!("{} nodes", nodes.len()),
            });
        }
        Ok(nodes)
    });
    match parsed {
        Ok(nodes) => Ok(nodes),
        Err(e) => Err(e.clone()),
    }
}

/// The Gauss–Legendre rule of `p` nodes on `[−1, 1]` (empty for `p = 0`): nodes ascending and
/// weights. It
/// integrates polynomials of degree `2p − 1` exactly. Nodes are the roots of `P_p`, found by
/// Newton's method on the three-term recurrence from Tricomi's initial guesses; the rule is
/// made exactly symmetric (`t ↔ −t`, equal weights) by computing the positive half only.
pub fn gauss_legendre(p: usize) -> (Vec<f64>, Vec<f64>) {
    let mut t = vec![0.0; p];
    let mut w = vec![0.0; p];
    // P_p(x) and P_{p−1}(x) by (k+1) P_{k+1} = (2k+1) x P_k − k P_{k−1}.
    let legendre = |x: f64| {
        let (mut p0, mut p1) = (1.0, x);
        for k in 1..p {
            let k = k as f64;
            let p2 = ((2.0 * k + 1.0) * x * p1 - k * p0) / (k + 1.0);
            p0 = p1;
            p1 = p2;
        }
        (p1, p0)
    };
    let pf = p as f64;
    for i in 0..p / 2 {
        // The (i+1)-th largest root.
        let mut x = (std::f64::consts::PI * (i as f64 + 0.75) / (pf + 0.5)).cos();
        for _ in 0..30 {
            let (pp, pm) = legendre(x);
            // P'_p = p (x P_p − P_{p−1}) / (x² − 1).
            let dp = pf * (x * pp - pm) / ((x - 1.0) * (x + 1.0));
            let dx = pp / dp;
            x -= dx;
            if dx.abs() <= 4.0 * f64::EPSILON * x.abs() {
                break;
            }
        }
        let (pp, pm) = legendre(x);
        let dp = pf * (x * pp - pm) / ((x - 1.0) * (x + 1.0));
        let weight = 2.0 / ((1.0 - x) * (1.0 + x) * dp * dp);
        t[p - 1 - i] = x;
        t[i] = -x;
        w[p - 1 - i] = weight;
        w[i] = weight;
    }
    if p % 2 == 1 {
        // The middle root is 0: P'_p(0) = p P_{p−1}(0).
        let (_, pm) = legendre(0.0);
        let dp = pf * pm;
        t[p / 2] = 0.0;
        w[p / 2] = 2.0 / (dp * dp);
    }
    (t, w)
}

/// `(cos, sin)` of `2πm/n`, exactly mirrored between symmetric angles: the angle is reduced to
/// `[0, π/4]` by exact quarter turns and reflections before the one call to `sin_cos`.
fn unit_circle(m: usize, n: usize) -> (f64, f64) {
    // 2πm/n = q·π/2 + (π/2)(r/n), 0 ≤ r < n.
    let m4 = 4 * (m % n);
    let (q, r) = (m4 / n, m4 % n);
    // (π/2)(r/n) ≥ π/4 is π/2 minus (π/2)((n − r)/n).
    let (c, s) = if 2 * r > n {
        let (s, c) = (std::f64::consts::FRAC_PI_2 * (n - r) as f64 / n as f64).sin_cos();
        (s, c)
    } else if r == 0 {
        (1.0, 0.0)
    } else {
        let (s, c) = (std::f64::consts::FRAC_PI_2 * r as f64 / n as f64).sin_cos();
        (c, s)
    };
    match q {
        0 => (c, s),
        1 => (-s, c),
        2 => (-c, -s),
        _ => (s, -c),
    }
}

/// Nodes indexed by a grid of cells larger than the tolerance, to find a node near a point.
struct NodeIndex {
    cells: HashMap<[i64; 3], Vec<usize>>,
}

const CELL: f64 = 1e-9;

impl NodeIndex {
    fn cell(x: f64) -> i64 {
        (x / CELL).floor() as i64
    }

    fn new() -> Self {
        Self { cells: HashMap::new() }
    }

    fn insert(&mut self, n: [f64; 3], j: usize) {
        self.cells.entry(n.map(Self::cell)).or_default().push(j);
    }

    /// A node within the tolerance of `p` (max-norm), the nearest one if several.
    fn find(&self, nodes: &[SphereNode], p: [f64; 3]) -> Option<usize> {
        let lo = p.map(|x| Self::cell(x - SPHERE_TOLERANCE));
        let hi = p.map(|x| Self::cell(x + SPHERE_TOLERANCE));
        let mut best: Option<(f64, usize)> = None;
        for a in lo[0]..=hi[0] {
            for b in lo[1]..=hi[1] {
                for c in lo[2]..=hi[2] {
                    for &k in self.cells.get(&[a, b, c]).into_iter().flatten() {
                        let d = (0..3).map(|i| (nodes[k].n[i] - p[i]).abs()).fold(0.0, f64::max);
                        if d <= SPHERE_TOLERANCE && best.is_none_or(|(bd, _)| d < bd) {
                            best = Some((d, k));
                        }
                    }
                }
            }
        }
        best.map(|(_, k)| k)
    }
}

/// Checks one node's direction and weight.
fn check_node(node: &SphereNode, at: NodeAt) -> Result<(), SphereGridError> {
    let norm = node.n.iter().map(|x| x * x).sum::<f64>().sqrt();
    // (A NaN norm fails the test too.)
    let unit = (norm - 1.0).abs() <= SPHERE_TOLERANCE;
    if !unit {
        return Err(SphereGridError::NotUnit { at, n: node.n, norm });
    }
    if !(node.weight.is_finite() && node.weight > 0.0) {
        return Err(SphereGridError::Weight { at, weight: node.weight });
    }
    Ok(())
}

/// Checks every node and that no two share a direction.
fn check_nodes(nodes: &[SphereNode], at: impl Fn(usize) -> NodeAt) -> Result<(), SphereGridError> {
    if nodes.is_empty() {
        return Err(SphereGridError::Empty);
    }
    let mut index = NodeIndex::new();
    for (j, node) in nodes.iter().enumerate() {
        check_node(node, at(j))?;
        if let Some(k) = index.find(nodes, node.n) {
            return Err(SphereGridError::Duplicate { first: at(k), second: at(j), n: node.n });
        }
        index.insert(node.n, j);
    }
    Ok(())
}

/// Whether `n` is the representative of `{n, −n}`: the first of `n3, n2, n1` that is not
/// zero (to the tolerance) is positive.
fn upper(n: [f64; 3]) -> bool {
    for x in [n[2], n[1], n[0]] {
        if x.abs() > SPHERE_TOLERANCE {
            return x > 0.0;
        }
    }
    true
}

/// The representative nodes of a reduction and the map from full nodes to them.
fn reduce(
    full: &[SphereNode],
    reduction: SphereReduction,
) -> Result<(Vec<SphereNode>, Vec<usize>), SphereGridError> {
    let flips: &[[i8; 3]] = match reduction {
        SphereReduction::Full => {
            return Ok((full.to_vec(), (0..full.len()).collect()));
        }
        SphereReduction::Antipodal => &[[1, 1, 1], [-1, -1, -1]],
        SphereReduction::Octant => &[
            [1, 1, 1],
            [-1, 1, 1],
            [1, -1, 1],
            [1, 1, -1],
            [-1, -1, 1],
            [-1, 1, -1],
            [1, -1, -1],
            [-1, -1, -1],
        ],
    };
    let mut index = NodeIndex::new();
    for (j, node) in full.iter().enumerate() {
        index.insert(node.n, j);
    }
    let mut map = vec![usize::MAX; full.len()];
    let mut nodes = Vec::new();
    let mut orbit = Vec::with_capacity(flips.len());
    for j in 0..full.len() {
        if map[j] != usize::MAX {
            continue;
        }
        orbit.clear();
        let n = full[j].n;
        for &flip in flips {
            let image = [0, 1, 2].map(|i| f64::from(flip[i]) * n[i]);
            let Some(k) = index.find(full, image) else {
                return Err(SphereGridError::NotInvariant { reduction, node: j, n, flip });
            };
            let (w, wk) = (full[j].weight, full[k].weight);
            let equal = (w - wk).abs() <= SPHERE_TOLERANCE * w.max(wk);
            if !equal {
                return Err(SphereGridError::WeightNotInvariant {
                    reduction,
                    node: j,
                    flip,
                    weight: w,
                    image: k,
                    image_weight: wk,
                });
            }
            if map[k] != usize::MAX {
                let other = map.iter().position(|&m| m == map[k]).unwrap_or(k);
                return Err(SphereGridError::AmbiguousOrbit { reduction, node: j, other });
            }
            if !orbit.contains(&k) {
                orbit.push(k);
            }
        }
        let weight = orbit.iter().map(|&k| full[k].weight).sum();
        let rep = match reduction {
            SphereReduction::Octant => n.map(f64::abs),
            _ => {
                // The antipodal orbit is {j, its image}.
                let k = orbit.iter().copied().find(|&k| k != j).unwrap_or(j);
                if upper(n) { n } else { full[k].n }
            }
        };
        for &k in &orbit {
            map[k] = nodes.len();
        }
        nodes.push(SphereNode { n: rep, weight });
    }
    Ok((nodes, map))
}

/// A quadrature rule over the unit sphere, possibly reduced by symmetry (see the module
/// documentation and `docs/sphere.md`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "SphereGridSpec", into = "SphereGridSpec")]
pub struct SphereGrid {
    rule: SphereRule,
    reduction: SphereReduction,
    /// The computed nodes.
    nodes: Vec<SphereNode>,
    /// The unreduced rule.
    full: Vec<SphereNode>,
    /// Full node → computed node.
    map: Vec<usize>,
}

/// What a sphere grid serializes to: the rule, the reduction and, for a given set only, the
/// full nodes. Deserializing rebuilds (and so re-checks) the grid.
#[derive(Serialize, Deserialize)]
struct SphereGridSpec {
    rule: SphereRule,
    reduction: SphereReduction,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    nodes: Option<Vec<SphereNode>>,
}

impl TryFrom<SphereGridSpec> for SphereGrid {
    type Error = SphereGridError;

    fn try_from(spec: SphereGridSpec) -> Result<Self, Self::Error> {
        match (spec.rule, spec.nodes) {
            (SphereRule::Given, nodes) => {
                Self::from_nodes(nodes.unwrap_or_default(), spec.reduction)
            }
            (rule, Some(_)) => Err(SphereGridError::UnexpectedNodes { rule }),
            (SphereRule::Lebedev { points }, None) => Self::lebedev(points, spec.reduction),
            (SphereRule::Product { polar, azimuthal }, None) => {
                Self::product(polar, azimuthal, spec.reduction)
            }
        }
    }
}

impl From<SphereGrid> for SphereGridSpec {
    fn from(grid: SphereGrid) -> Self {
        let nodes = (grid.rule == SphereRule::Given).then_some(grid.full);
        Self { rule: grid.rule, reduction: grid.reduction, nodes }
    }
}

impl SphereGrid {
    fn build(
        rule: SphereRule,
        reduction: SphereReduction,
        full: Vec<SphereNode>,
    ) -> Result<Self, SphereGridError> {
        let (nodes, map) = reduce(&full, reduction)?;
        Ok(Self { rule, reduction, nodes, full, map })
    }

    /// The Lebedev rule of `points` points (one of [`SphereGrid::lebedev_sizes`]), its table
    /// read once per process.
    ///
    /// # Errors
    /// [`SphereGridError::UnknownLebedevSize`] or [`SphereGridError::NegativeLebedevWeights`]
    /// (naming the nearest offered sizes) for a size that is not offered.
    pub fn lebedev(points: usize, reduction: SphereReduction) -> Result<Self, SphereGridError> {
        let Some(index) = LEBEDEV_SIZES.iter().position(|&s| s == points) else {
            let below = LEBEDEV_SIZES.iter().copied().rev().find(|&s| s < points);
            let above = LEBEDEV_SIZES.iter().copied().find(|&s| s > points);
            return Err(match REFUSED_LEBEDEV.iter().find(|r| r.0 == points) {
                Some(&(_, degree, negative)) => SphereGridError::NegativeLebedevWeights {
                    points,
                    degree,
                    negative,
                    below,
                    above,
                },
                None => SphereGridError::UnknownLebedevSize { points, below, above },
            });
        };
        let full = lebedev_nodes(index)?.to_vec();
        Self::build(SphereRule::Lebedev { points }, reduction, full)
    }

    /// The product of the `polar`-point Gauss–Legendre rule in `t = cos θ` and the uniform
    /// rule of `azimuthal` points `φ_k = 2πk/azimuthal`: `n = (sin θ cos φ, sin θ sin φ, t)`,
    /// weight `a_i · 2π/azimuthal`. Exact to degree `min(2·polar − 1, azimuthal − 1)`.
    ///
    /// # Errors
    /// [`SphereGridError::ProductZero`] for a zero count,
    /// [`SphereGridError::ProductPolarTooLarge`] beyond [`MAX_PRODUCT_POLAR`] polar nodes,
    /// [`SphereGridError::ProductTooLarge`] beyond [`MAX_PRODUCT_NODES`] nodes and
    /// [`SphereGridError::OddAzimuthal`] for an odd `azimuthal` with a reduction.
    pub fn product(
        polar: usize,
        azimuthal: usize,
        reduction: SphereReduction,
    ) -> Result<Self, SphereGridError> {
        for (field, value) in [("polar", polar), ("azimuthal", azimuthal)] {
            if value == 0 {
                return Err(SphereGridError::ProductZero { field });
            }
        }
        if polar > MAX_PRODUCT_POLAR {
            return Err(SphereGridError::ProductPolarTooLarge { polar });
        }
        if polar.checked_mul(azimuthal).is_none_or(|n| n > MAX_PRODUCT_NODES) {
            return Err(SphereGridError::ProductTooLarge { polar, azimuthal });
        }
        if reduction != SphereReduction::Full && azimuthal % 2 == 1 {
            return Err(SphereGridError::OddAzimuthal { azimuthal, reduction });
        }
        let (t, a) = gauss_legendre(polar);
        let az: Vec<(f64, f64)> = (0..azimuthal).map(|k| unit_circle(k, azimuthal)).collect();
        let dphi = std::f64::consts::TAU / azimuthal as f64;
        let mut full = Vec::with_capacity(polar * azimuthal);
        for (&t, &a) in t.iter().zip(&a) {
            let s = ((1.0 - t) * (1.0 + t)).sqrt();
            for &(c, sn) in &az {
                full.push(SphereNode { n: [s * c, s * sn, t], weight: a * dphi });
            }
        }
        Self::build(SphereRule::Product { polar, azimuthal }, reduction, full)
    }

    /// A user-given set of directions and weights. Directions must be unit vectors to 1e-12
    /// (they are not normalised), weights finite and positive, directions distinct; the
    /// weights need not sum to 4π (a great circle with the 2D weights `2π/N` is a legal set).
    ///
    /// # Errors
    /// [`SphereGridError::Empty`], [`SphereGridError::NotUnit`], [`SphereGridError::Weight`],
    /// [`SphereGridError::Duplicate`] (naming the node), or [`SphereGridError::NotInvariant`]
    /// / [`SphereGridError::WeightNotInvariant`] for a set the reduction does not fit.
    pub fn from_nodes(
        nodes: Vec<SphereNode>,
        reduction: SphereReduction,
    ) -> Result<Self, SphereGridError> {
        check_nodes(&nodes, NodeAt::Node)?;
        Self::build(SphereRule::Given, reduction, nodes)
    }

    /// Reads a node file: one node a line as `n1 n2 n3 weight` (whitespace-separated), `#`
    /// starting a comment to the end of the line, blank lines ignored. The nodes are checked
    /// as [`SphereGrid::from_nodes`] does, with line numbers.
    ///
    /// # Errors
    /// [`SphereGridError::Fields`], [`SphereGridError::Number`] and the errors of
    /// [`SphereGrid::from_nodes`] other than the reductions', each naming the line.
    pub fn parse_nodes(text: &str) -> Result<Vec<SphereNode>, SphereGridError> {
        let mut nodes = Vec::new();
        let mut lines = Vec::new();
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let content = raw.split('#').next().unwrap_or("");
            let fields: Vec<&str> = content.split_whitespace().collect();
            if fields.is_empty() {
                continue;
            }
            if fields.len() != 4 {
                return Err(SphereGridError::Fields { line, found: fields.len() });
            }
            let mut v = [0.0; 4];
            for (k, name) in ["n1", "n2", "n3", "weight"].into_iter().enumerate() {
                v[k] = fields[k].parse().map_err(|_| SphereGridError::Number {
                    line,
                    field: name,
                    text: fields[k].to_string(),
                })?;
            }
            nodes.push(SphereNode { n: [v[0], v[1], v[2]], weight: v[3] });
            lines.push(line);
        }
        check_nodes(&nodes, |j| NodeAt::Line(lines[j]))?;
        Ok(nodes)
    }

    /// The offered Lebedev sizes, ascending: SciPy's rules whose weights are all positive.
    pub fn lebedev_sizes() -> &'static [usize] {
        LEBEDEV_SIZES
    }

    /// The polynomial degree the full rule integrates exactly (every monomial
    /// `n1^a n2^b n3^c` with `a + b + c ≤ degree`); `None` for a given set.
    pub fn degree(&self) -> Option<usize> {
        match self.rule {
            SphereRule::Lebedev { points } => {
                LEBEDEV.iter().find(|t| t.points == points).map(|t| t.degree)
            }
            SphereRule::Product { polar, azimuthal } => Some((2 * polar - 1).min(azimuthal - 1)),
            SphereRule::Given => None,
        }
    }

    /// The rule.
    pub fn rule(&self) -> &SphereRule {
        &self.rule
    }

    /// The reduction in use.
    pub fn reduction(&self) -> SphereReduction {
        self.reduction
    }

    /// The computed nodes; their weights include the multiplicity of the reduction.
    pub fn nodes(&self) -> &[SphereNode] {
        &self.nodes
    }

    /// The nodes of the unreduced rule.
    pub fn full_nodes(&self) -> &[SphereNode] {
        &self.full
    }

    /// The number of computed nodes.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether there is no computed node (never true for a constructed grid).
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The number of nodes of the unreduced rule.
    pub fn full_len(&self) -> usize {
        self.full.len()
    }

    /// Full node `j`: its direction and the index of the computed node standing for it.
    ///
    /// # Panics
    /// If `j ≥ full_len()`.
    #[track_caller]
    pub fn representative(&self, j: usize) -> ([f64; 3], usize) {
        assert!(j < self.full.len(), "node {j} of a rule of {} nodes", self.full.len());
        (self.full[j].n, self.map[j])
    }

    /// A per-node quantity over the full rule: `(n, value)` for each full node, with reduced
    /// nodes' values copied to the directions they stand for.
    ///
    /// # Panics
    /// If `values` does not have one entry per computed node.
    #[track_caller]
    pub fn expand<T: Copy>(&self, values: &[T]) -> Vec<([f64; 3], T)> {
        assert_eq!(values.len(), self.len(), "one value per computed node");
        self.full.iter().zip(&self.map).map(|(node, &i)| (node.n, values[i])).collect()
    }
}
