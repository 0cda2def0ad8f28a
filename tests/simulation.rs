//! Simulated operators: readings round-trip through the true sensor model, and
//! every generated grasp is a valid pinch of the right length.
#![allow(clippy::unwrap_used)]

use glovemap::sim::{simulate_subject, Subject, CALIBRATION_OBJECTS};

#[test]
fn readings_round_trip_through_the_true_sensor_model() {
    let s = Subject::draw(1, 42);
    let thumb = [0.4, -0.6, 0.5, 0.45];
    let index = [0.05, 0.6, 0.7, 0.3];
    let raw = s.glove.ideal_readings(&thumb, &index);
    let (t, i) = s.glove.angles(&raw);
    for k in 0..4 {
        assert!(
            (t[k] - thumb[k]).abs() < 1e-9 && (i[k] - index[k]).abs() < 1e-9,
            "{t:?} {i:?}"
        );
    }
}

#[test]
fn every_generated_grasp_is_a_pinch_of_the_right_length() {
    for id in 1..=3 {
        let d = simulate_subject(id, 7, 3);
        let objects: Vec<f64> = d.calibration.grasps().iter().map(|g| g.object_mm).collect();
        assert_eq!(objects, CALIBRATION_OBJECTS.to_vec());
        for g in d.calibration_truth.iter().chain(&d.test_truth) {
            assert!(
                g.pinch_error_mm < 1.0,
                "subject {id}, {} mm: pads miss by {}",
                g.object_mm,
                g.pinch_error_mm
            );
            assert!(
                g.pinch_angle_deg > 150.0,
                "subject {id}, {} mm: normals {}",
                g.object_mm,
                g.pinch_angle_deg
            );
            assert!(
                d.subject.thumb.within_limits(&g.thumb, 1e-9)
                    && d.subject.index.within_limits(&g.index, 1e-9)
            );
        }
        // The contact checks agree: pads on the object, in the friction cones, no
        // collisions, whatever the object.
        let geo = d.subject.geometry();
        let names = |c: &glovemap::kinematics::Chain| {
            c.joints.iter().map(|j| j.name.clone()).collect::<Vec<_>>()
        };
        let (nt, ni) = (names(&d.subject.thumb), names(&d.subject.index));
        for g in d.calibration_truth.iter().chain(&d.test_truth) {
            let r = glovemap::contact::grasp_report(
                &d.subject.thumb,
                &g.thumb,
                &d.subject.index,
                &g.index,
                g.object_mm,
                &geo,
                (&nt, &ni),
                &glovemap::contact::ContactOptions::default(),
            );
            assert_eq!(
                r.outcome,
                glovemap::contact::Outcome::Held,
                "subject {id}, {} mm: {r:?}",
                g.object_mm
            );
        }
        assert!(d.calibration.rows.iter().all(|r| r
            .readings
            .iter()
            .all(|v| v.fract() == 0.0 && (0.0..=255.0).contains(v))));
        assert_eq!(d.test.grasps().len(), 9);
    }
}

#[test]
fn simulated_operators_calibrate_to_a_few_millimetres() {
    use glovemap::calibrate::{calibrate, Metric, Options, Problem};
    let hand = glovemap::hand::Hand::load("shadow-e-2013").unwrap();
    for id in 1..=3 {
        let d = simulate_subject(id, 1, 1);
        let p = Problem::from_session(&hand, &d.subject.profile, &d.calibration, "sim").unwrap();
        let o = Options::default();
        let init = calibrate(&p, &d.subject.profile, Metric::Initial, &o);
        let ls = calibrate(&p, &d.subject.profile, Metric::LeastSquares, &o);
        let mm = calibrate(&p, &d.subject.profile, Metric::Minimax, &o);
        assert!(
            mm.worst_error_mm < 12.0,
            "subject {id}: minimax worst {}",
            mm.worst_error_mm
        );
        assert!(
            mm.worst_error_mm <= ls.worst_error_mm + 1e-9,
            "subject {id}"
        );
        assert!(
            init.worst_error_mm > 3.0 * mm.worst_error_mm,
            "subject {id}: initial {}",
            init.worst_error_mm
        );
        assert!(
            mm.outside_cone().is_empty(),
            "subject {id}: {:?}",
            mm.outside_cone()
        );
    }
}
