use rotorsweep::model::*;
use rotorsweep::simulate::*;
use rotorsweep::integrate::Rkf45Options;
fn main() {
    let p = Params::default();
    for (name, method) in [("rkf45", Method::Rkf45(Rkf45Options{rtol:1e-10, atol:1e-10, ..Default::default()})), ("rk4", Method::Rk4{steps_per_rev: 2048, precision: Precision::F64})] {
        let cfg = RunConfig { speed: 300.0*std::f64::consts::TAU/60.0, t_end: 4.0, steady_from: 1.0, method, samples_per_rev: 128 };
        let t = std::time::Instant::now();
        let run = simulate(&p, &cfg).unwrap();
        let s = run.steady_summary();
        println!("{name} {:?} {:.3}s p2p {:.4} {:.4} r_max {:.3} contact {}", run.status, t.elapsed().as_secs_f64(), s.p2p_x_um, s.p2p_y_um, s.r_max_um, s.rub_contact_fraction);
        println!("{:?}", run.stats);
        for pk in s.peaks_x.iter().take(6) { println!("  x {:.3} Hz order {:.3} amp {:.4}", pk.freq_hz, pk.order, pk.amp_um); }
        for pk in s.peaks_y.iter().take(4) { println!("  y {:.3} Hz order {:.3} amp {:.4}", pk.freq_hz, pk.order, pk.amp_um); }
    }
}
