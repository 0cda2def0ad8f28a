//! A small conic solver for the calibrator's trust-region subproblems:
//!
//! ```text
//! minimise ½ xᵀPx + qᵀx   subject to   Gx + s = h,  s ∈ K,
//! K = R₊^l × Q^{m₁} × … × Q^{m_k}   (Q: second-order cones)
//! ```
//!
//! A primal-dual interior-point method with Nesterov–Todd scaling and
//! Mehrotra's predictor-corrector (the method of CVXOPT's `coneqp`,
//! Vandenberghe 2010). The subproblems have ~20 variables and ~90 cone rows,
//! where a general sparse solver spends most of its time on set-up, so this one
//! is built for that size:
//!
//! - each row of G is kept as a contiguous run of values over the columns it
//!   spans (`Rows`); rows with one entry (bounds, slack signs) add to the
//!   diagonal of the reduced Newton matrix directly;
//! - the NT scaling of a second-order cone is kept as its point (η, v) and
//!   applied in O(m), never as a matrix;
//! - the reduced matrix `P + Gᵀ W⁻² G` is assembled from rank-one terms (the
//!   dense nonnegative rows) and one closed-form term per second-order block
//!   with its Gram matrix computed once per solve;
//! - trailing slack-like variables are eliminated in closed form (`Elim`),
//!   and the rest is factored by an in-place Cholesky;
//! - every buffer is allocated once per solve;
//! - the caller may give a start ([`Start`]): a point it knows to be nearly
//!   feasible, with the duals set on the central path, instead of the
//!   default least-squares point shifted into the cone.
//!
//! The caller falls back to Clarabel when this returns an error.

/// Why the solver gave up (the caller falls back to a general solver).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConicFailure {
    /// The reduced Newton system was not positive definite.
    Singular,
    /// No convergence within the iteration limit.
    MaxIterations,
    /// A non-finite value appeared.
    NotFinite,
    /// The data's sizes disagree with each other or with the cone.
    Shape,
}

/// The cone: `l` nonnegative rows first, then second-order cones of the given sizes.
#[derive(Debug, Clone, PartialEq)]
pub struct Cone {
    /// Nonnegative rows.
    pub l: usize,
    /// Sizes of the second-order cones (each ≥ 2), in row order after the first `l`.
    pub soc: Vec<usize>,
}

impl Cone {
    /// Rows of `G` (and entries of `h`, `s`, `z`) the cone covers.
    pub fn rows(&self) -> usize {
        self.l + self.soc.iter().sum::<usize>()
    }
    fn degree(&self) -> f64 {
        (self.l + self.soc.len()) as f64
    }
}

/// A cone program in the form the solver reads.
#[derive(Debug, Clone, Copy)]
pub struct Program<'a> {
    /// `P`, n × n row-major, symmetric positive semidefinite.
    pub p: &'a [f64],
    /// `q`, n.
    pub q: &'a [f64],
    /// `G` as sparse rows: `(column, value)`; repeated columns add.
    pub g: &'a [Vec<(usize, f64)>],
    /// `h`, one per row.
    pub h: &'a [f64],
    /// The cone over the rows.
    pub cone: &'a Cone,
    /// Where to start, if the caller knows better than the default.
    pub start: Option<Start<'a>>,
}

/// A start for the interior-point method. Without one it starts from the
/// least-squares point of `Gx + s = h` (with P), s and z both shifted into
/// the cone by the worst violation: where a few rows are far outside (a
/// priced slack at its start), every row gets that shift, and the first
/// duality gap can be 10⁴ where the tolerance asks for 10⁻³.
#[derive(Debug, Clone, Copy)]
pub struct Start<'a> {
    /// The primal point x (n entries).
    pub x: &'a [f64],
    /// The slacks' floor: a nonnegative row whose slack `h − Gx` is below it
    /// starts there, and a second-order block's first entry is raised to
    /// this above the norm of the rest (the point is then a little
    /// infeasible, which the method corrects as it goes).
    pub floor: f64,
    /// The duality measure to start at: `z = μ s⁻¹` block by block (the
    /// Jordan inverse; `1/s` on a nonnegative row), so that `s ∘ z = μ e`:
    /// the start is on the central path.
    pub mu: f64,
}

/// The start's (x, s, z), or `None` where its sizes or values are unusable.
fn start_point(
    st: &Start,
    g: &Rows,
    h: &[f64],
    cone: &Cone,
    n: usize,
) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
    let ok = st.x.len() == n
        && st.x.iter().all(|v| v.is_finite())
        && st.floor > 0.0
        && st.floor.is_finite()
        && st.mu > 0.0
        && st.mu.is_finite();
    if !ok {
        return None;
    }
    let rows = cone.rows();
    let x = st.x.to_vec();
    let mut s = vec![0.0; rows];
    g.mul(&x, &mut s);
    for (si, hi) in s.iter_mut().zip(h) {
        *si = hi - *si;
    }
    let mut z = vec![0.0; rows];
    for i in 0..cone.l {
        s[i] = s[i].max(st.floor);
        z[i] = st.mu / s[i];
    }
    let mut o = cone.l;
    for &m in &cone.soc {
        let rest = norm(&s[o + 1..o + m]);
        s[o] = s[o].max(rest + st.floor);
        let det = soc_det(&s[o..o + m]);
        z[o] = st.mu * s[o] / det;
        for j in 1..m {
            z[o + j] = -st.mu * s[o + j] / det;
        }
        o += m;
    }
    Some((x, s, z))
}

fn soc_det(u: &[f64]) -> f64 {
    u[0] * u[0] - u[1..].iter().map(|v| v * v).sum::<f64>()
}

/// Nesterov–Todd scaling: `w_i = sqrt(s_i / z_i)` on the nonnegative rows; per
/// second-order block the point (η, v) with `W = η (2vvᵀ − J)`, `vᵀJv = 1`, and
/// so `W⁻¹ = (2 Jv (Jv)ᵀ − J) / η` (J = diag(1, −1, …)).
struct Scaling {
    d: Vec<f64>,
    eta: Vec<f64>,
    /// The blocks' v, in row order (length rows − l).
    v: Vec<f64>,
}

impl Scaling {
    /// W = I: d = 1, η = 1, v = e (2eeᵀ − J = I).
    fn identity(c: &Cone) -> Scaling {
        let mut v = Vec::with_capacity(c.rows() - c.l);
        for &m in &c.soc {
            v.push(1.0);
            v.extend(std::iter::repeat_n(0.0, m - 1));
        }
        Scaling {
            d: vec![1.0; c.l],
            eta: vec![1.0; c.soc.len()],
            v,
        }
    }

    /// The scaling of (s, z); false if either is outside the cone's interior.
    fn update(&mut self, c: &Cone, s: &[f64], z: &[f64]) -> bool {
        for i in 0..c.l {
            self.d[i] = (s[i] / z[i]).sqrt();
        }
        let mut o = c.l;
        for (k, &m) in c.soc.iter().enumerate() {
            let (sb, zb) = (&s[o..o + m], &z[o..o + m]);
            let (ds, dz) = (soc_det(sb), soc_det(zb));
            if !(ds > 0.0 && dz > 0.0) {
                return false;
            }
            let (sn, zn) = (ds.sqrt(), dz.sqrt());
            // s̄ = s/√det s, z̄ = z/√det z, γ = √((1 + s̄ᵀz̄)/2).
            let dot: f64 = sb.iter().zip(zb).map(|(a, b)| a * b).sum::<f64>() / (sn * zn);
            let gamma = ((1.0 + dot) / 2.0).sqrt();
            self.eta[k] = (sn / zn).sqrt();
            // w̄ = (s̄ + J z̄) / (2γ): W² = η² (2w̄w̄ᵀ − J) maps z to s; W is the
            // quadratic representation of its square root v = (w̄ + e)/√(2(w̄₀ + 1)).
            let vb = &mut self.v[o - c.l..o - c.l + m];
            for j in 0..m {
                let jz = if j == 0 { zb[0] } else { -zb[j] };
                vb[j] = (sb[j] / sn + jz / zn) / (2.0 * gamma);
            }
            let scale = (2.0 * (vb[0] + 1.0)).sqrt();
            vb[0] += 1.0;
            for x in vb.iter_mut() {
                *x /= scale;
            }
            o += m;
        }
        true
    }

    /// y = W x (or W⁻¹ x).
    fn apply(&self, c: &Cone, x: &[f64], y: &mut [f64], inverse: bool) {
        for i in 0..c.l {
            y[i] = if inverse {
                x[i] / self.d[i]
            } else {
                x[i] * self.d[i]
            };
        }
        let mut o = c.l;
        for (k, &m) in c.soc.iter().enumerate() {
            let v = &self.v[o - c.l..o - c.l + m];
            let (xb, yb) = (&x[o..o + m], &mut y[o..o + m]);
            let eta = self.eta[k];
            if inverse {
                // (2 u (uᵀx) − Jx)/η with u = Jv.
                let ux = v[0] * xb[0] - (1..m).map(|j| v[j] * xb[j]).sum::<f64>();
                yb[0] = (2.0 * v[0] * ux - xb[0]) / eta;
                for j in 1..m {
                    yb[j] = (-2.0 * v[j] * ux + xb[j]) / eta;
                }
            } else {
                // η (2 v (vᵀx) − Jx).
                let vx: f64 = v.iter().zip(xb.iter()).map(|(a, b)| a * b).sum();
                yb[0] = eta * (2.0 * v[0] * vx - xb[0]);
                for j in 1..m {
                    yb[j] = eta * (2.0 * v[j] * vx + xb[j]);
                }
            }
            o += m;
        }
    }

    /// y = W⁻² x, through `tmp`.
    fn apply_inv2(&self, c: &Cone, x: &[f64], tmp: &mut [f64], y: &mut [f64]) {
        self.apply(c, x, tmp, true);
        self.apply(c, tmp, y, true);
    }
}

/// y = u ∘ v, the Jordan product of the cone.
fn jordan(c: &Cone, u: &[f64], v: &[f64], y: &mut [f64]) {
    for i in 0..c.l {
        y[i] = u[i] * v[i];
    }
    let mut o = c.l;
    for &m in &c.soc {
        let (a, b) = (&u[o..o + m], &v[o..o + m]);
        y[o] = a.iter().zip(b).map(|(x, z)| x * z).sum();
        for k in 1..m {
            y[o + k] = a[0] * b[k] + b[0] * a[k];
        }
        o += m;
    }
}

/// x with λ ∘ x = y.
fn jordan_solve(c: &Cone, lambda: &[f64], y: &[f64], x: &mut [f64]) {
    for i in 0..c.l {
        x[i] = y[i] / lambda[i];
    }
    let mut o = c.l;
    for &m in &c.soc {
        let (l, yb) = (&lambda[o..o + m], &y[o..o + m]);
        let det = soc_det(l);
        let l1y1: f64 = (1..m).map(|k| l[k] * yb[k]).sum();
        let x0 = (l[0] * yb[0] - l1y1) / det;
        x[o] = x0;
        for k in 1..m {
            x[o + k] = (yb[k] - x0 * l[k]) / l[0];
        }
        o += m;
    }
}

/// Largest α ≥ 0 (capped at `cap`) with u + α d in the cone.
fn max_step(c: &Cone, u: &[f64], d: &[f64], cap: f64) -> f64 {
    let mut a = cap;
    for i in 0..c.l {
        if d[i] < 0.0 {
            a = a.min(-u[i] / d[i]);
        }
    }
    let mut o = c.l;
    for &m in &c.soc {
        let (ub, db) = (&u[o..o + m], &d[o..o + m]);
        // det(u + α d) = cq + bq α + aq α², positive at α = 0.
        let aq = soc_det(db);
        let bq = 2.0 * (ub[0] * db[0] - (1..m).map(|k| ub[k] * db[k]).sum::<f64>());
        let cq = soc_det(ub);
        let root = if aq.abs() < 1e-300 {
            if bq < 0.0 {
                -cq / bq
            } else {
                f64::INFINITY
            }
        } else {
            let disc = bq * bq - 4.0 * aq * cq;
            if disc < 0.0 {
                f64::INFINITY
            } else {
                let sq = disc.sqrt();
                let r1 = (-bq - sq) / (2.0 * aq);
                let r2 = (-bq + sq) / (2.0 * aq);
                [r1, r2]
                    .into_iter()
                    .filter(|r| *r > 0.0)
                    .fold(f64::INFINITY, f64::min)
            }
        };
        a = a.min(root);
        if db[0] < 0.0 {
            a = a.min(-ub[0] / db[0]);
        }
        o += m;
    }
    a.max(0.0)
}

/// The cone's identity e: ones on the nonnegative rows, (1, 0, …) per block.
fn identity(c: &Cone) -> Vec<f64> {
    let mut e = vec![1.0; c.l];
    for &m in &c.soc {
        e.push(1.0);
        e.extend(std::iter::repeat_n(0.0, m - 1));
    }
    e
}

/// Moves `u` into the cone's interior: u + (1 + α) e where α is how far outside it is.
fn shift_inside(c: &Cone, e: &[f64], u: &mut [f64]) {
    let mut worst = f64::NEG_INFINITY;
    for v in u.iter().take(c.l) {
        worst = worst.max(-v);
    }
    let mut o = c.l;
    for &m in &c.soc {
        let norm = u[o + 1..o + m].iter().map(|v| v * v).sum::<f64>().sqrt();
        worst = worst.max(norm - u[o]);
        o += m;
    }
    if worst >= -1e-8 {
        for (v, ek) in u.iter_mut().zip(e) {
            *v += (1.0 + worst.max(0.0)) * ek;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `a · b` (over the shorter) with four running sums, so that the loop vectorises.
#[inline]
pub(crate) fn dot4(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut acc = [0.0; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        acc[0] += x[0] * y[0];
        acc[1] += x[1] * y[1];
        acc[2] += x[2] * y[2];
        acc[3] += x[3] * y[3];
    }
    (acc[0] + acc[1]) + (acc[2] + acc[3]) + tail
}

fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// G row by row, each as a dense run of values over the columns `lo..lo + len`
/// that its entries span (zeros inside the run are stored): the subproblems'
/// rows are short runs, and contiguous runs let the inner loops vectorise.
struct Rows {
    lo: Vec<usize>,
    /// Row r's values are `val[off[r]..off[r + 1]]`.
    off: Vec<usize>,
    val: Vec<f64>,
}

impl Rows {
    /// From sparse rows sorted by column.
    fn new(g: &[Vec<(usize, f64)>]) -> Rows {
        let mut lo = Vec::with_capacity(g.len());
        let mut off = Vec::with_capacity(g.len() + 1);
        let mut val = Vec::new();
        off.push(0);
        for row in g {
            let (l, h) = match (row.first(), row.last()) {
                (Some(a), Some(b)) => (a.0, b.0 + 1),
                _ => (0, 0),
            };
            let base = val.len();
            val.resize(base + (h - l), 0.0);
            for &(c, v) in row {
                val[base + c - l] = v;
            }
            lo.push(l);
            off.push(val.len());
        }
        Rows { lo, off, val }
    }

    /// Row r: its first column and its run of values.
    fn row(&self, r: usize) -> (usize, &[f64]) {
        (self.lo[r], &self.val[self.off[r]..self.off[r + 1]])
    }

    /// y = G x.
    fn mul(&self, x: &[f64], y: &mut [f64]) {
        for (r, yr) in y.iter_mut().enumerate() {
            *yr = match self.row(r) {
                (lo, [v]) => v * x[lo],
                (lo, v) => dot4(v, &x[lo..lo + v.len()]),
            };
        }
    }

    /// out += Gᵀ y.
    fn tmul_add(&self, y: &[f64], out: &mut [f64]) {
        for (r, &yr) in y.iter().enumerate() {
            if yr != 0.0 {
                match self.row(r) {
                    (lo, [v]) => out[lo] += yr * v,
                    (lo, v) => {
                        for (o, vi) in out[lo..lo + v.len()].iter_mut().zip(v) {
                            *o += yr * vi;
                        }
                    }
                }
            }
        }
    }
}

/// One second-order block of G, as the reduced matrix needs it.
struct Block {
    /// The columns its rows span: `lo..lo + len`.
    lo: usize,
    len: usize,
    /// `G_bᵀ G_b` over the span, lower triangle packed: (i, j ≤ i) at i(i+1)/2 + j.
    gram: Vec<f64>,
}

/// A variable solved for outside the Cholesky factor. Trailing variables with
/// no off-diagonal entry in P, no second-order row, and at most one
/// nonnegative row with other entries (their coupling row, holding no other
/// such variable) have a row and column of the reduced matrix that are a
/// diagonal `D` plus one rank-one coupling; eliminating one reweights its
/// row's rank-one term. In the calibrator's subproblems these are the cone
/// slacks, which makes the factored system 17 or 18 wide instead of up to 27.
struct Elim {
    var: usize,
    /// The coupling row, if any.
    row: Option<usize>,
}

/// The reduced Newton matrix `P + Gᵀ W⁻² G` and its Cholesky factor, over the
/// first `nr` variables once the trailing [`Elim`] ones are eliminated.
struct Reduced<'a> {
    n: usize,
    nr: usize,
    cone: &'a Cone,
    g: &'a Rows,
    p: &'a [f64],
    /// P over the kept variables, row-major nr × nr.
    p_kept: Vec<f64>,
    elim: Vec<Elim>,
    /// Nonnegative rows with more than one value (rank-one terms), with the
    /// index in `elim` of the variable they couple (`usize::MAX`: none).
    dense_nonneg: Vec<(usize, usize)>,
    blocks: Vec<Block>,
    /// Lower triangle, row-major nr × nr; the factor L after `factor`.
    l: Vec<f64>,
    /// Per eliminated variable: its D and its coupling row's weight.
    d_elim: Vec<f64>,
    w_elim: Vec<f64>,
    a: Vec<f64>,
    b: Vec<f64>,
}

impl<'a> Reduced<'a> {
    fn new(n: usize, cone: &'a Cone, g: &'a Rows, p: &'a [f64]) -> Reduced<'a> {
        let dense: Vec<usize> = (0..cone.l).filter(|&i| g.row(i).1.len() > 1).collect();
        // Per variable, how many dense nonnegative rows have a nonzero value in
        // it, and the first of them.
        let mut coupling = vec![(0usize, usize::MAX); n];
        for &i in &dense {
            let (lo, v) = g.row(i);
            for (k, &x) in v.iter().enumerate() {
                if x != 0.0 {
                    let cp = &mut coupling[lo + k];
                    cp.0 += 1;
                    cp.1 = cp.1.min(i);
                }
            }
        }
        let mut in_soc = vec![false; n];
        for r in cone.l..cone.rows() {
            let (lo, v) = g.row(r);
            for (k, &x) in v.iter().enumerate() {
                if x != 0.0 {
                    in_soc[lo + k] = true;
                }
            }
        }
        // The eliminated variables: the longest eligible suffix.
        let mut row_taken = vec![false; cone.l];
        let mut nr = n;
        let mut elim = Vec::new();
        while nr > 0 {
            let j = nr - 1;
            let diag_only = (0..n).all(|k| k == j || (p[j * n + k] == 0.0 && p[k * n + j] == 0.0));
            if !diag_only || in_soc[j] || coupling[j].0 > 1 {
                break;
            }
            let row = (coupling[j].0 == 1).then_some(coupling[j].1);
            if let Some(r) = row {
                if row_taken[r] {
                    break;
                }
                row_taken[r] = true;
            }
            elim.push(Elim { var: j, row });
            nr -= 1;
        }
        let dense_nonneg: Vec<(usize, usize)> = dense
            .iter()
            .map(|&i| {
                let e = elim
                    .iter()
                    .position(|e| e.row == Some(i))
                    .unwrap_or(usize::MAX);
                (i, e)
            })
            .collect();
        let p_kept: Vec<f64> = (0..nr * nr).map(|k| p[(k / nr) * n + k % nr]).collect();
        let mut blocks = Vec::with_capacity(cone.soc.len());
        let mut o = cone.l;
        for &m in &cone.soc {
            let rows = o..o + m;
            let lo = rows.clone().map(|r| g.row(r).0).min().unwrap_or(0);
            let hi = rows
                .clone()
                .map(|r| g.row(r).0 + g.row(r).1.len())
                .max()
                .unwrap_or(0)
                .max(lo);
            let len = hi - lo;
            let mut gram = vec![0.0; len * (len + 1) / 2];
            let mut dense = vec![0.0; len];
            for r in rows {
                let (rl, v) = g.row(r);
                dense.iter_mut().for_each(|x| *x = 0.0);
                dense[rl - lo..rl - lo + v.len()].copy_from_slice(v);
                for i in 0..len {
                    for j in 0..=i {
                        gram[i * (i + 1) / 2 + j] += dense[i] * dense[j];
                    }
                }
            }
            blocks.push(Block { lo, len, gram });
            o += m;
        }
        let ne = elim.len();
        Reduced {
            n,
            nr,
            cone,
            g,
            p,
            p_kept,
            elim,
            dense_nonneg,
            blocks,
            l: vec![0.0; nr * nr],
            d_elim: vec![0.0; ne],
            w_elim: vec![0.0; ne],
            a: vec![0.0; n],
            b: vec![0.0; n],
        }
    }

    /// A coupling row's value at its eliminated variable.
    fn coef(&self, e: usize) -> f64 {
        match self.elim[e].row {
            Some(r) => {
                let (lo, v) = self.g.row(r);
                v[self.elim[e].var - lo]
            }
            None => 0.0,
        }
    }

    /// Forms `P + Gᵀ W⁻² G` for a scaling, eliminates, and factors the rest.
    fn factor(&mut self, w: &Scaling) -> Result<(), ConicFailure> {
        let (n, nr, cone, g) = (self.n, self.nr, self.cone, self.g);
        self.l.copy_from_slice(&self.p_kept);
        for (k, e) in self.elim.iter().enumerate() {
            self.d_elim[k] = self.p[e.var * n + e.var];
        }
        for i in 0..cone.l {
            if let (c, [v]) = g.row(i) {
                let gw = v / w.d[i];
                if c < nr {
                    self.l[c * nr + c] += gw * gw;
                } else {
                    self.d_elim[n - 1 - c] += gw * gw;
                }
            }
        }
        // A coupling row's own term joins its variable's D first: the row's
        // weight after elimination depends on the whole D.
        for &(i, e) in &self.dense_nonneg {
            if e != usize::MAX {
                let s = 1.0 / (w.d[i] * w.d[i]);
                let a = self.coef(e);
                self.d_elim[e] += s * a * a;
                self.w_elim[e] = s;
            }
        }
        if self.d_elim.iter().any(|d| !(*d > 0.0 && d.is_finite())) {
            return Err(ConicFailure::Singular);
        }
        // Rank-one terms s g gᵀ over a row's run within the kept variables
        // (lower triangle), s less (s a)²/D where the row couples an
        // eliminated variable.
        for &(i, e) in &self.dense_nonneg {
            let mut s = 1.0 / (w.d[i] * w.d[i]);
            if e != usize::MAX {
                let sa = s * self.coef(e);
                s -= sa * sa / self.d_elim[e];
            }
            let (lo, v) = g.row(i);
            let v = &v[..v.len().min(nr.saturating_sub(lo))];
            for (k, &vk) in v.iter().enumerate() {
                let f = s * vk;
                if f == 0.0 {
                    continue;
                }
                let at = (lo + k) * nr + lo;
                for (lv, vj) in self.l[at..at + k + 1].iter_mut().zip(v) {
                    *lv += f * vj;
                }
            }
        }
        // A second-order block with W = η(2vvᵀ − J), vᵀJv = 1:
        // W⁻² = η⁻² (I + 4(vᵀv)(Jv)(Jv)ᵀ − 2(Jv)vᵀ − 2v(Jv)ᵀ), so
        // G_bᵀW⁻²G_b = η⁻² (C_b + 4(vᵀv) a aᵀ − 2(a bᵀ + b aᵀ)),
        // a = G_bᵀJv, b = G_bᵀv, C_b = G_bᵀG_b (fixed, computed once); row i
        // of it is η⁻² (C_b,i + (4(vᵀv) a_i − 2 b_i) a − 2 a_i b).
        let mut o = cone.l;
        for (k, &m) in cone.soc.iter().enumerate() {
            let v = &w.v[o - cone.l..o - cone.l + m];
            let blk = &self.blocks[k];
            let (lo, len) = (blk.lo, blk.len);
            let c = 1.0 / (w.eta[k] * w.eta[k]);
            let (a, b) = (&mut self.a[..len], &mut self.b[..len]);
            a.iter_mut().for_each(|x| *x = 0.0);
            b.iter_mut().for_each(|x| *x = 0.0);
            for r in 0..m {
                let jv = if r == 0 { v[0] } else { -v[r] };
                let (rl, gv) = g.row(o + r);
                let at = rl - lo;
                for ((ak, bk), gk) in a[at..at + gv.len()]
                    .iter_mut()
                    .zip(&mut b[at..at + gv.len()])
                    .zip(gv)
                {
                    *ak += jv * gk;
                    *bk += v[r] * gk;
                }
            }
            let four = 4.0 * v.iter().map(|x| x * x).sum::<f64>();
            for i in 0..len {
                let alpha = c * (four * a[i] - 2.0 * b[i]);
                let beta = 2.0 * c * a[i];
                let gram = &blk.gram[i * (i + 1) / 2..i * (i + 1) / 2 + i + 1];
                let at = (lo + i) * nr + lo;
                for (((lv, gj), aj), bj) in self.l[at..at + i + 1]
                    .iter_mut()
                    .zip(gram)
                    .zip(a.iter())
                    .zip(b.iter())
                {
                    *lv += c * gj + alpha * aj - beta * bj;
                }
            }
            o += m;
        }
        for k in 0..nr {
            self.l[k * nr + k] += 1e-13 * (1.0 + self.l[k * nr + k].abs());
        }
        if cholesky(&mut self.l, nr) {
            Ok(())
        } else {
            Err(ConicFailure::Singular)
        }
    }

    /// Solves the reduced system for `b` in place: eliminate, solve the kept
    /// part through the factor, back-substitute the eliminated variables.
    fn solve(&self, b: &mut [f64]) {
        let nr = self.nr;
        // b_R −= K_Rj b_j / D_j with K_Rj = s a g_R.
        for (k, e) in self.elim.iter().enumerate() {
            if let Some(r) = e.row {
                let f = self.w_elim[k] * self.coef(k) * b[e.var] / self.d_elim[k];
                let (lo, v) = self.g.row(r);
                let v = &v[..v.len().min(nr.saturating_sub(lo))];
                for (bi, vi) in b[lo..lo + v.len()].iter_mut().zip(v) {
                    *bi -= f * vi;
                }
            }
        }
        cholesky_solve(&self.l, nr, &mut b[..nr]);
        // x_j = (b_j − s a g_R · x_R) / D_j.
        for (k, e) in self.elim.iter().enumerate() {
            let mut rhs = b[e.var];
            if let Some(r) = e.row {
                let (lo, v) = self.g.row(r);
                let v = &v[..v.len().min(nr.saturating_sub(lo))];
                rhs -= self.w_elim[k] * self.coef(k) * dot4(v, &b[lo..lo + v.len()]);
            }
            b[e.var] = rhs / self.d_elim[k];
        }
    }
}

/// The Cholesky factor `L` (A = L Lᵀ) of a symmetric n × n matrix, in place: `a`
/// is row-major and only its lower triangle is read and written. False if `A`
/// is not (numerically) positive definite.
pub(crate) fn cholesky(a: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let (upto, after) = a.split_at_mut((j + 1) * n);
        let rowj = &mut upto[j * n..];
        let d = rowj[j] - dot4(&rowj[..j], &rowj[..j]);
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        rowj[j] = d.sqrt();
        let rowj = &*rowj;
        for rowi in after.chunks_exact_mut(n) {
            rowi[j] = (rowi[j] - dot4(&rowi[..j], &rowj[..j])) / rowj[j];
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place for a factor from [`cholesky`].
pub(crate) fn cholesky_solve(l: &[f64], n: usize, b: &mut [f64]) {
    for i in 0..n {
        let row = &l[i * n..(i + 1) * n];
        b[i] = (b[i] - dot4(&row[..i], &b[..i])) / row[i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Buffers of one Newton solve.
struct Step {
    dx: Vec<f64>,
    ds: Vec<f64>,
    dz: Vec<f64>,
}

impl Step {
    fn new(n: usize, rows: usize) -> Step {
        Step {
            dx: vec![0.0; n],
            ds: vec![0.0; rows],
            dz: vec![0.0; rows],
        }
    }
}

/// Merges repeated columns of each row and drops zeros.
fn tidy_rows(g: &[Vec<(usize, f64)>]) -> Vec<Vec<(usize, f64)>> {
    g.iter()
        .map(|row| {
            let mut r = row.clone();
            r.sort_by_key(|e| e.0);
            let mut out: Vec<(usize, f64)> = Vec::with_capacity(r.len());
            for (c, v) in r {
                match out.last_mut() {
                    Some(last) if last.0 == c => last.1 += v,
                    _ => out.push((c, v)),
                }
            }
            out.retain(|e| e.1 != 0.0);
            out
        })
        .collect()
}

/// Solves the cone program; returns x.
#[cfg(test)]
pub fn solve(prog: &Program, tolerance: f64) -> Result<Vec<f64>, ConicFailure> {
    solve_with_duals(prog, tolerance).map(|(x, _)| x)
}

/// Solves the cone program; returns x and the dual variables z (one per row of
/// G, in the cone's row order), the constraints' multipliers.
pub fn solve_with_duals(
    prog: &Program,
    tolerance: f64,
) -> Result<(Vec<f64>, Vec<f64>), ConicFailure> {
    let (q, h, cone) = (prog.q, prog.h, prog.cone);
    let n = q.len();
    let rows = cone.rows();
    if prog.p.len() != n * n
        || prog.g.len() != rows
        || h.len() != rows
        || prog.g.iter().flatten().any(|&(c, _)| c >= n)
        || cone.soc.iter().any(|&m| m < 2)
    {
        return Err(ConicFailure::Shape);
    }
    // Rows already in order (ascending, distinct, nonzero columns) are used as given.
    let tidy = prog
        .g
        .iter()
        .any(|row| row.windows(2).any(|w| w[0].0 >= w[1].0) || row.iter().any(|e| e.1 == 0.0))
        .then(|| tidy_rows(prog.g));
    let g = Rows::new(tidy.as_deref().unwrap_or(prog.g));
    let g = &g;
    // The reduced system reads only the lower triangle of P.
    let mut kkt = Reduced::new(n, cone, g, prog.p);
    // P by its nonzeros (in the minimax subproblem it is a tiny diagonal).
    let p_nz: Vec<(usize, usize, f64)> = (0..n * n)
        .filter(|&k| prog.p[k] != 0.0)
        .map(|k| (k / n, k % n, prog.p[k]))
        .collect();
    let p_mul = |x: &[f64], y: &mut [f64]| {
        y.iter_mut().for_each(|v| *v = 0.0);
        for &(i, j, v) in &p_nz {
            y[i] += v * x[j];
        }
    };
    let e = identity(cone);
    let qn = norm(q);
    let hn = norm(h);
    let mut w = Scaling::identity(cone);
    let mut gx = vec![0.0; rows];
    let (mut x, mut s, mut z) = match prog.start {
        Some(st) => start_point(&st, g, h, cone, n).ok_or(ConicFailure::Shape)?,
        None => {
            // Initial point (W = I): (P + GᵀG) x = −q + Gᵀh, s = h − Gx, z = Gx − h, shifted inside.
            kkt.factor(&w)?;
            let mut x: Vec<f64> = q.iter().map(|v| -v).collect();
            g.tmul_add(h, &mut x);
            kkt.solve(&mut x);
            g.mul(&x, &mut gx);
            let mut s: Vec<f64> = (0..rows).map(|i| h[i] - gx[i]).collect();
            let mut z: Vec<f64> = (0..rows).map(|i| gx[i] - h[i]).collect();
            shift_inside(cone, &e, &mut s);
            shift_inside(cone, &e, &mut z);
            (x, s, z)
        }
    };
    let deg = cone.degree();
    let mut px = vec![0.0; n];
    let mut rx = vec![0.0; n];
    let mut gtz = vec![0.0; n];
    let mut rz = vec![0.0; rows];
    let mut lambda = vec![0.0; rows];
    let mut ll = vec![0.0; rows];
    let mut rhs = vec![0.0; rows];
    let (mut t1, mut t2, mut t3) = (vec![0.0; rows], vec![0.0; rows], vec![0.0; rows]);
    let mut aff = Step::new(n, rows);
    let mut step = Step::new(n, rows);
    // The best iterate seen (largest of the relative residuals and gap): near
    // the end the normal equations lose accuracy, and a point a little short of
    // the tolerance beats none.
    type Best = Option<(f64, Vec<f64>, Vec<f64>)>;
    let mut best: Best = None;
    let give_up = |best: Best, why: ConicFailure| match best {
        Some((score, x, z)) if score < 100.0 * tolerance => Ok((x, z)),
        _ => Err(why),
    };
    for _ in 0..60 {
        g.mul(&x, &mut gx);
        p_mul(&x, &mut px);
        // Residuals.
        for i in 0..n {
            rx[i] = -(px[i] + q[i]);
        }
        gtz.iter_mut().for_each(|v| *v = 0.0);
        g.tmul_add(&z, &mut gtz);
        for i in 0..n {
            rx[i] -= gtz[i];
        }
        for i in 0..rows {
            rz[i] = -(gx[i] + s[i] - h[i]);
        }
        let gap = dot(&s, &z);
        let mu = gap / deg;
        let pres = norm(&rz) / (1.0 + hn);
        let dres = norm(&rx) / (1.0 + qn);
        let pobj = 0.5 * dot(&x, &px) + dot(&x, q);
        let rgap = gap.min(gap / (1.0 + pobj.abs()));
        let score = pres.max(dres).max(rgap);
        if score < tolerance {
            return Ok((x, z));
        }
        if score.is_finite() && best.as_ref().is_none_or(|(b, _, _)| score < *b) {
            best = Some((score, x.clone(), z.clone()));
        }
        if !(mu.is_finite() && pres.is_finite() && dres.is_finite()) {
            return give_up(best, ConicFailure::NotFinite);
        }
        if !w.update(cone, &s, &z) {
            return give_up(best, ConicFailure::NotFinite);
        }
        w.apply(cone, &z, &mut lambda, false);
        if let Err(e) = kkt.factor(&w) {
            return give_up(best, e);
        }
        // Solves the Newton system for a complementarity right-hand side ds
        // (λ ∘ (WΔz + W⁻¹Δs) = ds) into `out`.
        let newton =
            |ds: &[f64], out: &mut Step, t1: &mut [f64], t2: &mut [f64], t3: &mut [f64]| {
                // t1 = W(λ⋄ds).
                jordan_solve(cone, &lambda, ds, t2);
                w.apply(cone, t2, t1, false);
                // Δx from (P + GᵀW⁻²G)Δx = rx + GᵀW⁻²(rz − W(λ⋄ds)).
                for i in 0..rows {
                    t2[i] = rz[i] - t1[i];
                }
                w.apply_inv2(cone, t2, t3, &mut out.dz);
                out.dx.copy_from_slice(&rx);
                g.tmul_add(&out.dz, &mut out.dx);
                kkt.solve(&mut out.dx);
                // Δz = W⁻²(GΔx + W(λ⋄ds) − rz); Δs = W(λ⋄ds) − W²Δz.
                g.mul(&out.dx, t2);
                for i in 0..rows {
                    t2[i] += t1[i] - rz[i];
                }
                w.apply_inv2(cone, t2, t3, &mut out.dz);
                w.apply(cone, &out.dz, t3, false);
                w.apply(cone, t3, t2, false);
                for i in 0..rows {
                    out.ds[i] = t1[i] - t2[i];
                }
            };
        // Predictor: ds = −λ∘λ.
        jordan(cone, &lambda, &lambda, &mut ll);
        for i in 0..rows {
            rhs[i] = -ll[i];
        }
        newton(&rhs, &mut aff, &mut t1, &mut t2, &mut t3);
        let alpha_aff = max_step(cone, &s, &aff.ds, 1.0).min(max_step(cone, &z, &aff.dz, 1.0));
        let sigma = (1.0 - alpha_aff).powi(3);
        // Corrector: ds = −λ∘λ − (W⁻¹Δs_a)∘(WΔz_a) + σμe.
        w.apply(cone, &aff.ds, &mut t1, true);
        w.apply(cone, &aff.dz, &mut t2, false);
        jordan(cone, &t1, &t2, &mut t3);
        for i in 0..rows {
            rhs[i] = -ll[i] - t3[i] + sigma * mu * e[i];
        }
        newton(&rhs, &mut step, &mut t1, &mut t2, &mut t3);
        let alpha = (0.99
            * max_step(cone, &s, &step.ds, 1e6).min(max_step(cone, &z, &step.dz, 1e6)))
        .min(1.0);
        if !(alpha.is_finite() && alpha > 0.0) {
            return give_up(best, ConicFailure::NotFinite);
        }
        for i in 0..n {
            x[i] += alpha * step.dx[i];
        }
        for i in 0..rows {
            s[i] += alpha * step.ds[i];
            z[i] += alpha * step.dz[i];
        }
    }
    give_up(best, ConicFailure::MaxIterations)
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{DMatrix, DVector};

    /// [`solve`] on dense P and G.
    fn solve_dense(
        p: &DMatrix<f64>,
        q: &[f64],
        g: &DMatrix<f64>,
        h: &[f64],
        cone: &Cone,
        tolerance: f64,
    ) -> Result<Vec<f64>, ConicFailure> {
        let n = q.len();
        let p: Vec<f64> = (0..n * n).map(|i| p[(i / n, i % n)]).collect();
        let g: Vec<Vec<(usize, f64)>> = (0..g.nrows())
            .map(|r| (0..n).map(|c| (c, g[(r, c)])).collect())
            .collect();
        solve_rows(&p, q, &g, h, cone, tolerance)
    }

    /// [`solve`] on P full row-major and G as sparse rows.
    fn solve_rows(
        p: &[f64],
        q: &[f64],
        g: &[Vec<(usize, f64)>],
        h: &[f64],
        cone: &Cone,
        tolerance: f64,
    ) -> Result<Vec<f64>, ConicFailure> {
        solve(
            &Program {
                p,
                q,
                g,
                h,
                cone,
                start: None,
            },
            tolerance,
        )
    }

    /// Dense rows `±x_i ≤ bound` for the first `nx` of `n` variables.
    fn box_rows(n: usize, nx: usize, bound: f64, rows: &mut Vec<Vec<f64>>, h: &mut Vec<f64>) {
        for i in 0..nx {
            for sign in [1.0, -1.0] {
                let mut r = vec![0.0; n];
                r[i] = sign;
                rows.push(r);
                h.push(bound);
            }
        }
    }

    /// Uniform numbers in [−1, 1) from a fixed seed (a 64-bit LCG).
    fn lcg(mut seed: u64) -> impl FnMut() -> f64 {
        move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        }
    }

    /// ½xᵀPx + qᵀx for P full row-major.
    fn objective(p: &[f64], q: &[f64], x: &[f64]) -> f64 {
        let n = q.len();
        (0..n)
            .map(|i| q[i] * x[i] + 0.5 * x[i] * (0..n).map(|j| p[i * n + j] * x[j]).sum::<f64>())
            .sum()
    }

    /// Clarabel's x for min ½xᵀPx + qᵀx, Gx + s = h, s ∈ cones, with P full
    /// row-major n × n and G as dense rows.
    fn clarabel_x(
        p: &[f64],
        q: &[f64],
        dense: &[Vec<f64>],
        h: &[f64],
        cones: &[clarabel::solver::SupportedConeT<f64>],
    ) -> Vec<f64> {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver};
        let n = q.len();
        let csc = |rows: usize, at: &dyn Fn(usize, usize) -> f64| {
            let mut colptr = vec![0];
            let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
            for c in 0..n {
                for r in 0..rows {
                    let v = at(r, c);
                    if v != 0.0 {
                        rowval.push(r);
                        nzval.push(v);
                    }
                }
                colptr.push(rowval.len());
            }
            CscMatrix::new(rows, n, colptr, rowval, nzval)
        };
        let a = csc(dense.len(), &|r, c| dense[r][c]);
        // Clarabel reads P's upper triangle.
        let pc = csc(n, &|r, c| if r <= c { p[r * n + c] } else { 0.0 });
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .build()
            .unwrap();
        let mut sv = DefaultSolver::new(&pc, q, &a, h, cones, settings).unwrap();
        sv.solve();
        sv.solution.x.clone()
    }

    /// Random QPs with dense inequality rows (the rank-one path of the reduced
    /// matrix), rows given out of order and with repeated columns (which add),
    /// and one second-order cone: the same optimum as Clarabel.
    #[test]
    fn dense_rows_and_repeated_columns_agree_with_clarabel() {
        use clarabel::solver::SupportedConeT;
        let mut rnd = lcg(777);
        for _ in 0..20 {
            let n = 5;
            // P = MᵀM + I/2, q random.
            let m: Vec<f64> = (0..n * n).map(|_| rnd()).collect();
            let mut p = vec![0.0; n * n];
            for i in 0..n {
                for j in 0..n {
                    p[i * n + j] = (0..n).map(|k| m[k * n + i] * m[k * n + j]).sum::<f64>()
                        + if i == j { 0.5 } else { 0.0 };
                }
            }
            let q: Vec<f64> = (0..n).map(|_| 3.0 * rnd()).collect();
            // Six dense rows a·x ≤ 0.3 (each written backwards, its first
            // entry split in two), then ‖x₁..x₃‖ ≤ 1 + x₀/4.
            let mut dense: Vec<Vec<f64>> = Vec::new();
            let mut g: Vec<Vec<(usize, f64)>> = Vec::new();
            let mut h = Vec::new();
            for _ in 0..6 {
                let a: Vec<f64> = (0..n).map(|_| rnd()).collect();
                let mut row: Vec<(usize, f64)> = (0..n).rev().map(|c| (c, a[c])).collect();
                row.push((0, 0.0));
                let half = row[n - 1].1 / 2.0;
                row[n - 1].1 = half;
                row.push((0, half));
                g.push(row);
                dense.push(a);
                h.push(0.3);
            }
            let soc_rows: [(Vec<(usize, f64)>, f64); 4] = [
                (vec![(0, -0.25)], 1.0),
                (vec![(1, -1.0)], 0.0),
                (vec![(2, -1.0)], 0.0),
                (vec![(3, -1.0)], 0.0),
            ];
            for (row, hv) in soc_rows {
                let mut d = vec![0.0; n];
                for &(c, v) in &row {
                    d[c] = v;
                }
                dense.push(d);
                g.push(row);
                h.push(hv);
            }
            let cone = Cone { l: 6, soc: vec![4] };
            let x = solve_rows(&p, &q, &g, &h, &cone, 1e-9).unwrap();
            let cones = [
                SupportedConeT::NonnegativeConeT(6),
                SupportedConeT::SecondOrderConeT(4),
            ];
            let theirs_x = clarabel_x(&p, &q, &dense, &h, &cones);
            let viol = |x: &[f64]| {
                let r: Vec<f64> = dense
                    .iter()
                    .zip(&h)
                    .map(|(d, hv)| hv - (0..n).map(|c| d[c] * x[c]).sum::<f64>())
                    .collect();
                let lin = r[..6].iter().fold(0.0f64, |a, v| a.max(-v));
                let soc = (r[7] * r[7] + r[8] * r[8] + r[9] * r[9]).sqrt() - r[6];
                lin.max(soc)
            };
            let (mine, theirs) = (objective(&p, &q, &x), objective(&p, &q, &theirs_x));
            assert!(viol(&x) < 1e-7, "infeasible by {}", viol(&x));
            assert!(
                (mine - theirs).abs() < 1e-6 * (1.0 + theirs.abs()),
                "{mine} vs {theirs}"
            );
        }
    }

    /// Elastic constraints a·x − v ≤ h, v ≥ 0, with a price on v (the
    /// calibrator's cone slacks) and one trailing variable in P alone: those
    /// are eliminated from the factored system, and the optimum is Clarabel's.
    #[test]
    fn elastic_slacks_are_eliminated_and_agree_with_clarabel() {
        use clarabel::solver::SupportedConeT;
        let mut rnd = lcg(4242);
        let (nx, k) = (4, 5);
        let n = nx + 1 + k; // x, a free variable in P alone, slacks
        for _ in 0..20 {
            let mut p = vec![0.0; n * n];
            for i in 0..nx {
                p[i * n + i] = 1.0 + rnd().abs();
            }
            p[nx * n + nx] = 2.0;
            let mut q: Vec<f64> = (0..n).map(|_| 2.0 * rnd()).collect();
            for qv in &mut q[nx + 1..] {
                *qv = 3.0;
            }
            let mut dense: Vec<Vec<f64>> = Vec::new();
            let mut h = Vec::new();
            for j in 0..k {
                let mut d: Vec<f64> = (0..n).map(|c| if c < nx { rnd() } else { 0.0 }).collect();
                d[nx + 1 + j] = -1.0;
                dense.push(d);
                h.push(-0.5);
            }
            for j in 0..k {
                let mut d = vec![0.0; n];
                d[nx + 1 + j] = -1.0;
                dense.push(d);
                h.push(0.0);
            }
            let g: Vec<Vec<(usize, f64)>> = dense
                .iter()
                .map(|d| (0..n).filter(|&c| d[c] != 0.0).map(|c| (c, d[c])).collect())
                .collect();
            let cone = Cone {
                l: 2 * k,
                soc: vec![],
            };
            let tidy = tidy_rows(&g);
            let rows = Rows::new(&tidy);
            assert_eq!(
                Reduced::new(n, &cone, &rows, &p).nr,
                nx,
                "x alone is factored"
            );
            let x = solve_rows(&p, &q, &g, &h, &cone, 1e-9).unwrap();
            let cones = [SupportedConeT::NonnegativeConeT(dense.len())];
            let theirs_x = clarabel_x(&p, &q, &dense, &h, &cones);
            let (mine, theirs) = (objective(&p, &q, &x), objective(&p, &q, &theirs_x));
            assert!(
                (mine - theirs).abs() < 1e-6 * (1.0 + theirs.abs()),
                "{mine} vs {theirs}"
            );
            for (d, hv) in dense.iter().zip(&h) {
                let gx: f64 = (0..n).map(|c| d[c] * x[c]).sum();
                assert!(gx <= hv + 1e-7, "{gx} > {hv}");
            }
        }
    }

    /// A minimax program as the calibrator writes it (the epigraph t over
    /// three residual cones, elastic rows priced per unit of slack, a box on
    /// x) solved from a start: the natural one (no step, t above every
    /// residual, each slack covering its row), one far outside every row, and
    /// the default start all reach Clarabel's optimum; a start of the wrong
    /// size or with unusable values is refused.
    #[test]
    fn a_start_inside_or_far_outside_reaches_the_same_optimum() {
        use clarabel::solver::SupportedConeT;
        let mut rnd = lcg(9090);
        let (nx, k, cones) = (5, 3, 3);
        let (it, iv) = (nx, nx + 1);
        let n = iv + k;
        for _ in 0..20 {
            let mut p = vec![0.0; n * n];
            for i in 0..nx {
                p[i * n + i] = 1e-9;
            }
            let mut q = vec![0.0; n];
            q[it] = 1.0;
            for qv in &mut q[iv..] {
                *qv = 50.0;
            }
            let mut dense: Vec<Vec<f64>> = Vec::new();
            let mut h = Vec::new();
            // Elastic rows a·x − v ≤ h (some violated at x = 0), v ≥ 0, |x| ≤ 1.
            for j in 0..k {
                let mut d: Vec<f64> = (0..n).map(|c| if c < nx { rnd() } else { 0.0 }).collect();
                d[iv + j] = -1.0;
                dense.push(d);
                h.push(0.3 * rnd());
            }
            for j in 0..k {
                let mut d = vec![0.0; n];
                d[iv + j] = -1.0;
                dense.push(d);
                h.push(0.0);
            }
            box_rows(n, nx, 1.0, &mut dense, &mut h);
            let l = dense.len();
            // (t, r + J x) in the second-order cone: rows −t and −J, h = (0, r).
            let mut resid = Vec::new();
            for _ in 0..cones {
                let mut d = vec![0.0; n];
                d[it] = -1.0;
                dense.push(d);
                h.push(0.0);
                let r: Vec<f64> = (0..3).map(|_| 2.0 * rnd()).collect();
                for rc in &r {
                    let d: Vec<f64> = (0..n).map(|c| if c < nx { -rnd() } else { 0.0 }).collect();
                    dense.push(d);
                    h.push(*rc);
                }
                resid.push(r);
            }
            let g: Vec<Vec<(usize, f64)>> = dense
                .iter()
                .map(|d| (0..n).filter(|&c| d[c] != 0.0).map(|c| (c, d[c])).collect())
                .collect();
            let cone = Cone {
                l,
                soc: vec![4; cones],
            };
            let theirs_x = clarabel_x(
                &p,
                &q,
                &dense,
                &h,
                &[
                    SupportedConeT::NonnegativeConeT(l),
                    SupportedConeT::SecondOrderConeT(4),
                    SupportedConeT::SecondOrderConeT(4),
                    SupportedConeT::SecondOrderConeT(4),
                ],
            );
            let theirs = objective(&p, &q, &theirs_x);
            let mut natural = vec![0.0; n];
            natural[it] = resid
                .iter()
                .map(|r| r.iter().map(|v| v * v).sum::<f64>().sqrt())
                .fold(0.0, f64::max)
                * 1.05
                + 1e-2;
            for j in 0..k {
                natural[iv + j] = (-h[j]).max(0.0) + 1e-2;
            }
            let far: Vec<f64> = (0..n).map(|c| if c < it { 5.0 } else { -3.0 }).collect();
            let from = |start: Option<Start>| {
                solve(
                    &Program {
                        p: &p,
                        q: &q,
                        g: &g,
                        h: &h,
                        cone: &cone,
                        start,
                    },
                    1e-9,
                )
            };
            for start in [Some(&natural), Some(&far), None] {
                let x = from(start.map(|x| Start {
                    x,
                    floor: 1e-3,
                    mu: 25.0,
                }))
                .unwrap();
                let mine = objective(&p, &q, &x);
                assert!(
                    (mine - theirs).abs() < 1e-6 * (1.0 + theirs.abs()),
                    "{mine} vs {theirs}"
                );
            }
            let nan = {
                let mut x = natural.clone();
                x[0] = f64::NAN;
                x
            };
            for (x, floor, mu) in [
                (&natural[..n - 1], 1e-3, 25.0),
                (&nan[..], 1e-3, 25.0),
                (&natural[..], 0.0, 25.0),
                (&natural[..], 1e-3, -1.0),
            ] {
                assert_eq!(from(Some(Start { x, floor, mu })), Err(ConicFailure::Shape));
            }
        }
    }

    /// The in-place Cholesky factor and solve against a direct check A x = b.
    #[test]
    fn cholesky_solves_a_positive_definite_system() {
        let n = 9;
        let m: Vec<f64> = (0..n * n)
            .map(|i| ((i * 37 % 17) as f64 - 8.0) / 5.0)
            .collect();
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| m[k * n + i] * m[k * n + j]).sum::<f64>()
                    + if i == j { 1.0 } else { 0.0 };
            }
        }
        let b: Vec<f64> = (0..n).map(|i| i as f64 - 3.0).collect();
        let mut l = a.clone();
        assert!(cholesky(&mut l, n));
        let mut x = b.clone();
        cholesky_solve(&l, n, &mut x);
        for i in 0..n {
            let ax: f64 = (0..n).map(|j| a[i * n + j] * x[j]).sum();
            assert!((ax - b[i]).abs() < 1e-9, "row {i}: {ax} vs {}", b[i]);
        }
        // Not positive definite: refused.
        let mut bad = a.clone();
        bad[4 * n + 4] = -1.0;
        assert!(!cholesky(&mut bad, n));
        // Shapes that disagree are refused, not indexed out of bounds.
        let cone = Cone { l: 2, soc: vec![] };
        let prog = Program {
            p: &[1.0],
            q: &[0.0],
            g: &[vec![(3, 1.0)], vec![(0, -1.0)]],
            h: &[1.0, 1.0],
            cone: &cone,
            start: None,
        };
        assert_eq!(solve(&prog, 1e-8), Err(ConicFailure::Shape));
    }

    #[test]
    fn box_qp() {
        // min (x−3)² + (y+2)², |x|, |y| ≤ 1 → (1, −1).
        let p = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 2.0]));
        let q = [-6.0, 4.0];
        let g = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0]);
        let h = [1.0, 1.0, 1.0, 1.0];
        let x = solve_dense(&p, &q, &g, &h, &Cone { l: 4, soc: vec![] }, 1e-8).unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-6 && (x[1] + 1.0).abs() < 1e-6,
            "{x:?}"
        );
    }

    /// Random trust-region-like SOCPs (min t, ‖r_i + J_i x‖ ≤ t, box): the
    /// same optimum as Clarabel.
    #[test]
    fn agrees_with_clarabel_on_random_minimax_problems() {
        use clarabel::solver::SupportedConeT;
        let mut rnd = lcg(12345);
        for _ in 0..20 {
            let nx = 6;
            let n = nx + 1;
            let k = 5;
            let mut rows: Vec<Vec<f64>> = Vec::new();
            let mut h = Vec::new();
            box_rows(n, nx, 0.5, &mut rows, &mut h);
            for _ in 0..k {
                let mut r = vec![0.0; n];
                r[nx] = -1.0;
                rows.push(r);
                h.push(0.0);
                for _ in 0..3 {
                    let r: Vec<f64> = (0..n).map(|c| if c < nx { -rnd() } else { 0.0 }).collect();
                    rows.push(r);
                    h.push(rnd() * 3.0);
                }
            }
            let m = rows.len();
            let g = DMatrix::from_fn(m, n, |r, c| rows[r][c]);
            let mut q = vec![0.0; n];
            q[nx] = 1.0;
            let p = DMatrix::from_diagonal(&DVector::from_element(n, 1e-9));
            let cone = Cone {
                l: 2 * nx,
                soc: vec![4; k],
            };
            let x = solve_dense(&p, &q, &g, &h, &cone, 1e-8).unwrap();
            // Clarabel on the same data.
            let p_full: Vec<f64> = (0..n * n)
                .map(|i| if i / n == i % n { 1e-9 } else { 0.0 })
                .collect();
            let mut cones = vec![SupportedConeT::NonnegativeConeT(2 * nx)];
            cones.extend(std::iter::repeat_n(SupportedConeT::SecondOrderConeT(4), k));
            let t_ref = clarabel_x(&p_full, &q, &rows, &h, &cones)[nx];
            assert!(
                (x[nx] - t_ref).abs() < 1e-5 * (1.0 + t_ref.abs()),
                "{} vs {t_ref}",
                x[nx]
            );
        }
    }

    #[test]
    fn minimax_distance_to_points() {
        // min t s.t. ‖(x, y) − p_i‖ ≤ t for three points: the centre of the
        // smallest enclosing circle of (0,0), (2,0), (0,2) is (1,1), t = √2.
        let pts = [(0.0, 0.0), (2.0, 0.0), (0.0, 2.0)];
        let n = 3; // x, y, t
        let mut rows = Vec::new();
        let mut h = Vec::new();
        for (a, b) in pts {
            // (t, x − a, y − b) ∈ Q³:  s = h − G z with s = (t, x − a, y − b).
            rows.extend_from_slice(&[0.0, 0.0, -1.0]);
            h.push(0.0);
            rows.extend_from_slice(&[-1.0, 0.0, 0.0]);
            h.push(-a);
            rows.extend_from_slice(&[0.0, -1.0, 0.0]);
            h.push(-b);
        }
        let g = DMatrix::from_row_slice(9, n, &rows);
        let p = DMatrix::from_diagonal(&DVector::from_vec(vec![1e-9; 3]));
        let x = solve_dense(
            &p,
            &[0.0, 0.0, 1.0],
            &g,
            &h,
            &Cone {
                l: 0,
                soc: vec![3, 3, 3],
            },
            1e-8,
        )
        .unwrap();
        // t is first-order exact; the centre only to the square root of that.
        assert!((x[2] - 2f64.sqrt()).abs() < 1e-7, "{x:?}");
        assert!(
            (x[0] - 1.0).abs() < 1e-3 && (x[1] - 1.0).abs() < 1e-3,
            "{x:?}"
        );
    }
}
