//! A tuning sweep of the calibrator: for the twelve independent operators and
//! the bundled session, each metric's margin over the best known value (mm,
//! negative is better) and the median solve time over a few runs, with the
//! median time of each stage. The benchmark (`cargo bench --bench core`) is
//! the measure of record; this is the quick loop for changing the search.
//!
//! ```text
//! cargo run --release --example sweep [-- RUNS]
//! ```
#![allow(clippy::unwrap_used)]

use glovemap::calibrate::{calibrate, Calibration, Metric, Options, Problem};
use glovemap::glove::{Profile, Session};
use glovemap::hand::{Hand, SHADOW_E_2013};

/// A case: its name, the problem, the glove profile and the best known
/// (minimax, least-squares RMS), mm.
type Case = (String, Problem, Profile, Option<(f64, f64)>);

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(5);
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/data/operators");
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("best-known.json")).unwrap())
            .unwrap();
    let hand = Hand::load(SHADOW_E_2013).unwrap();
    let o = Options::default();
    let mut cases: Vec<Case> = Vec::new();
    for n in 21..=32 {
        let id = format!("op{n}");
        let profile = Profile::from_file(&dir.join(format!("{id}-glove.toml"))).unwrap();
        let session = Session::from_file(&dir.join(format!("{id}-calibration.csv"))).unwrap();
        let p = Problem::from_session(&hand, &profile, &session, &id).unwrap();
        let known = (
            best[&id]["minimax"].as_f64().unwrap(),
            best[&id]["least-squares"].as_f64().unwrap(),
        );
        cases.push((id, p, profile, Some(known)));
    }
    let profile = Profile::bundled().unwrap();
    let (path, text) = glovemap::assets::CALIBRATION_SESSION;
    let session = Session::parse(text, path).unwrap();
    let p = Problem::from_session(&hand, &profile, &session, path).unwrap();
    cases.push(("bundled".into(), p, profile, None));
    println!("case      mm-margin ls-margin  mm-ms  ls-ms  stages (minimax, median ms)");
    let (mut all_mm, mut all_ls, mut bad) = (Vec::new(), Vec::new(), 0);
    for (id, p, profile, known) in &cases {
        let timed = |metric| -> (Calibration, f64, Vec<(String, f64)>) {
            let mut ts = Vec::new();
            let mut stages: Vec<Vec<f64>> = Vec::new();
            let mut last = None;
            for _ in 0..runs {
                let c = calibrate(p, profile, metric, &o);
                ts.push(c.solve_ms);
                for (k, s) in c.search.stage_ms.iter().enumerate() {
                    if stages.len() <= k {
                        stages.push(Vec::new());
                    }
                    stages[k].push(s.ms);
                }
                last = Some(c);
            }
            let c = last.unwrap();
            let names: Vec<(String, f64)> = c
                .search
                .stage_ms
                .iter()
                .zip(stages)
                .map(|(s, v)| (s.stage.name().to_string(), median(v)))
                .collect();
            (c, median(ts), names)
        };
        let (mm, tm, st) = timed(Metric::Minimax);
        let (ls, tl, _) = timed(Metric::LeastSquares);
        all_mm.push(tm);
        all_ls.push(tl);
        let cone = mm.grasps.iter().all(|g| g.in_friction_cone)
            && ls.grasps.iter().all(|g| g.in_friction_cone);
        let (dm, dl) = known.map_or((0.0, 0.0), |(km, kl)| {
            (mm.worst_error_mm - km, ls.rms_error_mm - kl)
        });
        let flag = if dm > 0.05 || dl > 0.05 || !cone {
            bad += 1;
            " FAIL"
        } else {
            ""
        };
        let stages: Vec<String> = st.iter().map(|(n, t)| format!("{n} {t:.1}")).collect();
        println!(
            "{id:8} {dm:+9.3} {dl:+9.3} {tm:6.1} {tl:6.1}  {}{flag}",
            stages.join(", ")
        );
    }
    let ops_mm: Vec<f64> = all_mm[..12].to_vec();
    println!(
        "operators minimax: median {:.1} ms, worst {:.1} ms; least squares median {:.1} ms; bundled minimax {:.1} ms; failures {bad}",
        median(ops_mm.clone()),
        ops_mm.iter().cloned().fold(0.0, f64::max),
        median(all_ls[..12].to_vec()),
        all_mm[12]
    );
}
