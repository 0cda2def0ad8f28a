//! The calibration problem of paper §5.2 (Eq. 10–11) and its solvers.
//!
//! Per grasp i of an object of length L_i, the index readings give the FF tip
//! F_i and pad normal z_I,i; the thumb's target is `F_i + L_i z_I,i`. The map gives
//! `θ_i = clamp(A (β̄_i − b))` (the robot clamps to its hardware limits), and
//!
//! ```text
//! Δd_i = | p_T(θ_i) − target_i |,     c_i = z_T(θ_i) · z_I,i ≤ −1/2.
//! ```
//!
//! **Minimax** minimises `max_i Δd_i` subject to the cones, in epigraph form
//! `min t  s.t. |r_i| ≤ t, c_i ≤ −1/2`, by sequential second-order-cone
//! programming: each step linearises the residual vectors `r_i` (Gauss–Newton, so
//! `|r_i + J_i s| ≤ t` stays a cone) and the cone constraints, inside an ∞-norm
//! trust region on scaled parameters, with elastic slacks on the cone constraints
//! under an exact L1 penalty so every subproblem is feasible. Steps are accepted
//! by the ratio of actual to predicted decrease of the merit
//! `max_i Δd_i + M Σ max(0, c_i + ½)`. **Least squares** is the same machinery
//! with `Σ |r_i + J_i s|²` (a QP). Subproblems are solved by the dense
//! interior-point solver of [`crate::conic`] (Clarabel when it gives up); the
//! model value at a step is computed from the step itself. Derivatives are analytic through the kinematics; a clamped joint has
//! zero derivative, which is the robot's own behaviour.
//!
//! Phases (see [`calibrate_from`]): a fast Levenberg–Marquardt phase from every
//! start on the problem with the joint clamps smoothed over 0.02 rad (one dense
//! 17 × 17 solve a step; the exact clamp makes it stall where joints meet their
//! limits), then the exact trust-region QP for least squares, then the exact
//! SOCP trust region for minimax from the least-squares result. Runs stop when
//! five iterations together gain less than `Options::stall` of the merit.

use std::time::Instant;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use glam::DVec3;
use rayon::prelude::*;

use crate::glove::{Grasp, Profile, Session};
use crate::hand::{Hand, HandChain};
use crate::mapping::{index_joints, ThumbMap, NOMINAL, N_PARAMS};

/// cos of the widest allowed angle between the pad normals (120°).
pub const CONE_COS: f64 = -0.5;
/// The fewest grasps a calibration accepts (17 parameters need 6 grasps of three
/// position equations each); the paper's protocol has nine.
pub const MIN_GRASPS: usize = 6;

/// What can go wrong setting up or solving a calibration.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CalibError {
    /// Too few grasps for 17 parameters.
    #[error("{file}: {found} grasp(s) of distinct objects; a calibration needs at least {needed} (the protocol has nine, 10–90 mm)")]
    TooFewGrasps {
        /// The session.
        file: String,
        /// How many it has.
        found: usize,
        /// How many are needed.
        needed: usize,
    },
    /// The hand lacks a chain the calibration needs.
    #[error("hand `{hand}` lacks chain `{chain}` (needs `thumb` with hardware limits and `ff`)")]
    Hand {
        /// The hand.
        hand: String,
        /// The chain.
        chain: String,
    },
    /// A number that must be finite is not.
    #[error("{what} is not finite")]
    NotFinite {
        /// What was not finite.
        what: String,
    },
    /// A calibration file is malformed.
    #[error("{file}: field `{field}`: {message}")]
    File {
        /// The file.
        file: String,
        /// The field.
        field: String,
        /// What is wrong.
        message: String,
    },
}

/// Which objective a calibration minimises.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Metric {
    /// `max_i Δd_i` (the paper's).
    Minimax,
    /// `Σ Δd_i²`.
    LeastSquares,
    /// No optimisation: the initial map from the glove profile.
    Initial,
}

impl Metric {
    /// The name used in files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Minimax => "minimax",
            Metric::LeastSquares => "least-squares",
            Metric::Initial => "initial",
        }
    }

    /// Parses a name of [`Metric::name`].
    pub fn parse(s: &str) -> Option<Metric> {
        match s {
            "minimax" => Some(Metric::Minimax),
            "least-squares" | "lsq" | "ls" => Some(Metric::LeastSquares),
            "initial" => Some(Metric::Initial),
            _ => None,
        }
    }
}

/// One grasp of the problem: what the index finger says, and the object.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// Object length, mm.
    pub object_mm: f64,
    /// Trial.
    pub trial: u32,
    /// Mean thumb readings β̄ (counts).
    pub beta: [f64; 4],
    /// FF joints FFJ4..FFJ1 (clamped, coupled).
    pub ff_joints: Vec<f64>,
    /// FF tip F_I, mm.
    pub ff_tip: DVec3,
    /// FF pad normal z_I.
    pub ff_normal: DVec3,
    /// Where the thumb tip should be: F_I + L z_I.
    pub target: DVec3,
}

/// The calibration problem for one session and one glove profile.
#[derive(Debug, Clone)]
pub struct Problem {
    /// The robot thumb (Table 2 with hardware limits).
    pub thumb: HandChain,
    /// The robot first finger.
    pub ff: HandChain,
    /// The grasps.
    pub targets: Vec<Target>,
    /// The hand's name.
    pub hand: String,
    /// The profile's name.
    pub glove: String,
}

/// Figures of one grasp under a map, for the pose the robot takes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct GraspReport {
    /// Object length, mm.
    pub object_mm: f64,
    /// Δd_i, mm.
    pub error_mm: f64,
    /// Angle between the pad normals, degrees.
    pub normal_angle_deg: f64,
    /// Normals 120°–180° apart.
    pub in_friction_cone: bool,
    /// Some thumb joint was clamped to a hardware limit.
    pub at_joint_limit: bool,
}

/// Per-grasp evaluation with derivatives with respect to the 17 parameters.
#[derive(Debug, Clone)]
struct Eval {
    r: DVec3,
    c: f64,
    /// d r / d x, 3 × 17 (rows x, y, z).
    dr: [[f64; N_PARAMS]; 3],
    /// d c / d x.
    dc: [f64; N_PARAMS],
}

impl Problem {
    /// Sets up the problem from a session's grasps.
    pub fn new(
        hand: &Hand,
        profile: &Profile,
        grasps: &[Grasp],
        file: &str,
    ) -> Result<Problem, CalibError> {
        let chain = |n: &str| {
            hand.chain(n).cloned().map_err(|_| CalibError::Hand {
                hand: hand.name.clone(),
                chain: n.into(),
            })
        };
        let thumb = chain("thumb")?;
        let ff = chain("ff")?;
        if thumb.chain.dof() != 5 || ff.chain.dof() != 4 {
            return Err(CalibError::Hand {
                hand: hand.name.clone(),
                chain: "thumb (5 joints) / ff (4 joints)".into(),
            });
        }
        let mut objects: Vec<f64> = grasps.iter().map(|g| g.object_mm).collect();
        objects.sort_by(f64::total_cmp);
        objects.dedup();
        if objects.len() < MIN_GRASPS {
            return Err(CalibError::TooFewGrasps {
                file: file.into(),
                found: objects.len(),
                needed: MIN_GRASPS,
            });
        }
        let targets = grasps
            .iter()
            .map(|g| target_of(profile, &ff, g))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Problem {
            thumb,
            ff,
            targets,
            hand: hand.name.clone(),
            glove: profile.name.clone(),
        })
    }

    /// Sets up the problem from a whole session.
    pub fn from_session(
        hand: &Hand,
        profile: &Profile,
        session: &Session,
        file: &str,
    ) -> Result<Problem, CalibError> {
        Problem::new(hand, profile, &session.grasps(), file)
    }

    /// The robot's thumb joints (model convention) for thumb readings.
    pub fn theta(&self, map: &ThumbMap, beta: &[f64; 4]) -> [f64; 5] {
        robot_theta(&self.thumb.chain, map, beta)
    }

    /// Figures of every grasp under a map.
    pub fn report(&self, map: &ThumbMap) -> Vec<GraspReport> {
        self.targets
            .iter()
            .map(|t| {
                let raw = map.apply(&t.beta);
                let th = self.theta(map, &t.beta);
                let (p, z) = self.thumb.chain.tip_and_normal(&th);
                let cos = z.dot(t.ff_normal).clamp(-1.0, 1.0);
                GraspReport {
                    object_mm: t.object_mm,
                    error_mm: (p - t.target).length(),
                    normal_angle_deg: cos.acos().to_degrees(),
                    in_friction_cone: cos <= CONE_COS + 1e-9,
                    at_joint_limit: raw.iter().zip(&th).any(|(a, b)| a != b),
                }
            })
            .collect()
    }

    fn eval(&self, map: &ThumbMap, t: &Target) -> Eval {
        self.eval_with(map, t, None)
    }

    /// The joints a map gives for a grasp and `dθ/d raw` per joint, with the
    /// clamp exact (`None`: what the robot does; the gain is 0 or 1) or
    /// smoothed over `Some(width)` radians (softplus on both limits; the gain is
    /// a sigmoid difference), which the fast phase uses so that it does not
    /// stall where a joint meets its limit.
    fn joints(&self, map: &ThumbMap, t: &Target, smooth: Option<f64>) -> ([f64; 5], [f64; 5]) {
        let raw = map.apply(&t.beta);
        let mut th = [0.0; 5];
        let mut gain = [0.0; 5];
        for (k, j) in self.thumb.chain.joints.iter().enumerate() {
            match smooth {
                None => {
                    th[k] = j.clamp(raw[k]);
                    gain[k] = if raw[k] > j.lower && raw[k] < j.upper {
                        1.0
                    } else {
                        0.0
                    };
                }
                Some(w) => {
                    let (a, b) = ((raw[k] - j.lower) / w, (raw[k] - j.upper) / w);
                    let (spa, sga) = softplus_sigmoid(a);
                    let (spb, sgb) = softplus_sigmoid(b);
                    th[k] = j.lower + w * (spa - spb);
                    gain[k] = sga - sgb;
                }
            }
        }
        (th, gain)
    }

    /// The residual `p − target` and the cone value `c` of a grasp (no derivatives).
    fn value_with(&self, map: &ThumbMap, t: &Target, smooth: Option<f64>) -> (DVec3, f64) {
        let (th, _) = self.joints(map, t, smooth);
        let (p, z) = self.thumb.chain.tip_and_normal(&th);
        (p - t.target, z.dot(t.ff_normal))
    }

    /// The residual, the cone value and their derivatives with respect to the
    /// 17 parameters, with the clamp as in [`Problem::joints`].
    fn eval_with(&self, map: &ThumbMap, t: &Target, smooth: Option<f64>) -> Eval {
        let (th, gain) = self.joints(map, t, smooth);
        let mut e = Eval {
            r: DVec3::ZERO,
            c: 0.0,
            dr: [[0.0; N_PARAMS]; 3],
            dc: [0.0; N_PARAMS],
        };
        // The thumb has five joints (checked in `Problem::new`).
        let mut dtip = [DVec3::ZERO; 5];
        let mut dnormal = [DVec3::ZERO; 5];
        let (tip, normal) = self.thumb.chain.jacobian_into(&th, &mut dtip, &mut dnormal);
        e.r = tip - t.target;
        e.c = normal.dot(t.ff_normal);
        let d = [
            t.beta[0] - map.b[0],
            t.beta[1] - map.b[1],
            t.beta[2] - map.b[2],
            t.beta[3] - map.b[3],
        ];
        // dθ_r/dx: row r < 4 reads a_r1..a_r3 (x[3r..3r+3]) times d, and
        // b_c (x[13 + c]) times −a_rc; row 4 reads a55 (x[12]) and b4.
        for r in 0..5 {
            if gain[r] == 0.0 {
                continue;
            }
            let dp = dtip[r] * gain[r];
            let dz = dnormal[r].dot(t.ff_normal) * gain[r];
            let mut add = |k: usize, v: f64| {
                e.dr[0][k] += dp.x * v;
                e.dr[1][k] += dp.y * v;
                e.dr[2][k] += dp.z * v;
                e.dc[k] += dz * v;
            };
            if r < 4 {
                for c in 0..3 {
                    add(3 * r + c, d[c]);
                    add(13 + c, -map.a[r][c]);
                }
            } else {
                add(12, d[3]);
                add(16, -map.a[4][3]);
            }
        }
        e
    }

    /// Distance errors and cone values `c_i` under a map.
    pub fn residuals(&self, map: &ThumbMap) -> (Vec<f64>, Vec<f64>) {
        self.targets
            .iter()
            .map(|t| {
                let (r, c) = self.value_with(map, t, None);
                (r.length(), c)
            })
            .unzip()
    }

    /// `Δd_i`, `c_i` and their gradients with respect to the 17 parameters (the
    /// derivatives the solvers use; public for the derivative tests).
    pub fn gradients(&self, map: &ThumbMap) -> Vec<(f64, [f64; N_PARAMS], f64, [f64; N_PARAMS])> {
        self.targets
            .iter()
            .map(|t| {
                let e = self.eval(map, t);
                let d = e.r.length();
                let mut gd = [0.0; N_PARAMS];
                if d > 0.0 {
                    for (k, g) in gd.iter_mut().enumerate() {
                        *g = (e.r.x * e.dr[0][k] + e.r.y * e.dr[1][k] + e.r.z * e.dr[2][k]) / d;
                    }
                }
                (d, gd, e.c, e.dc)
            })
            .collect()
    }

    /// The initial map for a profile (the manual's calibration through the
    /// documented nominal correspondence).
    pub fn initial_map(profile: &Profile) -> ThumbMap {
        NOMINAL.initial_map(profile)
    }
}

/// softplus `ln(1 + eᶻ)` and its derivative, the logistic sigmoid, from one
/// exponential; past |z| = 40 both are their limits to within 1e-17.
fn softplus_sigmoid(z: f64) -> (f64, f64) {
    if z > 40.0 {
        return (z, 1.0);
    }
    if z < -40.0 {
        return (0.0, 0.0);
    }
    // e = e^(−|z|) ∈ (0, 1]: no overflow on either side.
    let e = (-z.abs()).exp();
    let sp = z.max(0.0) + e.ln_1p();
    let sig = if z >= 0.0 {
        1.0 / (1.0 + e)
    } else {
        e / (1.0 + e)
    };
    (sp, sig)
}

/// `clamp(A (β − b))`: the Table 2 joints the robot takes for thumb readings.
pub fn robot_theta(thumb: &crate::kinematics::Chain, map: &ThumbMap, beta: &[f64; 4]) -> [f64; 5] {
    let t = map.apply(beta);
    let mut out = [0.0; 5];
    for (k, j) in thumb.joints.iter().enumerate() {
        out[k] = j.clamp(t[k]);
    }
    out
}

fn target_of(profile: &Profile, ff: &HandChain, g: &Grasp) -> Result<Target, CalibError> {
    if !(g.object_mm.is_finite() && g.thumb.iter().chain(&g.index).all(|v| v.is_finite())) {
        return Err(CalibError::NotFinite {
            what: format!("grasp of {} mm (line {})", g.object_mm, g.first_line),
        });
    }
    let q = index_joints(profile, ff, &g.index);
    let (f, z) = ff.chain.tip_and_normal(&q);
    Ok(Target {
        object_mm: g.object_mm,
        trial: g.trial,
        beta: g.thumb,
        ff_joints: q,
        ff_tip: f,
        ff_normal: z,
        target: f + g.object_mm * z,
    })
}

/// Solver settings.
#[derive(Debug, Clone)]
pub struct Options {
    /// Outer iterations per start.
    pub max_iterations: usize,
    /// Penalty on cone violation (mm per unit of cos, for minimax; squared for
    /// least squares).
    pub penalty: f64,
    /// Deterministic restarts besides the initial map.
    pub restarts: usize,
    /// Stop when the predicted decrease of the merit falls below this share of it.
    pub tolerance: f64,
    /// Stop when the last few iterations together gained less than this share of
    /// the merit (see `STALL_WINDOW`).
    pub stall: f64,
    /// The smallest angle between the pad normals the solver accepts, degrees:
    /// 120° is the paper's friction cone (Eq. 10–11); a larger value asks for
    /// better-opposed pads at some cost in distance. Reports still flag the
    /// paper's 120° cone.
    pub min_normal_angle_deg: f64,
}

impl Options {
    /// cos of [`Options::min_normal_angle_deg`]: the bound on `z_T · z_I`.
    pub fn cone_cos(&self) -> f64 {
        self.min_normal_angle_deg.to_radians().cos()
    }
}

impl Default for Options {
    fn default() -> Self {
        Options {
            max_iterations: 60,
            penalty: 200.0,
            restarts: 2,
            tolerance: 1e-6,
            stall: 1e-3,
            min_normal_angle_deg: 120.0,
        }
    }
}

/// A finished calibration.
#[derive(Debug, Clone)]
pub struct Calibration {
    /// What was minimised.
    pub metric: Metric,
    /// The hand's name.
    pub hand: String,
    /// The glove profile's name.
    pub glove: String,
    /// The calibrated map.
    pub map: ThumbMap,
    /// Where the solver started.
    pub initial: ThumbMap,
    /// `max_i Δd_i`, mm.
    pub worst_error_mm: f64,
    /// `sqrt(mean Δd_i²)`, mm.
    pub rms_error_mm: f64,
    /// Per grasp.
    pub grasps: Vec<GraspReport>,
    /// Wall time of the solve, ms.
    pub solve_ms: f64,
    /// Outer iterations taken (all starts).
    pub iterations: usize,
}

impl Calibration {
    /// Grasps whose normals are outside the friction cone.
    pub fn outside_cone(&self) -> Vec<f64> {
        self.grasps
            .iter()
            .filter(|g| !g.in_friction_cone)
            .map(|g| g.object_mm)
            .collect()
    }
}

fn summarize(
    p: &Problem,
    metric: Metric,
    map: ThumbMap,
    initial: ThumbMap,
    ms: f64,
    iters: usize,
) -> Calibration {
    let grasps = p.report(&map);
    let worst = grasps.iter().map(|g| g.error_mm).fold(0.0, f64::max);
    let rms = (grasps.iter().map(|g| g.error_mm * g.error_mm).sum::<f64>()
        / grasps.len().max(1) as f64)
        .sqrt();
    Calibration {
        metric,
        hand: p.hand.clone(),
        glove: p.glove.clone(),
        map,
        initial,
        worst_error_mm: worst,
        rms_error_mm: rms,
        grasps,
        solve_ms: ms,
        iterations: iters,
    }
}

/// Parameter scales: A entries in 0.01 rad/count, b entries in 10 counts. The
/// trust region lives in these units.
const SCALE: [f64; N_PARAMS] = [
    0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 0.01, 10.0, 10.0, 10.0,
    10.0,
];

/// The cone penalty a metric's merit uses: least squares works in mm², so its
/// penalty is larger by the typical squared-to-plain ratio.
fn penalty_for(metric: Metric, o: &Options) -> f64 {
    if metric == Metric::LeastSquares {
        o.penalty * 50.0
    } else {
        o.penalty
    }
}

fn merit(p: &Problem, map: &ThumbMap, metric: Metric, o: &Options) -> f64 {
    merit_parts(p, map, metric, o).0
}

/// The merit and the total cone violation it includes.
fn merit_parts(p: &Problem, map: &ThumbMap, metric: Metric, o: &Options) -> (f64, f64) {
    let penalty = penalty_for(metric, o);
    let cone = solver_cone(o);
    let (d, c) = p.residuals(map);
    let viol: f64 = c.iter().map(|c| (c - cone).max(0.0)).sum();
    let value = match metric {
        Metric::LeastSquares => d.iter().map(|v| v * v).sum::<f64>() + penalty * viol,
        _ => d.iter().copied().fold(0.0, f64::max) + penalty * viol,
    };
    (value, viol)
}

/// The exact solvers aim this far (in cos, about 0.003°) inside the cone: the
/// penalty leaves violations of order 1e-5 at convergence, and a calibration
/// reported at 119.999° would be flagged as outside the cone it was asked for.
const FEASIBILITY_MARGIN: f64 = 5e-5;

/// The bound on `z_T · z_I` the exact solvers use.
fn solver_cone(o: &Options) -> f64 {
    o.cone_cos() - FEASIBILITY_MARGIN
}

/// How close (in cos) to its bound a cone must be to enter a subproblem.
const NEAR_CONE: f64 = 0.25;

/// Solves the linearised subproblem; returns the step (scaled) and the model's
/// merit value at it.
fn subproblem(evals: &[Eval], metric: Metric, o: &Options, radius: f64) -> Option<(Vec<f64>, f64)> {
    let penalty = penalty_for(metric, o);
    let ns = N_PARAMS;
    let minimax = metric == Metric::Minimax;
    // Only cones near their bound get a linearised row and a slack: a far one
    // cannot be reached inside the trust region's first steps, and the merit
    // (which counts every cone) rejects any step that does reach it.
    let near: Vec<usize> = (0..evals.len())
        .filter(|&k| evals[k].c > solver_cone(o) - NEAR_CONE)
        .collect();
    let m = near.len();
    // Variables: s (17), [t], v (one per near cone).
    let it = ns;
    let iv = if minimax { ns + 1 } else { ns };
    let n = iv + m;
    // Scaled Jacobians.
    let jr: Vec<[[f64; N_PARAMS]; 3]> = evals
        .iter()
        .map(|e| {
            let mut j = e.dr;
            for row in &mut j {
                for (k, v) in row.iter_mut().enumerate() {
                    *v *= SCALE[k];
                }
            }
            j
        })
        .collect();
    let jc: Vec<[f64; N_PARAMS]> = evals
        .iter()
        .map(|e| {
            let mut g = e.dc;
            for (k, v) in g.iter_mut().enumerate() {
                *v *= SCALE[k];
            }
            g
        })
        .collect();

    // Objective.
    let mut q = vec![0.0; n];
    for k in 0..m {
        q[iv + k] = penalty;
    }
    let mut p_dense = vec![vec![0.0; ns]; ns];
    if minimax {
        q[it] = 1.0;
        // A tiny proximal term keeps the step unique where the LP is flat.
        for (k, row) in p_dense.iter_mut().enumerate() {
            row[k] = 1e-9;
        }
    } else {
        // Σ |r + J s|² = sᵀ(ΣJᵀJ)s + 2(ΣJᵀr)ᵀs + const; the solvers minimise ½sᵀPs + qᵀs.
        for (e, j) in evals.iter().zip(&jr) {
            let r = [e.r.x, e.r.y, e.r.z];
            for a in 0..ns {
                for b in 0..ns {
                    p_dense[a][b] +=
                        2.0 * (j[0][a] * j[0][b] + j[1][a] * j[1][b] + j[2][a] * j[2][b]);
                }
                q[a] += 2.0 * (j[0][a] * r[0] + j[1][a] * r[1] + j[2][a] * r[2]);
            }
        }
        for (k, row) in p_dense.iter_mut().enumerate() {
            row[k] += 1e-9;
        }
    }
    // Constraint rows: A z + s = b, s ∈ K.
    let mut rows: Vec<Vec<(usize, f64)>> = Vec::new();
    let mut rhs: Vec<f64> = Vec::new();
    // Nonnegative cone: cone linearisations, slack ≥ 0, trust region.
    for (slot, &k) in near.iter().enumerate() {
        let mut row: Vec<(usize, f64)> = (0..ns)
            .filter(|&i| jc[k][i] != 0.0)
            .map(|i| (i, jc[k][i]))
            .collect();
        row.push((iv + slot, -1.0));
        rows.push(row);
        rhs.push(solver_cone(o) - evals[k].c);
    }
    for k in 0..m {
        rows.push(vec![(iv + k, -1.0)]);
        rhs.push(0.0);
    }
    for i in 0..ns {
        rows.push(vec![(i, 1.0)]);
        rhs.push(radius);
        rows.push(vec![(i, -1.0)]);
        rhs.push(radius);
    }
    let n_nonneg = rows.len();
    let mut cones = vec![SupportedConeT::NonnegativeConeT(n_nonneg)];
    if minimax {
        // (t, r + J s) ∈ SOC:  s_c = b − A z with A = −[e_t; J], b = [0; r].
        for (e, j) in evals.iter().zip(&jr) {
            rows.push(vec![(it, -1.0)]);
            rhs.push(0.0);
            let r = [e.r.x, e.r.y, e.r.z];
            for c in 0..3 {
                rows.push(
                    (0..ns)
                        .filter(|&i| j[c][i] != 0.0)
                        .map(|i| (i, -j[c][i]))
                        .collect(),
                );
                rhs.push(r[c]);
            }
            cones.push(SupportedConeT::SecondOrderConeT(4));
        }
    }
    let z = match dense_solve(
        &p_dense,
        &q,
        &rows,
        &rhs,
        n_nonneg,
        minimax.then_some(evals.len()),
        n,
    ) {
        Some(z) => z,
        None => {
            // P: upper triangle in CSC.
            let mut pcols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
            for (b, col) in pcols.iter_mut().enumerate().take(ns) {
                for (a, row) in p_dense.iter().enumerate().take(b + 1) {
                    if row[b] != 0.0 {
                        col.push((a, row[b]));
                    }
                }
            }
            clarabel_solve(&pcols, &q, &rows, &rhs, &cones, n)?
        }
    };
    let s: Vec<f64> = z[..ns].to_vec();
    // Model merit at the step, from the step itself (not the solver's epigraph
    // variable), so that an inexact solve can only slow the trust region down.
    let viol: f64 = near
        .iter()
        .map(|&k| {
            let lin = evals[k].c + (0..ns).map(|i| jc[k][i] * s[i]).sum::<f64>();
            (lin - solver_cone(o)).max(0.0)
        })
        .sum();
    let lin_norms = evals.iter().zip(&jr).map(|(e, j)| {
        let mut v = [e.r.x, e.r.y, e.r.z];
        for (c, vc) in v.iter_mut().enumerate() {
            *vc += (0..ns).map(|i| j[c][i] * s[i]).sum::<f64>();
        }
        v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
    });
    let model = if minimax {
        lin_norms.fold(0.0f64, |a, v| a.max(v.sqrt()))
    } else {
        lin_norms.sum()
    };
    Some((s, model + penalty * viol))
}

/// The subproblem through the interior-point solver of [`crate::conic`]:
/// `p_dense` covers the first `N_PARAMS` variables, `rows` are `A z + s = b`
/// with `n_nonneg` nonnegative rows and then, for minimax, `socs` cones of 4.
fn dense_solve(
    p_dense: &[Vec<f64>],
    q: &[f64],
    rows: &[Vec<(usize, f64)>],
    rhs: &[f64],
    n_nonneg: usize,
    socs: Option<usize>,
    n: usize,
) -> Option<Vec<f64>> {
    let mut p = vec![0.0; n * n];
    for (a, row) in p_dense.iter().enumerate() {
        p[a * n..a * n + row.len()].copy_from_slice(row);
    }
    let cone = crate::conic::Cone {
        l: n_nonneg,
        soc: vec![4; socs.unwrap_or(0)],
    };
    let prog = crate::conic::Program {
        p: &p,
        q,
        g: rows,
        h: rhs,
        cone: &cone,
    };
    crate::conic::solve(&prog, SUBPROBLEM_TOLERANCE).ok()
}

/// The subproblem through Clarabel (the fallback).
fn clarabel_solve(
    pcols: &[Vec<(usize, f64)>],
    q: &[f64],
    rows: &[Vec<(usize, f64)>],
    rhs: &[f64],
    cones: &[SupportedConeT<f64>],
    n: usize,
) -> Option<Vec<f64>> {
    let a = csc_from_rows(rows, n);
    let pm = csc_from_cols(pcols, n);
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(100)
        .tol_gap_abs(1e-6)
        .tol_gap_rel(1e-6)
        .tol_feas(1e-7)
        .presolve_enable(false)
        .build()
        .ok()?;
    let mut solver = DefaultSolver::new(&pm, q, &a, rhs, cones, settings).ok()?;
    solver.solve();
    match solver.solution.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => Some(solver.solution.x.clone()),
        _ => None,
    }
}

fn csc_from_rows(rows: &[Vec<(usize, f64)>], n: usize) -> CscMatrix<f64> {
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n];
    for (r, row) in rows.iter().enumerate() {
        for &(c, v) in row {
            cols[c].push((r, v));
        }
    }
    let mut m = csc_from_cols(&cols, n);
    m.m = rows.len();
    m
}

fn csc_from_cols(cols: &[Vec<(usize, f64)>], nrows: usize) -> CscMatrix<f64> {
    let mut colptr = vec![0usize];
    let mut rowval = Vec::new();
    let mut nzval = Vec::new();
    for col in cols {
        let mut c = col.clone();
        c.sort_by_key(|e| e.0);
        for (r, v) in c {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(nrows, cols.len(), colptr, rowval, nzval)
}

/// Relative accuracy of the subproblem solves: the trust region reads the
/// model's value from the step itself, so a looser solve can only slow it
/// down, and 1e-6 saves a sixth of the interior-point iterations of 1e-7.
const SUBPROBLEM_TOLERANCE: f64 = 1e-6;

/// First trust radius (scaled units) of the least-squares polish: it starts
/// from the converged fast phase, where only small steps pay.
const POLISH_RADIUS: f64 = 0.01;

/// First trust radius of the minimax run from the least-squares optimum (a
/// radius of 1 was rejected twice in a row on typical sessions).
const MINIMAX_RADIUS: f64 = 0.1;

/// Iterations the stall test looks back over.
const STALL_WINDOW: usize = 3;

/// One trust-region run from a start; returns the map and the iterations used.
fn run(
    p: &Problem,
    start: ThumbMap,
    metric: Metric,
    o: &Options,
    radius0: f64,
) -> (ThumbMap, usize) {
    let mut map = start;
    let (mut phi, mut viol) = merit_parts(p, &map, metric, o);
    let mut radius = radius0;
    let mut iters = 0;
    // Merit after each iteration, for the stall test below.
    let mut history: Vec<f64> = Vec::with_capacity(o.max_iterations);
    for _ in 0..o.max_iterations {
        iters += 1;
        // Past the fast phase, steps that move a joint across its clamp are
        // alternately rejected and accepted and the merit creeps: stop when the
        // last `STALL_WINDOW` iterations gained less than `o.stall` of it, and
        // no cone is violated (a violation is worth its iterations).
        if viol == 0.0
            && history.len() >= STALL_WINDOW
            && history[history.len() - STALL_WINDOW] - phi < o.stall * phi.abs().max(1e-12)
        {
            break;
        }
        history.push(phi);
        let evals: Vec<Eval> = p.targets.iter().map(|t| p.eval(&map, t)).collect();
        let Some((s, model)) = subproblem(&evals, metric, o, radius) else {
            radius *= 0.25;
            if radius < 1e-9 {
                break;
            }
            continue;
        };
        let predicted = phi - model;
        if predicted <= o.tolerance * (1.0 + phi) {
            break;
        }
        let mut x = map.params();
        for k in 0..N_PARAMS {
            x[k] += SCALE[k] * s[k];
        }
        let trial = ThumbMap::from_params(&x);
        let (phi_new, viol_new) = merit_parts(p, &trial, metric, o);
        let rho = (phi - phi_new) / predicted;
        let step = s.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        if rho > 1e-4 && phi_new.is_finite() {
            map = trial;
            phi = phi_new;
            viol = viol_new;
            if rho > 0.75 && step > 0.9 * radius {
                radius = (radius * 2.0).min(50.0);
            }
        }
        if rho < 0.25 {
            radius = 0.25 * step.min(radius);
            if radius < 1e-9 {
                break;
            }
        }
    }
    (map, iters)
}

/// Deterministic restarts: the start, and the start with the A block scaled and
/// the offsets shifted, alternately up and down.
fn starts(initial: &ThumbMap, restarts: usize) -> Vec<ThumbMap> {
    let mut out = vec![*initial];
    for k in 0..restarts {
        let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
        let mag = 1.0 + (k / 2) as f64;
        let mut m = *initial;
        for row in m.a.iter_mut() {
            for v in row.iter_mut() {
                *v *= 1.0 + sign * 0.15 * mag;
            }
        }
        for (c, b) in m.b.iter_mut().enumerate() {
            *b += sign * mag * if c % 2 == 0 { 8.0 } else { -8.0 };
        }
        out.push(m);
    }
    out
}

/// Levenberg–Marquardt on weighted position residuals with the cone as a
/// quadratic penalty aimed `CONE_MARGIN` inside it: `Σ w_i |r_i|² + W Σ
/// max(0, c_i − cone + margin)²`. Each step is one dense 17 × 17 solve, so a run
/// costs tens of microseconds; it is the fast phase before the exact trust-region
/// polish. Returns the map and the steps taken.
fn lm(
    p: &Problem,
    start: ThumbMap,
    weights: &[f64],
    o: &Options,
    max_steps: usize,
    wc: f64,
) -> (ThumbMap, usize) {
    use crate::conic::dot4;
    const NN: usize = N_PARAMS * N_PARAMS;
    // Four rows per grasp (x, y, z, cone), padded for the inner products.
    let rb = (4 * p.targets.len()).div_ceil(4) * 4;
    let cone = o.cone_cos() - CONE_MARGIN;
    // Evaluates every grasp with derivatives: fills the stacked rows √w J
    // (scaled, column by column: jt[k * rb + row]) and residuals √w r, and
    // returns the cost Σ w |r|² + W Σ max(0, c − cone)² = |rv|². A trial is
    // evaluated this way too, so that an accepted one brings its Jacobian along.
    let fill = |m: &ThumbMap, jt: &mut [f64], rv: &mut [f64]| -> f64 {
        let swc = wc.sqrt();
        for (i, (t, &w)) in p.targets.iter().zip(weights).enumerate() {
            let e = p.eval_with(m, t, Some(SMOOTH_CLAMP));
            let sw = w.sqrt();
            let r = [e.r.x, e.r.y, e.r.z];
            for c in 0..3 {
                let row = 4 * i + c;
                rv[row] = sw * r[c];
                for k in 0..N_PARAMS {
                    jt[k * rb + row] = sw * e.dr[c][k] * SCALE[k];
                }
            }
            let viol = e.c - cone;
            let row = 4 * i + 3;
            let on = if viol > 0.0 { swc } else { 0.0 };
            rv[row] = on * viol;
            for k in 0..N_PARAMS {
                jt[k * rb + row] = on * e.dc[k] * SCALE[k];
            }
        }
        dot4(rv, rv)
    };
    let mut jt = vec![0.0; N_PARAMS * rb];
    let mut rv = vec![0.0; rb];
    let mut jt_trial = jt.clone();
    let mut rv_trial = rv.clone();
    let mut map = start;
    let mut cost = fill(&map, &mut jt, &mut rv);
    let mut lambda = 1e-3;
    let mut steps = 0;
    while steps < max_steps {
        steps += 1;
        // Gauss–Newton: h = Σ w JᵀJ (lower triangle, row-major), g = Σ w Jᵀr.
        let mut h = [0.0; NN];
        let mut g = [0.0; N_PARAMS];
        for b in 0..N_PARAMS {
            let cb = &jt[b * rb..(b + 1) * rb];
            g[b] = dot4(cb, &rv);
            for a in 0..=b {
                h[b * N_PARAMS + a] = dot4(cb, &jt[a * rb..(a + 1) * rb]);
            }
        }
        let mut improved = false;
        for _ in 0..12 {
            let mut a = h;
            for k in 0..N_PARAMS {
                a[k * N_PARAMS + k] += lambda * h[k * N_PARAMS + k].max(1e-9) + 1e-12;
            }
            if !cholesky_fixed(&mut a) {
                lambda *= 10.0;
                continue;
            }
            let mut step = g.map(|v| -v);
            cholesky_solve_fixed(&a, &mut step);
            let mut x = map.params();
            for k in 0..N_PARAMS {
                x[k] += SCALE[k] * step[k];
            }
            let trial = ThumbMap::from_params(&x);
            let c_new = fill(&trial, &mut jt_trial, &mut rv_trial);
            if c_new < cost {
                let gain = cost - c_new;
                map = trial;
                cost = c_new;
                std::mem::swap(&mut jt, &mut jt_trial);
                std::mem::swap(&mut rv, &mut rv_trial);
                lambda = (lambda * 0.3).max(1e-9);
                improved = gain > 1e-10 * (1.0 + cost);
                break;
            }
            lambda *= 8.0;
        }
        if !improved {
            break;
        }
    }
    (map, steps)
}

/// [`crate::conic::cholesky`] for the 17 × 17 Gauss–Newton matrix: with the
/// size known the loops unroll and lose their bounds checks.
fn cholesky_fixed(a: &mut [f64; N_PARAMS * N_PARAMS]) -> bool {
    const N: usize = N_PARAMS;
    for j in 0..N {
        let mut d = a[j * N + j];
        for p in 0..j {
            d -= a[j * N + p] * a[j * N + p];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let ljj = d.sqrt();
        a[j * N + j] = ljj;
        for i in j + 1..N {
            let mut s = a[i * N + j];
            for p in 0..j {
                s -= a[i * N + p] * a[j * N + p];
            }
            a[i * N + j] = s / ljj;
        }
    }
    true
}

/// [`crate::conic::cholesky_solve`] for a factor from [`cholesky_fixed`].
fn cholesky_solve_fixed(l: &[f64; N_PARAMS * N_PARAMS], b: &mut [f64; N_PARAMS]) {
    const N: usize = N_PARAMS;
    for i in 0..N {
        let mut s = b[i];
        for p in 0..i {
            s -= l[i * N + p] * b[p];
        }
        b[i] = s / l[i * N + i];
    }
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in i + 1..N {
            s -= l[k * N + i] * b[k];
        }
        b[i] = s / l[i * N + i];
    }
}

/// Width of the fast phase's smoothed joint clamp, radians.
const SMOOTH_CLAMP: f64 = 0.02;

/// The cone penalty of the fast phase aims this far (in cos) inside the cone, so
/// that its small residual violation lands inside the real one.
const CONE_MARGIN: f64 = 2e-3;
/// Weight of the fast phase's cone penalty, mm² per unit of cos².
const LM_CONE_WEIGHT: f64 = 1e6;

/// Calibrates with a metric from a given initial map.
///
/// Least squares: Levenberg–Marquardt from every start (cheap: one dense
/// 17 × 17 solve a step), then the exact trust-region QP from the best. Minimax:
/// the exact SOCP trust region from the least-squares result; since it never
/// raises the merit, the worst error is never above least squares'. (A p-norm
/// reweighting phase between the two was tried and found worse local optima.)
pub fn calibrate_from(p: &Problem, metric: Metric, initial: ThumbMap, o: &Options) -> Calibration {
    let t0 = Instant::now();
    if metric == Metric::Initial {
        return summarize(p, metric, initial, initial, 0.0, 0);
    }
    let mut iters = 0;
    let pick = |runs: Vec<(ThumbMap, usize)>, metric: Metric, iters: &mut usize| {
        let mut best: Option<(ThumbMap, f64)> = None;
        for (m, it) in runs {
            *iters += it;
            let f = merit(p, &m, metric, o);
            if best.as_ref().is_none_or(|(_, bf)| f < *bf) {
                best = Some((m, f));
            }
        }
        best.map(|b| b.0)
    };
    let ones = vec![1.0; p.targets.len()];
    // Least squares: fast phase from every start, polish the best.
    let fast: Vec<(ThumbMap, usize)> = starts(&initial, o.restarts)
        .par_iter()
        .map(|s| {
            // Continuation on the cone penalty: positions first, then the cone
            // ever more firmly, so a start far outside a tight cone is not dragged
            // straight into a poor region by the penalty.
            let mut m = *s;
            let mut steps = 0;
            for wc in [0.0, LM_CONE_WEIGHT] {
                let (next, k) = lm(p, m, &ones, o, o.max_iterations, wc);
                m = next;
                steps += k;
            }
            (m, steps)
        })
        .collect();
    let ls_fast = pick(fast, Metric::LeastSquares, &mut iters).unwrap_or(initial);
    let (ls, it) = run(p, ls_fast, Metric::LeastSquares, o, POLISH_RADIUS);
    iters += it;
    let map = if metric == Metric::LeastSquares {
        ls
    } else {
        let (mm, it) = run(p, ls, Metric::Minimax, o, MINIMAX_RADIUS);
        iters += it;
        mm
    };
    let ms = t0.elapsed().as_secs_f64() * 1e3;
    summarize(p, metric, map, initial, ms, iters)
}

/// Calibrates with a metric from the profile's initial map.
pub fn calibrate(p: &Problem, profile: &Profile, metric: Metric, o: &Options) -> Calibration {
    calibrate_from(p, metric, Problem::initial_map(profile), o)
}

/// The format tag of a calibration file.
pub const CALIBRATION_FORMAT: &str = "glovemap-calibration/1";

#[derive(serde::Serialize, serde::Deserialize)]
struct MapJson {
    #[serde(rename = "A")]
    a: [[f64; 4]; 5],
    b: [f64; 4],
}

#[derive(serde::Serialize, serde::Deserialize)]
struct CalibrationJson {
    format: String,
    metric: String,
    hand: String,
    glove: String,
    #[serde(rename = "A")]
    a: [[f64; 4]; 5],
    b: [f64; 4],
    initial: MapJson,
    worst_error_mm: f64,
    rms_error_mm: f64,
    grasps: Vec<GraspReport>,
    solve_ms: f64,
    #[serde(default)]
    iterations: usize,
    #[serde(default)]
    cone_satisfied: bool,
}

impl Calibration {
    /// The calibration file of FORMATS.md, as pretty JSON.
    pub fn to_json(&self) -> String {
        let j = CalibrationJson {
            format: CALIBRATION_FORMAT.into(),
            metric: self.metric.name().into(),
            hand: self.hand.clone(),
            glove: self.glove.clone(),
            a: self.map.a,
            b: self.map.b,
            initial: MapJson {
                a: self.initial.a,
                b: self.initial.b,
            },
            worst_error_mm: self.worst_error_mm,
            rms_error_mm: self.rms_error_mm,
            grasps: self.grasps.clone(),
            solve_ms: self.solve_ms,
            iterations: self.iterations,
            cone_satisfied: self.grasps.iter().all(|g| g.in_friction_cone),
        };
        // Serialising plain numbers and strings cannot fail.
        serde_json::to_string_pretty(&j).unwrap_or_default() + "\n"
    }

    /// Reads a calibration file's text; `file` names it in errors.
    pub fn from_json(text: &str, file: &str) -> Result<Calibration, CalibError> {
        let ferr = |field: &str, message: String| CalibError::File {
            file: file.into(),
            field: field.into(),
            message,
        };
        let j: CalibrationJson = serde_json::from_str(text).map_err(|e| {
            ferr(
                "(json)",
                format!("line {} column {}: {e}", e.line(), e.column()),
            )
        })?;
        if j.format != CALIBRATION_FORMAT {
            return Err(ferr(
                "format",
                format!("is `{}`, expected `{CALIBRATION_FORMAT}`", j.format),
            ));
        }
        let metric = Metric::parse(&j.metric).ok_or_else(|| {
            ferr(
                "metric",
                format!("`{}` is not minimax, least-squares or initial", j.metric),
            )
        })?;
        let map = ThumbMap { a: j.a, b: j.b };
        if !map.is_finite() {
            return Err(ferr("A/b", "every entry must be a finite number".into()));
        }
        if !map.has_structure() {
            return Err(ferr("A", "must have the structure of paper Eq. 9 (zeros in column 4 of rows 1–4 and columns 1–3 of row 5)".into()));
        }
        Ok(Calibration {
            metric,
            hand: j.hand,
            glove: j.glove,
            map,
            initial: ThumbMap {
                a: j.initial.a,
                b: j.initial.b,
            },
            worst_error_mm: j.worst_error_mm,
            rms_error_mm: j.rms_error_mm,
            grasps: j.grasps,
            solve_ms: j.solve_ms,
            iterations: j.iterations,
        })
    }

    /// Reads a calibration file.
    pub fn from_file(path: &std::path::Path) -> Result<Calibration, CalibError> {
        let file = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| CalibError::File {
            file: file.clone(),
            field: "(file)".into(),
            message: e.to_string(),
        })?;
        Calibration::from_json(&text, &file)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// softplus and sigmoid from one exponential: the direct formulas where
    /// those are safe, the sigmoid as the softplus' derivative, and no overflow
    /// far out.
    #[test]
    fn softplus_and_sigmoid_are_exact_and_finite_everywhere() {
        for k in -400..=400 {
            let z = k as f64 * 0.1;
            let (sp, sg) = softplus_sigmoid(z);
            let direct_sp = z.exp().ln_1p();
            let direct_sg = 1.0 / (1.0 + (-z).exp());
            assert!(
                (sp - direct_sp).abs() <= 1e-12 * (1.0 + direct_sp),
                "softplus({z})"
            );
            assert!((sg - direct_sg).abs() <= 1e-15, "sigmoid({z})");
            let h = 1e-5;
            let fd = (softplus_sigmoid(z + h).0 - softplus_sigmoid(z - h).0) / (2.0 * h);
            assert!((fd - sg).abs() < 1e-8, "d softplus({z}) = {fd} vs {sg}");
        }
        for z in [-1e6, -745.0, 745.0, 1e6] {
            let (sp, sg) = softplus_sigmoid(z);
            assert!(sp.is_finite() && sg.is_finite(), "{z}");
        }
        assert_eq!(softplus_sigmoid(1e6), (1e6, 1.0));
        assert_eq!(softplus_sigmoid(-1e6), (0.0, 0.0));
    }

    /// The fixed-size Gauss–Newton factor agrees with the general one and solves.
    #[test]
    fn fixed_cholesky_agrees_with_the_general_one() {
        const N: usize = N_PARAMS;
        let m: Vec<f64> = (0..N * N)
            .map(|i| ((i * 53 % 29) as f64 - 14.0) / 7.0)
            .collect();
        let mut a = [0.0; N * N];
        for i in 0..N {
            for j in 0..N {
                a[i * N + j] = (0..N).map(|k| m[k * N + i] * m[k * N + j]).sum::<f64>()
                    + if i == j { 0.1 } else { 0.0 };
            }
        }
        let mut l = a;
        let mut l2 = a.to_vec();
        assert!(cholesky_fixed(&mut l));
        assert!(crate::conic::cholesky(&mut l2, N));
        for i in 0..N {
            for j in 0..=i {
                assert!((l[i * N + j] - l2[i * N + j]).abs() < 1e-10);
            }
        }
        let b: [f64; N] = std::array::from_fn(|i| (i as f64).sin());
        let mut x = b;
        cholesky_solve_fixed(&l, &mut x);
        for i in 0..N {
            let ax: f64 = (0..N).map(|j| a[i * N + j] * x[j]).sum();
            assert!((ax - b[i]).abs() < 1e-8, "row {i}");
        }
    }
}
