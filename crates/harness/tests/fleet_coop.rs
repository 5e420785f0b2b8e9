//! Issue 26 items 4 and 5 on the deterministic harness: the simulated fleet link (LinkCore on
//! each robot's bus, a seeded network with latency, loss and cuts) and the cooperative design
//! on a small subset of the fleet matrix (`lightseek-lab fleet-matrix` runs the whole one).
#![allow(clippy::unwrap_used, clippy::expect_used)] // test helpers: a panic is the failure report

use std::f64::consts::TAU;

use lightseek_harness::fleet::matrix::{FleetOutcome, FleetRun, Formation, LinkMode, run_fleet};
use lightseek_harness::fleet::{Fleet, LinkCut, LinkOptions, fleet_setups, load_fleet};
use lightseek_harness::mission::{MissionOptions, prepared};
use lightseek_harness::stack::LatencyKind;
use lightseek_sim::{Preset, RunOptions};

fn base() -> Preset {
    prepared(&Preset::load("tb3").unwrap(), &RunOptions { duration_s: Some(60.0), ..RunOptions::default() })
}

fn run(
    formation: Formation,
    heading_index: u32,
    height_m: f64,
    noise: (f64, f64),
    seed: u64,
    mode: LinkMode,
) -> FleetRun {
    FleetRun {
        formation,
        heading_rad: TAU * f64::from(heading_index) / 5.0,
        height_m,
        noise_rel: noise.0,
        noise_abs_lx: noise.1,
        seed,
        mode,
    }
}

/// How many fleet_peer records each robot's link published.
fn peer_records(fleet: &Fleet) -> Vec<u64> {
    fleet.robots().iter().map(|r| r.stack().bus().borrow().fleet_peer.published()).collect()
}

#[test]
fn the_simulated_link_carries_each_robots_message_to_the_others_and_is_a_function_of_its_seed() {
    let once = |seed: u64, cut: Option<LinkCut>| {
        let mut file = load_fleet("line-3").unwrap();
        file.duration_s = Some(8.0);
        let mission = MissionOptions { latency: LatencyKind::Measured, ..MissionOptions::default() };
        let mut preset = base();
        preset.duration_s = 8.0;
        let setups = fleet_setups(&preset, &file, &mission).unwrap();
        let mut fleet = Fleet::linked(setups, LinkOptions { cut, ..LinkOptions::wifi(seed) }).unwrap();
        while fleet.step().unwrap().is_some() {}
        let net = fleet.network().unwrap();
        let accepted: Vec<u64> = net.links().iter().map(|l| l.core().counters().accepted).collect();
        // The final distances bit for bit: the whole run, every robot.
        let bits: Vec<u64> = fleet.truth().distance_m().iter().map(|d| d.to_bits()).collect();
        (net.counts(), accepted, peer_records(&fleet), bits)
    };
    let (counts, accepted, peers, distances) = once(5, None);
    let (sent, lost, cut_dropped, delivered) = counts;
    eprintln!("sent {sent}, lost {lost}, cut {cut_dropped}, delivered {delivered}, accepted {accepted:?}");
    // 8 s at 10 Hz from the daemon's first estimate on: ~80 messages per robot, to each of 2.
    assert!((460..=490).contains(&sent), "{sent}");
    // 2 % loss.
    assert!(lost > 0 && (lost as f64) < 0.05 * sent as f64, "{lost} of {sent}");
    assert_eq!(cut_dropped, 0);
    // The rest is in flight at the end (at most one message per robot to each other, 30 ms).
    assert!(delivered + lost <= sent && delivered + lost + 6 >= sent, "{counts:?}");
    // Every delivered message is accepted (in order, fresh, valid) and reaches the daemon's bus.
    assert_eq!(accepted.iter().sum::<u64>(), delivered);
    assert_eq!(peers.iter().sum::<u64>(), delivered);
    // The same seed gives the same run; another seed another network.
    assert_eq!(once(5, None), (counts, accepted.clone(), peers.clone(), distances.clone()));
    let (other, ..) = once(6, None);
    assert_ne!(other, counts);
    // A cut of 2 s drops everything sent in it, and only that.
    let ((sent_c, lost_c, cut_c, delivered_c), ..) =
        once(5, Some(LinkCut { from_ns: 3_000_000_000, for_ns: Some(2_000_000_000) }));
    assert_eq!(sent_c, sent);
    assert!((118..=126).contains(&cut_c), "2 s x 10 Hz x 3 robots x 2 copies = 120 (and a few in flight), got {cut_c}");
    assert!(delivered_c + lost_c + cut_c <= sent_c && delivered_c + lost_c + cut_c + 6 >= sent_c);
}

fn line(line: &str, o: &FleetOutcome) {
    eprintln!(
        "{line:12} first {:?} arrived {:?} final {:.3?} min sensor {:.3} m clearance {:.3} m contacts {} still {:.1} s",
        o.first_arrival_s,
        o.arrived_s,
        o.final_distance_m,
        o.min_sensor_m,
        o.min_clearance_m,
        o.contacts,
        o.longest_still_far_s
    );
}

#[test]
fn linked_the_fleet_keeps_apart_where_alone_it_collides_and_a_short_cut_changes_nothing_of_that() {
    // Two scenarios of the matrix, off the facing-the-lamp start: the line facing 144 degrees
    // (lamp 0.5 m, 2 % + 5 lx, seed 1) and the triangle facing 216 degrees (lamp 0.8 m,
    // 3 % + 10 lx, seed 2).
    let base = base();
    for (formation, heading, height, noise, seed) in
        [(Formation::Line, 2, 0.5, (0.02, 5.0), 1), (Formation::Triangle, 3, 0.8, (0.03, 10.0), 2)]
    {
        let alone = run_fleet(&base, &run(formation, heading, height, noise, seed, LinkMode::Alone)).unwrap();
        line("alone", &alone);
        // Alone, all three end on the lamp, on top of each other.
        assert!(alone.contacts > 0 && alone.min_sensor_m < 0.05, "{alone:?}");
        for mode in [LinkMode::Linked, LinkMode::Cut(Some(1_000_000_000))] {
            let o = run_fleet(&base, &run(formation, heading, height, noise, seed, mode)).unwrap();
            line(mode.name(), &o);
            // Never closer than 0.30 m between sensor points, no body contact.
            assert!(o.min_sensor_m >= 0.30 && o.contacts == 0 && o.min_clearance_m > 0.0, "{mode:?}: {o:?}");
            // One robot occupies the lamp, no later than the first of the robots alone + 2 s.
            let first = o.first_arrival_s.unwrap();
            assert!(first <= alone.first_arrival_s.unwrap() + 2.0, "{mode:?}: {o:?}");
            assert_eq!(o.final_distance_m.iter().filter(|d| **d <= 0.10).count(), 1, "{o:?}");
            // The others stand off outside the keep-out disc, but not far: within 1.6 m.
            assert!(o.final_distance_m.iter().all(|d| *d < 1.6), "{o:?}");
        }
    }
}
