#[path = "../tests/common/mod.rs"]
mod common;
use glovemap::calibrate::*;
fn main() {
    for seed in 0..4 {
        let (p, truth) = common::known_map_problem(seed, 1.0);
        let tr = calibrate_from(&p, Metric::Initial, truth, &Options::default());
        let init = calibrate_from(&p, Metric::Initial, Problem::initial_map(&glovemap::glove::Profile::bundled().unwrap()), &Options::default());
        let mm = calibrate_from(&p, Metric::Minimax, init.map, &Options::default());
        let ls = calibrate_from(&p, Metric::LeastSquares, init.map, &Options::default());
        println!("seed {seed}: truth worst {:.3} rms {:.3} | initial worst {:.2} | minimax worst {:.3} rms {:.3} ({:.1} ms, {} it, cone {:?}) | ls worst {:.3} rms {:.3} ({:.1} ms)", tr.worst_error_mm, tr.rms_error_mm, init.worst_error_mm, mm.worst_error_mm, mm.rms_error_mm, mm.solve_ms, mm.iterations, mm.outside_cone(), ls.worst_error_mm, ls.rms_error_mm, ls.solve_ms);
    }
}
