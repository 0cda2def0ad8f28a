//! Virtual operators: a human hand wearing a CyberGlove II, pinching the objects
//! of the protocol, so that the paper's study can be rerun anywhere.
//!
//! - **Hand.** The thumb is paper Table 1 scaled by hand length; the index finger
//!   has proximal, middle and distal phalanges of 0.245, 0.143 and 0.097 hand
//!   lengths (Buchholz, Armstrong & Goldstein 1992) and an MCP with abduction and
//!   flexion. Subjects draw a hand length from N(204.2, 8.7) mm (the paper's six)
//!   and every segment a further ±3 % (1σ). The index MCP is placed, for the
//!   average hand, so that the pads oppose across 50 mm in the middle posture; it
//!   scales with the hand.
//! - **Posture.** A pinch of length L starts from a one-parameter synergy prior
//!   that opens thumb and index linearly from a 10 mm posture to a 90 mm posture,
//!   jittered per trial (3° 1σ per joint), and is completed by the pinch solver
//!   (pads opposed, object between them) pulled towards the prior: the posture
//!   a person chooses, not an arbitrary IK solution. The index end postures
//!   (slight abduction towards the thumb, MCP opening from 1.50 to 0.30 rad, PIP
//!   and DIP nearly straight) are the smooth family of the Shadow Hand's own
//!   pinches, because the protocol maps the index joint for joint: an index
//!   posture the robot's FF cannot pinch from would put the thumb's target out of
//!   the robot's reach whatever the calibration.
//! - **Glove.** Each subject's glove has its own gains (±8 %) and offsets (±6
//!   counts) around the manual's, RT/ABD/MPJ cross-coupling (paper Eq. 3:
//!   off-diagonals 0.05–0.2), 0.6 % nonlinearity, a per-trial repeatability error
//!   (1.5° 1σ, "±3°"), tremor between samples (0.3° 1σ), 8-bit quantisation,
//!   10 samples at 20 Hz per grasp, and slips a little (1.5 counts 1σ per
//!   sensor) between calibration and test.
//! - **Profile.** The subject's glove profile is the manual's procedure done on
//!   that subject: the true gains and offsets with a manual-calibration error
//!   (4 %, 3 counts); it ignores the cross-coupling, as the manual does.

use glam::{DAffine3, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::glove::{Frame, Profile, SensorCal, Session, SENSORS};
use crate::hand::Hand;
use crate::kinematics::{Chain, Joint};
use crate::pinch::{solve_pinch, PinchOptions};

/// Mean hand length of the paper's subjects, mm.
pub const HAND_LENGTH_MEAN: f64 = 204.2;
/// Its standard deviation, mm.
pub const HAND_LENGTH_STD: f64 = 8.7;
/// The calibration objects of the protocol, mm.
pub const CALIBRATION_OBJECTS: [f64; 9] = [10.0, 20.0, 30.0, 40.0, 50.0, 60.0, 70.0, 80.0, 90.0];
/// The test objects of the paper's validation, mm.
pub const TEST_OBJECTS: [f64; 3] = [25.0, 50.0, 75.0];
/// Samples per grasp (paper: 10 readings at 20 Hz).
pub const SAMPLES_PER_GRASP: usize = 10;
/// Sample period, s.
pub const SAMPLE_PERIOD_S: f64 = 0.05;

/// Index phalanges as fractions of hand length (proximal, middle, distal).
const INDEX_FRACTIONS: [f64; 3] = [0.245, 0.143, 0.097];
/// Thumb synergy end points (RT, ABD, MPJ, IJ) for 10 mm and 90 mm.
const THUMB_SMALL: [f64; 4] = [0.55, -0.45, 0.75, 0.75];
const THUMB_LARGE: [f64; 4] = [0.30, -0.80, 0.25, 0.15];
/// Index synergy end points (abduction, MCP, PIP, DIP).
const INDEX_SMALL: [f64; 4] = [0.25, 1.50, 0.35, 0.05];
const INDEX_LARGE: [f64; 4] = [0.25, 0.30, 0.50, 0.39];
/// The middle postures the index base is placed from.
/// How strongly a pinch holds to the synergy prior, mm per radian.
const PRIOR_WEIGHT: f64 = 15.0;
const THUMB_MID: [f64; 4] = [0.4, -0.6, 0.5, 0.5];
const INDEX_MID: [f64; 4] = [0.25, 0.90, 0.42, 0.22];

/// A subject's glove: how joint angles become raw readings.
#[derive(Debug, Clone, PartialEq)]
pub struct GloveModel {
    /// True gain per sensor ([`SENSORS`] order), rad/count.
    pub gain: [f64; 8],
    /// True offset per sensor, counts.
    pub offset: [f64; 8],
    /// Eq. 3 cross-coupling among RT, ABD, MPJ: measured = C · true.
    pub coupling: [[f64; 3]; 3],
    /// Quadratic nonlinearity per sensor (fraction of full range).
    pub nonlinearity: [f64; 8],
}

impl GloveModel {
    /// Noise-free raw readings (real-valued, before quantisation and clamping)
    /// of thumb angles (RT, ABD, MPJ, IJ) and index angles (ABD, MCP, PIP, DIP).
    pub fn ideal_readings(&self, thumb: &[f64; 4], index: &[f64; 4]) -> [f64; 8] {
        let mut ang = [0.0; 8];
        for r in 0..3 {
            ang[r] = (0..3).map(|c| self.coupling[r][c] * thumb[c]).sum();
        }
        ang[3] = thumb[3];
        ang[4..8].copy_from_slice(index);
        let mut out = [0.0; 8];
        for k in 0..8 {
            let lin = self.offset[k] + ang[k] / self.gain[k];
            // 0.6 % of the 255-count range at most, quadratic over the range.
            let u = (lin / 255.0).clamp(0.0, 1.0);
            out[k] = lin + self.nonlinearity[k] * 255.0 * 4.0 * u * (1.0 - u);
        }
        out
    }

    /// Inverse of [`GloveModel::ideal_readings`] (for round-trip checks): thumb
    /// then index angles from noise-free readings.
    pub fn angles(&self, raw: &[f64; 8]) -> ([f64; 4], [f64; 4]) {
        let mut ang = [0.0; 8];
        for k in 0..8 {
            // Invert lin + n·255·4u(1−u), u = lin/255, by Newton from lin = raw.
            let mut lin = raw[k];
            for _ in 0..30 {
                let u = lin / 255.0;
                let f = lin + self.nonlinearity[k] * 255.0 * 4.0 * u * (1.0 - u) - raw[k];
                let df = 1.0 + self.nonlinearity[k] * 4.0 * (1.0 - 2.0 * u);
                lin -= f / df;
            }
            ang[k] = (lin - self.offset[k]) * self.gain[k];
        }
        let c = nalgebra::Matrix3::from_fn(|r, k| self.coupling[r][k]);
        let m = nalgebra::Vector3::new(ang[0], ang[1], ang[2]);
        let t = c.lu().solve(&m).unwrap_or(m);
        ([t[0], t[1], t[2], ang[3]], [ang[4], ang[5], ang[6], ang[7]])
    }
}

/// One virtual operator.
#[derive(Debug, Clone)]
pub struct Subject {
    /// 1-based.
    pub id: usize,
    /// Wrist to middle fingertip, mm.
    pub hand_length: f64,
    /// The thumb (Table 1, scaled), in the human thumb frame T0.
    pub thumb: Chain,
    /// The index finger, in the same frame.
    pub index: Chain,
    /// The glove as it really is on this hand.
    pub glove: GloveModel,
    /// The glove profile the manual's procedure gives for this subject.
    pub profile: Profile,
    /// Offsets added by the glove slipping between calibration and test, counts.
    pub slip: [f64; 8],
}

/// The average subject's hand (hand length 204.2 mm, no variation).
pub fn average_hand() -> (Chain, Chain) {
    build_hand(HAND_LENGTH_MEAN, &[1.0; 4], &[1.0; 3])
}

fn human_thumb_chain() -> Chain {
    // The bundled model is compiled in; a broken bundle is a build defect that
    // the tests catch, so fall back to an empty chain rather than panic.
    Hand::load("human-thumb")
        .ok()
        .and_then(|h| h.chain("thumb").ok().map(|c| c.chain.clone()))
        .unwrap_or(Chain {
            name: "thumb".into(),
            base: DAffine3::IDENTITY,
            joints: Vec::new(),
            pad_normal: DVec3::Z,
        })
}

fn index_local(lengths: [f64; 3]) -> Chain {
    let joint = |name: &str, axis: DVec3, lower: f64, upper: f64, next: f64| Joint {
        name: name.into(),
        axis,
        lower,
        upper,
        after: DAffine3::from_translation(DVec3::new(0.0, 0.0, next)),
    };
    Chain {
        name: "index".into(),
        base: DAffine3::IDENTITY,
        joints: vec![
            joint("MCP_ABD", -DVec3::Y, -0.35, 0.35, 0.0),
            joint("MCP", DVec3::X, -0.2, 1.57, lengths[0]),
            joint("PIP", DVec3::X, 0.0, 1.75, lengths[1]),
            joint("DIP", DVec3::X, 0.0, 1.4, lengths[2]),
        ],
        pad_normal: -DVec3::Y,
    }
}

/// Index base for the average hand: pads opposed across 50 mm in the middle
/// postures, the index tip pointing back along the thumb's distal phalanx.
fn average_index_base() -> DAffine3 {
    let thumb = human_thumb_chain();
    let tip = thumb.tip_frame(&THUMB_MID);
    let n = tip.matrix3 * thumb.pad_normal;
    let xt = tip.matrix3.x_axis;
    let z = (-xt + xt.dot(n) * n).normalize();
    let y = n;
    let x = y.cross(z);
    let target = DAffine3::from_mat3_translation(
        glam::DMat3::from_cols(x, y, z),
        tip.translation + 50.0 * n,
    );
    let lengths = INDEX_FRACTIONS.map(|f| f * HAND_LENGTH_MEAN);
    let local = index_local(lengths).tip_frame(&INDEX_MID);
    target * local.inverse()
}

fn build_hand(hand_length: f64, thumb_scale: &[f64; 4], index_scale: &[f64; 3]) -> (Chain, Chain) {
    let s = hand_length / HAND_LENGTH_MEAN;
    let mut thumb = human_thumb_chain();
    for (j, k) in thumb.joints.iter_mut().zip(thumb_scale) {
        j.after.translation *= s * k;
    }
    let lengths = [0, 1, 2].map(|i| INDEX_FRACTIONS[i] * hand_length * index_scale[i]);
    let mut index = index_local(lengths);
    let mut base = average_index_base();
    base.translation *= s;
    index.base = base;
    (thumb, index)
}

/// The synergy prior for an object of length `l`: thumb then index joints.
pub fn posture_prior(l: f64) -> Vec<f64> {
    let u = ((l - 10.0) / 80.0).clamp(-0.2, 1.2);
    let mix =
        |a: &[f64; 4], b: &[f64; 4]| (0..4).map(|k| a[k] + u * (b[k] - a[k])).collect::<Vec<_>>();
    let mut q = mix(&THUMB_SMALL, &THUMB_LARGE);
    q.extend(mix(&INDEX_SMALL, &INDEX_LARGE));
    q
}

fn normal(rng: &mut ChaCha8Rng, sd: f64) -> f64 {
    Normal::new(0.0, sd).map(|d| d.sample(rng)).unwrap_or(0.0)
}

impl Subject {
    /// Draws subject `id` (1-based) of a study with seed `seed`.
    pub fn draw(id: usize, seed: u64) -> Subject {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(id as u64);
        let hand_length = HAND_LENGTH_MEAN + normal(&mut rng, HAND_LENGTH_STD);
        let ts: [f64; 4] = std::array::from_fn(|_| 1.0 + normal(&mut rng, 0.03));
        let is: [f64; 3] = std::array::from_fn(|_| 1.0 + normal(&mut rng, 0.03));
        let (thumb, index) = build_hand(hand_length, &ts, &is);
        let manual = Profile::bundled().unwrap_or_else(|_| fallback_profile());
        let mut gain = [0.0; 8];
        let mut offset = [0.0; 8];
        for (k, s) in SENSORS.iter().enumerate() {
            let c = manual.cal(s);
            gain[k] = c.gain * (1.0 + normal(&mut rng, 0.08));
            offset[k] = c.offset + normal(&mut rng, 6.0);
        }
        let mut coupling = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for (r, row) in coupling.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                if r != c {
                    let mag = rng.random_range(0.05..0.2);
                    *v = if rng.random_bool(0.5) { mag } else { -mag };
                }
            }
        }
        let nonlinearity: [f64; 8] = std::array::from_fn(|_| rng.random_range(-0.006..0.006));
        let glove = GloveModel {
            gain,
            offset,
            coupling,
            nonlinearity,
        };
        let mut sensors = std::collections::BTreeMap::new();
        for (k, s) in SENSORS.iter().enumerate() {
            sensors.insert(
                s.to_string(),
                SensorCal {
                    gain: round_to(gain[k] * (1.0 + normal(&mut rng, 0.04)), 1e-6),
                    offset: round_to(offset[k] + normal(&mut rng, 3.0), 0.01),
                },
            );
        }
        let profile = Profile {
            name: format!("CyberGlove II, manual calibration, subject {id}"),
            sensors,
        };
        let slip: [f64; 8] = std::array::from_fn(|_| normal(&mut rng, 1.5));
        Subject {
            id,
            hand_length,
            thumb,
            index,
            glove,
            profile,
            slip,
        }
    }

    /// A natural pinch of length `l`: joint angles of thumb and index.
    pub fn pinch(&self, l: f64, rng: &mut ChaCha8Rng) -> ([f64; 4], [f64; 4], crate::pinch::Pinch) {
        let mut prior = posture_prior(l);
        for v in prior.iter_mut() {
            *v += normal(rng, 3f64.to_radians());
        }
        let o = PinchOptions {
            prior: Some(prior),
            prior_weight: PRIOR_WEIGHT,
            normal_weight: 20.0,
            iterations: 100,
            ..PinchOptions::default()
        };
        let first = solve_pinch(&self.thumb, &self.index, l, &o);
        // Close the pinch: the chosen posture, held lightly, with the pads exact.
        let mut held = first.thumb.clone();
        held.extend(first.finger.iter().copied());
        let o = PinchOptions {
            prior: Some(held),
            prior_weight: 0.5,
            ..o
        };
        let p = solve_pinch(&self.thumb, &self.index, l, &o);
        let t = std::array::from_fn(|k| p.thumb[k]);
        let i = std::array::from_fn(|k| p.finger[k]);
        (t, i, p)
    }

    /// The samples of one grasp: a per-trial repeatability error, tremor per
    /// sample, slip if `slipped`, quantisation to counts.
    pub fn record(
        &self,
        thumb: &[f64; 4],
        index: &[f64; 4],
        slipped: bool,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Frame> {
        let trial: [f64; 8] = std::array::from_fn(|_| normal(rng, 1.5f64.to_radians()));
        let mut frames = Vec::with_capacity(SAMPLES_PER_GRASP);
        for _ in 0..SAMPLES_PER_GRASP {
            let tremor: [f64; 8] = std::array::from_fn(|_| normal(rng, 0.3f64.to_radians()));
            let t: [f64; 4] = std::array::from_fn(|k| thumb[k] + trial[k] + tremor[k]);
            let i: [f64; 4] = std::array::from_fn(|k| index[k] + trial[4 + k] + tremor[4 + k]);
            let mut raw = self.glove.ideal_readings(&t, &i);
            for k in 0..8 {
                if slipped {
                    raw[k] += self.slip[k];
                }
                raw[k] = raw[k].round().clamp(0.0, 255.0);
            }
            frames.push(raw);
        }
        frames
    }
}

impl Subject {
    /// Collision geometry of this hand, scaled from hand length: link radii of
    /// 0.049 (thumb metacarpal and proximal), 0.045 and 0.040 hand lengths (thumb
    /// distal), index 0.046 / 0.042 / 0.037, pads as large as the distal links. At
    /// the mean hand (204 mm) that is a 10 mm thumb and an 8.6 mm index middle
    /// phalanx. No palm box: the human palm is not modelled.
    pub fn geometry(&self) -> crate::contact::GraspGeometry {
        geometry_for(self.hand_length)
    }
}

/// Collision geometry of a hand of length `s` mm (see [`Subject::geometry`]).
pub fn geometry_for(s: f64) -> crate::contact::GraspGeometry {
    crate::contact::GraspGeometry {
        thumb: crate::hand::ChainGeometry {
            link_radius: vec![0.049 * s, 0.049 * s, 0.045 * s, 0.040 * s],
            pad_radius: 0.040 * s,
        },
        finger: crate::hand::ChainGeometry {
            link_radius: vec![0.046 * s, 0.046 * s, 0.042 * s, 0.037 * s],
            pad_radius: 0.037 * s,
        },
        palm: None,
    }
}

fn round_to(v: f64, q: f64) -> f64 {
    (v / q).round() * q
}

fn fallback_profile() -> Profile {
    let mut sensors = std::collections::BTreeMap::new();
    for s in SENSORS {
        sensors.insert(
            s.to_string(),
            SensorCal {
                gain: 0.011,
                offset: 60.0,
            },
        );
    }
    Profile {
        name: "fallback".into(),
        sensors,
    }
}

/// Ground truth of one simulated grasp.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct TrueGrasp {
    /// Object length, mm.
    pub object_mm: f64,
    /// Trial.
    pub trial: u32,
    /// True thumb angles RT, ABD, MPJ, IJ.
    pub thumb: [f64; 4],
    /// True index angles ABD, MCP, PIP, DIP.
    pub index: [f64; 4],
    /// The human pinch's distance error, mm (how well the posture pinches).
    pub pinch_error_mm: f64,
    /// Human pad normals' angle, degrees.
    pub pinch_angle_deg: f64,
}

/// What `glovemap simulate` writes for one subject.
#[derive(Debug, Clone)]
pub struct SubjectData {
    /// The subject.
    pub subject: Subject,
    /// Nine objects, one grasp each.
    pub calibration: Session,
    /// 25, 50, 75 mm, several trials each, after the glove slipped.
    pub test: Session,
    /// Truth of the calibration grasps.
    pub calibration_truth: Vec<TrueGrasp>,
    /// Truth of the test grasps.
    pub test_truth: Vec<TrueGrasp>,
}

/// Simulates one subject's calibration and test sessions.
pub fn simulate_subject(id: usize, seed: u64, test_trials: u32) -> SubjectData {
    let subject = Subject::draw(id, seed);
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x005e_ed0f_91a5);
    rng.set_stream(id as u64);
    let mut run = |objects: &[f64], trials: u32, slipped: bool| {
        let mut grasps = Vec::new();
        let mut truth = Vec::new();
        for trial in 0..trials {
            for &l in objects {
                let (t, i, p) = subject.pinch(l, &mut rng);
                grasps.push((l, trial, subject.record(&t, &i, slipped, &mut rng)));
                truth.push(TrueGrasp {
                    object_mm: l,
                    trial,
                    thumb: t,
                    index: i,
                    pinch_error_mm: p.distance_error,
                    pinch_angle_deg: p.normal_angle_deg,
                });
            }
        }
        (grasps, truth)
    };
    let (cal, calibration_truth) = run(&CALIBRATION_OBJECTS, 1, false);
    let (test, test_truth) = run(&TEST_OBJECTS, test_trials, true);
    let header = |kind: &str| {
        vec![
            "glovemap session v1".to_string(),
            format!(
                "simulated subject {id} (seed {seed}), hand length {:.1} mm, {kind}",
                subject.hand_length
            ),
            format!(
                "{SAMPLES_PER_GRASP} samples at {:.0} Hz per grasp",
                1.0 / SAMPLE_PERIOD_S
            ),
        ]
    };
    SubjectData {
        calibration: Session::from_frames(header("calibration: nine objects 10-90 mm"), &cal),
        test: Session::from_frames(header("test: 25, 50, 75 mm after the glove slipped"), &test),
        calibration_truth,
        test_truth,
        subject,
    }
}

/// The hidden truth of a subject as JSON (for tests and curious users).
pub fn truth_json(d: &SubjectData) -> serde_json::Value {
    let g = &d.subject.glove;
    serde_json::json!({
        "subject": d.subject.id,
        "hand_length_mm": d.subject.hand_length,
        "thumb_segments_mm": d.subject.thumb.joints.iter().map(|j| j.after.translation.length()).collect::<Vec<_>>(),
        "index_segments_mm": d.subject.index.joints.iter().skip(1).map(|j| j.after.translation.length()).collect::<Vec<_>>(),
        "glove": {
            "sensors": SENSORS,
            "gain": g.gain, "offset": g.offset, "coupling_rt_abd_mpj": g.coupling,
            "nonlinearity": g.nonlinearity, "slip_counts": d.subject.slip,
        },
        "calibration_grasps": d.calibration_truth,
        "test_grasps": d.test_truth,
    })
}
