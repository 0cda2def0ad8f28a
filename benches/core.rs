//! Criterion benchmarks of the core: one forward kinematics, a million-point
//! workspace, one full calibration. `cargo bench --bench core`.
#![allow(clippy::unwrap_used)]

use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

use glovemap::calibrate::{calibrate, Metric, Options, Problem};
use glovemap::glove::{Profile, Session};
use glovemap::hand::Hand;
use glovemap::workspace::{Sampling, Workspace};

fn kinematics(c: &mut Criterion) {
    let hand = Hand::load("shadow-e-2013").unwrap();
    let th = hand.chain("thumb").unwrap().chain.clone();
    let q = [0.3, -0.9, 0.1, -0.2, -0.6];
    c.bench_function("fk shadow thumb tip+normal", |b| {
        b.iter(|| black_box(th.tip_and_normal(black_box(&q))))
    });
    c.bench_function("fk shadow thumb jacobian", |b| {
        b.iter(|| black_box(th.jacobian(black_box(&q))))
    });
    let mut g = c.benchmark_group("workspace");
    g.sample_size(10);
    g.bench_function("shadow thumb 1,000,000 random samples", |b| {
        b.iter(|| {
            black_box(
                Workspace::sample(
                    &th,
                    Sampling::Random {
                        samples: 1_000_000,
                        seed: 1,
                    },
                )
                .len(),
            )
        })
    });
    g.finish();
}

fn calibration(c: &mut Criterion) {
    let hand = Hand::load("shadow-e-2013").unwrap();
    let profile = Profile::bundled().unwrap();
    let (path, text) = glovemap::assets::CALIBRATION_SESSION;
    let session = Session::parse(text, path).unwrap();
    let p = Problem::from_session(&hand, &profile, &session, path).unwrap();
    let mut g = c.benchmark_group("calibrate");
    g.sample_size(20);
    g.bench_function("minimax, 9 grasps, 17 parameters", |b| {
        b.iter(|| {
            black_box(calibrate(&p, &profile, Metric::Minimax, &Options::default()).worst_error_mm)
        })
    });
    g.bench_function("least squares, 9 grasps, 17 parameters", |b| {
        b.iter(|| {
            black_box(
                calibrate(&p, &profile, Metric::LeastSquares, &Options::default()).worst_error_mm,
            )
        })
    });
    g.finish();
}

criterion_group!(benches, kinematics, calibration);
criterion_main!(benches);
