//! A small dense conic solver for the calibrator's trust-region subproblems:
//!
//! ```text
//! minimise ½ xᵀPx + qᵀx   subject to   Gx + s = h,  s ∈ K,
//! K = R₊^l × Q^{m₁} × … × Q^{m_k}   (Q: second-order cones)
//! ```
//!
//! A primal-dual interior-point method with Nesterov–Todd scaling and
//! Mehrotra's predictor-corrector (the method of CVXOPT's `coneqp`,
//! Vandenberghe 2010), on dense matrices: the subproblems have ~20 variables
//! and ~90 cone rows, where a general sparse solver spends most of its time on
//! set-up. The caller falls back to Clarabel when this returns `None`.

use nalgebra::{DMatrix, DVector};

/// Why the solver gave up (the caller falls back to a general solver).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConicFailure {
    /// The reduced Newton system was not positive definite.
    Singular,
    /// No convergence within the iteration limit.
    MaxIterations,
    /// A non-finite value appeared.
    NotFinite,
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
    fn rows(&self) -> usize {
        self.l + self.soc.iter().sum::<usize>()
    }
    fn degree(&self) -> f64 {
        (self.l + self.soc.len()) as f64
    }
}

/// Per-block Nesterov–Todd scaling: `W` and `W⁻¹` (symmetric), dense per SOC.
struct Scaling {
    /// Nonnegative part: w_i = sqrt(s_i / z_i).
    d: Vec<f64>,
    /// SOC blocks: (W, W⁻¹).
    blocks: Vec<(DMatrix<f64>, DMatrix<f64>)>,
    /// SOC blocks: (η, v) with W = η (2vvᵀ − J).
    points: Vec<(f64, Vec<f64>)>,
}

fn soc_det(u: &[f64]) -> f64 {
    u[0] * u[0] - u[1..].iter().map(|v| v * v).sum::<f64>()
}

impl Scaling {
    fn new(c: &Cone, s: &[f64], z: &[f64]) -> Option<Scaling> {
        let d: Vec<f64> = (0..c.l).map(|i| (s[i] / z[i]).sqrt()).collect();
        let mut blocks = Vec::with_capacity(c.soc.len());
        let mut points = Vec::with_capacity(c.soc.len());
        let mut o = c.l;
        for &m in &c.soc {
            let (sb, zb) = (&s[o..o + m], &z[o..o + m]);
            let (ds, dz) = (soc_det(sb), soc_det(zb));
            if !(ds > 0.0 && dz > 0.0) {
                return None;
            }
            let (sn, zn) = (ds.sqrt(), dz.sqrt());
            let sbar: Vec<f64> = sb.iter().map(|v| v / sn).collect();
            let zbar: Vec<f64> = zb.iter().map(|v| v / zn).collect();
            let dot: f64 = sbar.iter().zip(&zbar).map(|(a, b)| a * b).sum();
            let gamma = ((1.0 + dot) / 2.0).sqrt();
            // w̄ = (s̄ + J z̄) / (2γ), J = diag(1, −1, …).
            let wbar: Vec<f64> = (0..m)
                .map(|k| (sbar[k] + if k == 0 { zbar[k] } else { -zbar[k] }) / (2.0 * gamma))
                .collect();
            let eta = (sn / zn).sqrt();
            // W² maps z to s: W² = η² (2 w̄w̄ᵀ − J), the quadratic representation of
            // w̄; W itself is that of its square root v = (w̄ + e) / √(2(w̄₀ + 1)).
            let scale = (2.0 * (wbar[0] + 1.0)).sqrt();
            let v: Vec<f64> = (0..m)
                .map(|k| (wbar[k] + if k == 0 { 1.0 } else { 0.0 }) / scale)
                .collect();
            let wbar = v;
            let mut w = DMatrix::zeros(m, m);
            let mut wi = DMatrix::zeros(m, m);
            let jw: Vec<f64> = (0..m)
                .map(|k| if k == 0 { wbar[0] } else { -wbar[k] })
                .collect();
            for a in 0..m {
                for b in 0..m {
                    let jab = if a == b {
                        if a == 0 {
                            1.0
                        } else {
                            -1.0
                        }
                    } else {
                        0.0
                    };
                    w[(a, b)] = eta * (2.0 * wbar[a] * wbar[b] - jab);
                    wi[(a, b)] = (2.0 * jw[a] * jw[b] - jab) / eta;
                }
            }
            blocks.push((w, wi));
            points.push((eta, wbar));
            o += m;
        }
        Some(Scaling { d, blocks, points })
    }

    /// y = W x (or W⁻¹ x).
    fn apply(&self, c: &Cone, x: &[f64], inverse: bool) -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        for i in 0..c.l {
            y[i] = if inverse {
                x[i] / self.d[i]
            } else {
                x[i] * self.d[i]
            };
        }
        let mut o = c.l;
        for (k, &m) in c.soc.iter().enumerate() {
            let mat = if inverse {
                &self.blocks[k].1
            } else {
                &self.blocks[k].0
            };
            for a in 0..m {
                y[o + a] = (0..m).map(|b| mat[(a, b)] * x[o + b]).sum();
            }
            o += m;
        }
        y
    }
}

/// u ∘ v, the Jordan product of the cone.
fn jordan(c: &Cone, u: &[f64], v: &[f64]) -> Vec<f64> {
    let mut y = vec![0.0; u.len()];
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
    y
}

/// x with λ ∘ x = y.
fn jordan_solve(c: &Cone, lambda: &[f64], y: &[f64]) -> Vec<f64> {
    let mut x = vec![0.0; y.len()];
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
    x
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

fn identity(c: &Cone) -> Vec<f64> {
    let mut e = vec![1.0; c.l];
    for &m in &c.soc {
        e.push(1.0);
        e.extend(std::iter::repeat_n(0.0, m - 1));
    }
    e
}

/// Moves `u` into the cone's interior: u + (1 + α) e where α is how far outside it is.
fn shift_inside(c: &Cone, u: &mut [f64]) {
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
        let e = identity(c);
        for (v, ek) in u.iter_mut().zip(e) {
            *v += (1.0 + worst.max(0.0)) * ek;
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Solves the cone program; returns x. `g` is row-major (rows × n).
pub fn solve(
    p: &DMatrix<f64>,
    q: &[f64],
    g: &DMatrix<f64>,
    h: &[f64],
    cone: &Cone,
    tolerance: f64,
) -> Result<Vec<f64>, ConicFailure> {
    let n = q.len();
    let rows = cone.rows();
    debug_assert_eq!(g.nrows(), rows);
    debug_assert_eq!(g.ncols(), n);
    let qv = DVector::from_column_slice(q);
    let hv = DVector::from_column_slice(h);
    // Nonzeros of each row of G, found once: the Newton matrix is assembled from them.
    let nz: Vec<Vec<(usize, f64)>> = (0..rows)
        .map(|r| {
            (0..n)
                .filter(|&c| g[(r, c)] != 0.0)
                .map(|c| (c, g[(r, c)]))
                .collect()
        })
        .collect();
    // G x and Gᵀ y through the nonzeros.
    let g_mul = |x: &DVector<f64>| -> DVector<f64> {
        DVector::from_iterator(
            rows,
            nz.iter()
                .map(|row| row.iter().map(|&(c, v)| v * x[c]).sum::<f64>()),
        )
    };
    let gt_mul = |y: &[f64]| -> DVector<f64> {
        let mut out = DVector::zeros(n);
        for (row, &yr) in nz.iter().zip(y) {
            if yr != 0.0 {
                for &(c, v) in row {
                    out[c] += v * yr;
                }
            }
        }
        out
    };
    // G_bᵀG_b of every second-order block, row-major.
    let soc_gram: Vec<Vec<f64>> = {
        let mut o = cone.l;
        cone.soc
            .iter()
            .map(|&sz| {
                let mut cmat = vec![0.0; n * n];
                for r in o..o + sz {
                    for &(i, gi) in &nz[r] {
                        for &(j, gj) in &nz[r] {
                            cmat[i * n + j] += gi * gj;
                        }
                    }
                }
                o += sz;
                cmat
            })
            .collect()
    };
    // Reduced Newton matrix for a scaling: P + Gᵀ W⁻² G, block by block, in a
    // flat row-major buffer (the inner loops vectorise).
    let p_flat: Vec<f64> = (0..n * n).map(|i| p[(i / n, i % n)]).collect();
    let reduced = |w: &Scaling| -> Result<nalgebra::Cholesky<f64, nalgebra::Dyn>, ConicFailure> {
        let mut m = p_flat.clone();
        for i in 0..cone.l {
            let wi = 1.0 / (w.d[i] * w.d[i]);
            for &(a, ga) in &nz[i] {
                let row = &mut m[a * n..(a + 1) * n];
                for &(b, gb) in &nz[i] {
                    row[b] += wi * ga * gb;
                }
            }
        }
        // SOC block b with W = η(2vvᵀ − J), vᵀJv = 1:
        // W⁻² = η⁻² (I + 4(vᵀv)(Jv)(Jv)ᵀ − 2(Jv)vᵀ − 2v(Jv)ᵀ), so
        // G_bᵀW⁻²G_b = η⁻² (C_b + 4(vᵀv) a aᵀ − 2(a bᵀ + b aᵀ)),
        // a = G_bᵀJv, b = G_bᵀv, C_b = G_bᵀG_b (fixed, computed once).
        let mut o = cone.l;
        let mut a = vec![0.0; n];
        let mut b = vec![0.0; n];
        for (k, &sz) in cone.soc.iter().enumerate() {
            let (eta, v) = &w.points[k];
            let c = 1.0 / (eta * eta);
            a.iter_mut().for_each(|x| *x = 0.0);
            b.iter_mut().for_each(|x| *x = 0.0);
            for r in 0..sz {
                let jv = if r == 0 { v[0] } else { -v[r] };
                for &(col, gv) in &nz[o + r] {
                    a[col] += jv * gv;
                    b[col] += v[r] * gv;
                }
            }
            let vv: f64 = v.iter().map(|x| x * x).sum();
            let four = 4.0 * vv;
            for (i, (row, cb)) in m.chunks_mut(n).zip(soc_gram[k].chunks(n)).enumerate() {
                let (ai, bi) = (a[i], b[i]);
                for j in 0..n {
                    row[j] += c * (cb[j] + four * ai * a[j] - 2.0 * (ai * b[j] + bi * a[j]));
                }
            }
            o += sz;
        }
        for k in 0..n {
            m[k * n + k] += 1e-13 * (1.0 + m[k * n + k].abs());
        }
        DMatrix::from_row_slice(n, n, &m)
            .cholesky()
            .ok_or(ConicFailure::Singular)
    };
    // Initial point (W = I): (P + GᵀG) x = −q + Gᵀh, s = h − Gx, z = Gx − h, shifted inside.
    let ones = Scaling {
        d: vec![1.0; cone.l],
        blocks: cone
            .soc
            .iter()
            .map(|&m| (DMatrix::identity(m, m), DMatrix::identity(m, m)))
            .collect(),
        // W = I is η = 1, v = e: 2eeᵀ − J = I.
        points: cone
            .soc
            .iter()
            .map(|&m| {
                (
                    1.0,
                    (0..m).map(|k| if k == 0 { 1.0 } else { 0.0 }).collect(),
                )
            })
            .collect(),
    };
    let chol = reduced(&ones)?;
    let mut x = chol.solve(&(-&qv + gt_mul(h)));
    let gx = g_mul(&x);
    let mut s: Vec<f64> = (0..rows).map(|i| h[i] - gx[i]).collect();
    let mut z: Vec<f64> = (0..rows).map(|i| gx[i] - h[i]).collect();
    shift_inside(cone, &mut s);
    shift_inside(cone, &mut z);
    let deg = cone.degree();
    // The best iterate seen (largest of the relative residuals and gap): near
    // the end the normal equations lose accuracy, and a point a little short of
    // the tolerance beats none.
    let mut best: Option<(f64, Vec<f64>)> = None;
    let give_up = |best: Option<(f64, Vec<f64>)>, why: ConicFailure| match best {
        Some((score, x)) if score < 100.0 * tolerance => Ok(x),
        _ => Err(why),
    };
    for _ in 0..60 {
        let xs: Vec<f64> = x.iter().copied().collect();
        let gx = g_mul(&x);
        let px = p * &x;
        let zv = DVector::from_column_slice(&z);
        // Residuals.
        let rx = -(&px + &qv + gt_mul(zv.as_slice()));
        let rz: Vec<f64> = (0..rows).map(|i| -(gx[i] + s[i] - h[i])).collect();
        let gap = dot(&s, &z);
        let mu = gap / deg;
        let pres = rz.iter().map(|v| v * v).sum::<f64>().sqrt() / (1.0 + hv.norm());
        let dres = rx.norm() / (1.0 + qv.norm());
        let pobj = 0.5 * dot(&xs, px.as_slice()) + dot(&xs, q);
        let rgap = gap.min(gap / (1.0 + pobj.abs()));
        let score = pres.max(dres).max(rgap);
        if score < tolerance {
            return Ok(xs);
        }
        if score.is_finite() && best.as_ref().is_none_or(|(b, _)| score < *b) {
            best = Some((score, xs.clone()));
        }
        if !(mu.is_finite() && pres.is_finite() && dres.is_finite()) {
            return give_up(best, ConicFailure::NotFinite);
        }
        let Some(w) = Scaling::new(cone, &s, &z) else {
            return give_up(best, ConicFailure::NotFinite);
        };
        let lambda = w.apply(cone, &z, false);
        let chol = match reduced(&w) {
            Ok(c) => c,
            Err(e) => return give_up(best, e),
        };
        // Solves the Newton system for a complementarity right-hand side ds
        // (λ ∘ (WΔz + W⁻¹Δs) = ds), returning (Δx, Δs, Δz).
        let newton = |ds: &[f64]| -> (DVector<f64>, Vec<f64>, Vec<f64>) {
            let lds = jordan_solve(cone, &lambda, ds);
            let wlds = w.apply(cone, &lds, false);
            // Δx from (P + GᵀW⁻²G)Δx = rx + GᵀW⁻²(rz − W(λ⋄ds)).
            let t: Vec<f64> = (0..rows).map(|i| rz[i] - wlds[i]).collect();
            let t = w.apply(cone, &w.apply(cone, &t, true), true);
            let dx = chol.solve(&(&rx + gt_mul(&t)));
            let gdx = g_mul(&dx);
            // Δz = W⁻²(GΔx + W(λ⋄ds) − rz); Δs = W(λ⋄ds) − W²Δz.
            let u: Vec<f64> = (0..rows).map(|i| gdx[i] + wlds[i] - rz[i]).collect();
            let dz = w.apply(cone, &w.apply(cone, &u, true), true);
            let w2dz = w.apply(cone, &w.apply(cone, &dz, false), false);
            let dsv: Vec<f64> = (0..rows).map(|i| wlds[i] - w2dz[i]).collect();
            (dx, dsv, dz)
        };
        // Predictor: ds = −λ∘λ.
        let ll = jordan(cone, &lambda, &lambda);
        let ds_aff: Vec<f64> = ll.iter().map(|v| -v).collect();
        let (_, dsa, dza) = newton(&ds_aff);
        let alpha_aff = max_step(cone, &s, &dsa, 1.0).min(max_step(cone, &z, &dza, 1.0));
        let sigma = (1.0 - alpha_aff).powi(3);
        // Corrector: ds = −λ∘λ − (W⁻¹Δs_a)∘(WΔz_a) + σμe.
        let wis = w.apply(cone, &dsa, true);
        let wz = w.apply(cone, &dza, false);
        let cross = jordan(cone, &wis, &wz);
        let e = identity(cone);
        let ds: Vec<f64> = (0..rows)
            .map(|i| -ll[i] - cross[i] + sigma * mu * e[i])
            .collect();
        let (dx, dsv, dz) = newton(&ds);
        let alpha =
            (0.99 * max_step(cone, &s, &dsv, 1e6).min(max_step(cone, &z, &dz, 1e6))).min(1.0);
        if !(alpha.is_finite() && alpha > 0.0) {
            return give_up(best, ConicFailure::NotFinite);
        }
        x += alpha * dx;
        for i in 0..rows {
            s[i] += alpha * dsv[i];
            z[i] += alpha * dz[i];
        }
    }
    give_up(best, ConicFailure::MaxIterations)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn box_qp() {
        // min (x−3)² + (y+2)², |x|, |y| ≤ 1 → (1, −1).
        let p = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 2.0]));
        let q = [-6.0, 4.0];
        let g = DMatrix::from_row_slice(4, 2, &[1.0, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, -1.0]);
        let h = [1.0, 1.0, 1.0, 1.0];
        let x = solve(&p, &q, &g, &h, &Cone { l: 4, soc: vec![] }, 1e-8).unwrap();
        assert!(
            (x[0] - 1.0).abs() < 1e-6 && (x[1] + 1.0).abs() < 1e-6,
            "{x:?}"
        );
    }

    /// Random trust-region-like SOCPs (min t, ‖r_i + J_i x‖ ≤ t, box): the
    /// same optimum as Clarabel.
    #[test]
    fn agrees_with_clarabel_on_random_minimax_problems() {
        use clarabel::algebra::CscMatrix;
        use clarabel::solver::{DefaultSettingsBuilder, DefaultSolver, IPSolver, SupportedConeT};
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        for _ in 0..20 {
            let nx = 6;
            let n = nx + 1;
            let k = 5;
            let mut rows: Vec<Vec<f64>> = Vec::new();
            let mut h = Vec::new();
            for i in 0..nx {
                for sign in [1.0, -1.0] {
                    let mut r = vec![0.0; n];
                    r[i] = sign;
                    rows.push(r);
                    h.push(0.5);
                }
            }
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
            let x = solve(&p, &q, &g, &h, &cone, 1e-8).unwrap();
            // Clarabel on the same data.
            let mut colptr = vec![0];
            let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
            for c in 0..n {
                for r in 0..m {
                    if rows[r][c] != 0.0 {
                        rowval.push(r);
                        nzval.push(rows[r][c]);
                    }
                }
                colptr.push(rowval.len());
            }
            let a = CscMatrix::new(m, n, colptr, rowval, nzval);
            let pc = CscMatrix::new(n, n, (0..=n).collect(), (0..n).collect(), vec![1e-9; n]);
            let mut cones = vec![SupportedConeT::NonnegativeConeT(2 * nx)];
            cones.extend(std::iter::repeat_n(SupportedConeT::SecondOrderConeT(4), k));
            let settings = DefaultSettingsBuilder::default()
                .verbose(false)
                .build()
                .unwrap();
            let mut sv = DefaultSolver::new(&pc, &q, &a, &h, &cones, settings).unwrap();
            sv.solve();
            let t_ref = sv.solution.x[nx];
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
        let x = solve(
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
