//! Stations: observed step by step through a run — one robot at a time on a
//! service waypoint and served only there, letters placed no faster than one
//! per `letter_time` per station, nothing placed for `word_completion_time`
//! after a word completes, letter stations within their bundle capacity.

use super::scenario;
use broth::engine::Engine;
use broth::sim::Simulation;
use broth::world::{ReqState, Stage, StationKind, Task};

/// The station of a robot's Deliver or Refill task.
fn task_station(t: &Task) -> Option<usize> {
    match t {
        Task::Deliver { station, .. } | Task::Refill { station, .. } => Some(station.idx()),
        _ => None,
    }
}

struct Watch {
    /// Time of the last placement per station.
    last_letter: Vec<Option<f64>>,
    /// Time of the last word completion per station.
    last_word: Vec<Option<f64>>,
    states: Vec<ReqState>,
    letters: u64,
    words: u64,
}

#[test]
fn station_service_rules_hold_through_a_run() {
    // A thin initial stock, so that refills come early (delivery comes first).
    // 600 s, so that several words complete: over 400 s, seeds 0-7 complete
    // 1 to 9 words.
    let s = scenario(&["duration=600", "seed=4", "world.initial_inventory=0.5"]);
    let w = s.world().unwrap().clone();
    let mut sim = Simulation::new(&s);
    sim.core_mut().check_invariants(true);
    let dt = s.dt();
    let n_st = sim.world().stations.len();
    let mut watch = Watch {
        last_letter: vec![None; n_st],
        last_word: vec![None; n_st],
        states: sim.world().requests.iter().map(|q| q.state).collect(),
        letters: 0,
        words: 0,
    };
    let mut served_refills = 0;
    while !sim.finished() {
        let t = sim.core().t();
        let before = sim.world().requests.len();
        sim.step();
        let world = sim.world();
        // Placements and word completions of this step, per station.
        let mut placed = vec![0u32; n_st];
        for (i, q) in world.requests.iter().enumerate().take(before) {
            if q.state == ReqState::Placed && watch.states[i] != ReqState::Placed {
                placed[q.station.idx()] += 1;
            }
            watch.states[i] = q.state;
        }
        let mut completed = vec![false; n_st];
        for q in &world.requests[before..] {
            completed[q.station.idx()] = true;
            watch.states.push(q.state);
        }
        for st in 0..n_st {
            if placed[st] == 0 {
                assert!(
                    !completed[st],
                    "t = {t:.2}: station {st} opened a word without placing a letter"
                );
                continue;
            }
            assert_eq!(
                placed[st], 1,
                "t = {t:.2}: station {st} placed {} letters in one step",
                placed[st]
            );
            assert_eq!(
                world.stations[st].kind,
                StationKind::Word,
                "a letter placed at letter station {st}"
            );
            watch.letters += 1;
            if let Some(prev) = watch.last_letter[st] {
                assert!(
                    t - prev >= w.letter_time - dt / 2.0,
                    "station {st}: letters at {prev:.2} s and {t:.2} s, less than letter_time {} apart",
                    w.letter_time
                );
            }
            if let Some(done) = watch.last_word[st] {
                assert!(
                    t - done >= w.word_completion_time + w.letter_time - dt / 2.0,
                    "station {st}: word completed at {done:.2} s, next letter at {t:.2} s (completion time {}, letter time {})",
                    w.word_completion_time,
                    w.letter_time
                );
            }
            watch.last_letter[st] = Some(t);
            if completed[st] {
                watch.words += 1;
                watch.last_word[st] = Some(t);
            }
        }
        // Service waypoints: one holder, and only the holder is on its way there or served.
        for (st, station) in world.stations.iter().enumerate() {
            let site = &world.layout.stations[st];
            let at_service: Vec<usize> = world
                .robots
                .iter()
                .enumerate()
                .filter(|(_, r)| r.stage() == Stage::Serving && task_station(&r.task) == Some(st))
                .map(|(i, _)| i)
                .collect();
            assert!(
                at_service.len() <= 1,
                "t = {t:.2}: robots {at_service:?} all hold station {st}'s service waypoint"
            );
            if let Some(&i) = at_service.first() {
                assert_eq!(
                    station.service_holder.map(|h| h.idx()),
                    Some(i),
                    "t = {t:.2}: station {st}"
                );
            }
            for &i in &at_service {
                let r = &world.robots[i];
                if r.stage() == Stage::Serving {
                    let d = r.pos.distance(site.pos);
                    assert!(
                        d <= w.tolerance,
                        "t = {t:.2}: robot {i} served at station {st} from {d:.2} u away"
                    );
                    assert!(r.carrying.is_some(), "robot {i} served without a bucket");
                    if matches!(r.task, Task::Refill { .. }) {
                        served_refills += 1;
                    }
                }
            }
            if let Some(h) = station.service_holder {
                let r = &world.robots[h.idx()];
                assert_eq!(
                    task_station(&r.task),
                    Some(st),
                    "t = {t:.2}: holder {h:?} of station {st} has task {:?}",
                    r.task
                );
            }
            match station.kind {
                StationKind::Letter => {
                    assert!(
                        station.bundles.len() <= w.letter_station_capacity as usize,
                        "t = {t:.2}: letter station {st} holds {} bundles",
                        station.bundles.len()
                    );
                    assert!(station.bundles_claimed as usize <= station.bundles.len());
                    assert!(station.words.is_empty());
                }
                StationKind::Word => {
                    assert_eq!(
                        station.words.len(),
                        w.word_station_capacity as usize,
                        "open words at station {st}"
                    );
                    assert!(station.bundles.is_empty());
                }
            }
        }
    }
    assert_eq!(
        watch.letters,
        sim.world().letters_placed,
        "placements observed vs world"
    );
    assert_eq!(
        watch.words,
        sim.core().metrics().words_completed,
        "word completions observed vs metrics"
    );
    assert!(
        watch.words >= 3,
        "only {} words completed: the timing checks saw too little",
        watch.words
    );
    assert!(
        served_refills > 0,
        "no refill was served at a letter station"
    );
}

#[test]
fn slower_service_places_fewer_letters() {
    // The service times are honoured: with 4x slower letters, fewer are placed.
    let fast = super::run(&scenario(&["duration=120"]));
    let slow = super::run(&scenario(&["duration=120", "world.letter_time=8.0"]));
    assert!(
        slow.world().letters_placed < fast.world().letters_placed,
        "letter_time 8 s placed {} letters, 2 s placed {}",
        slow.world().letters_placed,
        fast.world().letters_placed
    );
    // At most one letter per letter_time per station, whatever the robots do.
    let bound = 7.0 * 120.0 / 8.0;
    assert!(
        (slow.world().letters_placed as f64) <= bound,
        "{} letters > bound {bound}",
        slow.world().letters_placed
    );
}

/// Runs the default world for 600 s with `seed`, calling `each` after every step.
fn watch_run(seed: u64, mut each: impl FnMut(&Simulation)) {
    let mut sim = Simulation::new(&scenario(&[&format!("seed={seed}")]));
    sim.core_mut().check_invariants(true);
    while !sim.finished() {
        sim.step();
        each(&sim);
    }
}

/// No station deadlocks: in every 100 s window of a run some service is
/// done, letters placed or bundles loaded. (Placing can stop while it goes
/// on: once every robot has switched to refilling, it refills as long as the
/// backlog holds bundles, which in one seed of ten takes the last 140 s;
/// docs/model.md, section 10.)
#[test]
fn service_goes_on_in_every_100s_window() {
    for seed in 0..10 {
        let mut per_window = [0u64; 6];
        let mut last = 0;
        watch_run(seed, |sim| {
            let refills: u64 = sim.core().metrics().robots.iter().map(|r| r.tasks[1]).sum();
            let done = sim.world().letters_placed + refills;
            if done > last {
                per_window[((sim.core().t() - sim.last_dt()) / 100.0) as usize] += done - last;
                last = done;
            }
        });
        assert!(
            per_window.iter().all(|&n| n >= 5),
            "seed {seed}: letters and bundles per 100 s window {per_window:?}"
        );
    }
}

#[test]
fn no_robot_waits_at_a_station_queue_for_ever() {
    // Robots queue physically at stations (first come, first served); a
    // robot that stands in a station's queue is served, or leaves it, within
    // two minutes.
    for seed in 0..10 {
        let mut since: Vec<Option<f64>> = Vec::new();
        watch_run(seed, |sim| {
            since.resize(sim.world().robots.len(), None);
            for (i, r) in sim.world().robots.iter().enumerate() {
                let in_queue = sim.world().layout.stations.iter().any(|st| {
                    [st.approach, st.service, st.exit]
                        .iter()
                        .any(|&n| sim.world().layout.pos[n.idx()].distance(r.pos) < 1.0)
                });
                let waiting = in_queue && r.stage() == Stage::ToStation && r.speed == 0.0;
                match (waiting, since[i]) {
                    (false, _) => since[i] = None,
                    (true, None) => since[i] = Some(sim.core().t()),
                    (true, Some(t0)) => assert!(
                        sim.core().t() - t0 <= 120.0,
                        "seed {seed}: robot {i} has stood in a station queue since {t0:.1} s (now {:.1} s)",
                        sim.core().t()
                    ),
                }
            }
        });
    }
}
