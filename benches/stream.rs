//! Per-frame cost of the stream pipeline, and the end-to-end UDP loopback
//! latency (a datagram in, its command out) through the real I/O loop.

use std::net::UdpSocket;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use glovemap::glove::{Profile, SENSORS};
use glovemap::hand::Hand;
use glovemap::io::{self, LoopOptions, Signals, Sink, Source};
use glovemap::stream::{FrameParser, Parsed, Pipeline, RobotChains};

fn pipeline() -> Pipeline {
    let chains =
        RobotChains::of_hand(&Hand::load("shadow-e-2013").expect("bundled hand")).expect("chains");
    let profile = Profile::bundled().expect("bundled profile");
    let map = glovemap::calibrate::Problem::initial_map(&profile);
    let o = Pipeline::default_options(&chains);
    Pipeline::new(chains, map, profile, o)
}

fn per_frame(c: &mut Criterion) {
    let mut p = pipeline();
    let names = p.chains().names.clone();
    let mut parser = FrameParser::with_header(&SENSORS);
    let lines = [
        "131,97,88,102,120,141,133,127",
        "140,90,95,110,118,150,128,120",
    ];
    let mut out = String::new();
    let mut k = 0u64;
    c.bench_function(
        "stream frame: parse CSV + map + clamp + speed limit + JSON",
        |b| {
            b.iter(|| {
                k += 1;
                if let Parsed::Frame(f) = parser.parse(lines[(k & 1) as usize]) {
                    let cmd = p.step(&f, k as f64 * 1e-3);
                    cmd.write_json(&names, &mut out);
                }
                out.len()
            })
        },
    );
    let json = "{\"thumb_rotation\":131,\"thumb_abduction\":97,\"thumb_mpj\":88,\"thumb_ij\":102,\"index_abduction\":120,\"index_mpj\":141,\"index_pij\":133,\"index_dij\":127}";
    c.bench_function(
        "stream frame: parse JSON + map + clamp + speed limit + JSON",
        |b| {
            b.iter(|| {
                k += 1;
                if let Parsed::Frame(f) = parser.parse(json) {
                    let cmd = p.step(&f, k as f64 * 1e-3);
                    cmd.write_json(&names, &mut out);
                }
                out.len()
            })
        },
    );
}

fn udp_latency(c: &mut Criterion) {
    let rx = UdpSocket::bind("127.0.0.1:0").expect("bind");
    rx.set_read_timeout(Some(Duration::from_secs(2)))
        .expect("timeout");
    let out_addr = rx.local_addr().expect("addr");
    let in_addr = UdpSocket::bind("127.0.0.1:0")
        .expect("bind")
        .local_addr()
        .expect("addr");
    let signals = Signals::default();
    let stop = signals.stop.clone();
    let handle = std::thread::spawn(move || {
        let opts = LoopOptions {
            timeout: Duration::from_secs(3600),
            hold_rate: 1.0,
            tee: None,
            verbose: false,
        };
        io::run(
            pipeline(),
            Source::Udp(in_addr),
            Sink::Udp(out_addr),
            &opts,
            &signals,
        )
    });
    std::thread::sleep(Duration::from_millis(200));
    let tx = UdpSocket::bind("127.0.0.1:0").expect("bind");
    tx.connect(in_addr).expect("connect");
    let line = "{\"thumb_rotation\":131,\"thumb_abduction\":97,\"thumb_mpj\":88,\"thumb_ij\":102,\"index_abduction\":120,\"index_mpj\":141,\"index_pij\":133,\"index_dij\":127}";
    let mut buf = [0u8; 2048];
    let mut round_trip = || {
        let t0 = Instant::now();
        tx.send(line.as_bytes()).expect("send");
        rx.recv(&mut buf).expect("a command back");
        t0.elapsed()
    };
    for _ in 0..200 {
        round_trip();
    }
    let mut samples: Vec<Duration> = (0..5000).map(|_| round_trip()).collect();
    samples.sort();
    let pct = |p: f64| {
        samples[((p / 100.0 * samples.len() as f64).ceil() as usize).clamp(1, samples.len()) - 1]
    };
    eprintln!(
        "udp loopback glove frame -> robot command, 5000 frames: p50 {:?}, p90 {:?}, p99 {:?}, max {:?}",
        pct(50.0),
        pct(90.0),
        pct(99.0),
        pct(100.0)
    );
    c.bench_function("stream udp loopback round trip", |b| {
        b.iter(&mut round_trip)
    });
    stop.store(true, std::sync::atomic::Ordering::Relaxed);
    let _ = handle.join();
}

criterion_group!(benches, per_frame, udp_latency);
criterion_main!(benches);
