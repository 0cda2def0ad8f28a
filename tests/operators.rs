//! The calibrator on data it was not made on: twelve operators from an
//! independent generator (`tests/data/operators/`, see its README), whose
//! thumb sensors relate to the joints unlike glovemap's nominal correspondence.
//! Both metrics must reach the best value an independent reference solver
//! found (from the true map) to 0.05 mm, inside the cone, with the robot's
//! joints inside the limits, whatever the number of threads.
#![allow(clippy::unwrap_used)]

#[path = "common/operators.rs"]
mod operators;

use glovemap::calibrate::{calibrate, Calibration, Metric, Options, Problem};
use glovemap::hand::{Hand, SHADOW_E_2013};
use operators::{dir, ids, problem};

fn check(p: &Problem, c: &Calibration, id: &str, what: &str) {
    assert!(
        c.grasps.iter().all(|g| g.in_friction_cone),
        "{id} {what}: {:?} outside the cone",
        c.outside_cone()
    );
    for t in &p.targets {
        let q = p.theta(&c.map, &t.beta);
        assert!(p.thumb.chain.within_limits(&q, 0.0), "{id} {what}: {q:?}");
    }
}

#[test]
fn every_operator_reaches_the_best_known_optimum() {
    let best: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir().join("best-known.json")).unwrap())
            .unwrap();
    let hand = Hand::load(SHADOW_E_2013).unwrap();
    let o = Options::default();
    let mut failures = Vec::new();
    for id in ids() {
        let (p, profile) = problem(&hand, &id);
        let mm = calibrate(&p, &profile, Metric::Minimax, &o);
        let ls = calibrate(&p, &profile, Metric::LeastSquares, &o);
        check(&p, &mm, &id, "minimax");
        check(&p, &ls, &id, "least squares");
        let known_mm = best[&id]["minimax"].as_f64().unwrap();
        let known_ls = best[&id]["least-squares"].as_f64().unwrap();
        if mm.worst_error_mm > known_mm + 0.05 {
            failures.push(format!(
                "{id}: minimax worst {:.3} mm, best known {known_mm:.3}",
                mm.worst_error_mm
            ));
        }
        if ls.rms_error_mm > known_ls + 0.05 {
            failures.push(format!(
                "{id}: least-squares RMS {:.3} mm, best known {known_ls:.3}",
                ls.rms_error_mm
            ));
        }
        // Minimax never ends above least squares' worst error.
        assert!(
            mm.worst_error_mm <= ls.worst_error_mm + 1e-9,
            "{id}: minimax {} > least squares {}",
            mm.worst_error_mm,
            ls.worst_error_mm
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_result_does_not_depend_on_the_number_of_threads() {
    let hand = Hand::load(SHADOW_E_2013).unwrap();
    let (p, profile) = problem(&hand, "op23");
    let o = Options::default();
    let many = calibrate(&p, &profile, Metric::Minimax, &o);
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap()
        .install(|| calibrate(&p, &profile, Metric::Minimax, &o));
    assert_eq!(many.map, one.map);
    assert_eq!(many.search.winner, one.search.winner);
}
