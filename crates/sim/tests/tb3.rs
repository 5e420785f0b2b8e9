//! The shipped `tb3` preset on the TB3 plant: worst case over 5 start headings x 3 seeds.
#![allow(clippy::unwrap_used, clippy::expect_used)] // tests and benches: a panic is the failure report

use lightseek_core::Design;
use lightseek_sim::Preset;
use lightseek_sim::sweep::{Candidate, Scenarios, evaluate};

fn outcome(design: Design) -> lightseek_sim::sweep::Outcome {
    let p = Preset::load("tb3").unwrap();
    let cand = Candidate::of(&p);
    let mut sc = Scenarios::even(5, 3, design);
    sc.max_demand_ratio = 4.0;
    evaluate(&p, &cand, &sc).unwrap()
}

#[test]
fn tb3_preset_reaches_and_stays_within_10cm_within_60s_worst_case() {
    let o = outcome(Design::Gekf);
    assert_eq!(o.converged, 15, "{o:?}");
    let worst = o.worst_converge_s.unwrap();
    assert!(worst < 60.0, "worst settle time {worst:.1} s");
    assert!(o.worst_final_distance_m < 0.1);
    assert!(o.peak_demand_ratio <= 4.0);
}

#[test]
fn tb3_gekf_beats_classic_on_residual_and_is_not_slower() {
    let g = outcome(Design::Gekf);
    let c = outcome(Design::Classic);
    assert!(g.worst_residual_ptp_m < 0.7 * c.worst_residual_ptp_m, "gekf {g:?}\nclassic {c:?}");
    let (gw, cw) = (g.worst_converge_s.unwrap(), c.worst_converge_s.unwrap_or(f64::INFINITY));
    assert!(gw <= cw, "gekf worst {gw:.1} s vs classic {cw:.1} s");
}
