//! Invariants checked after every step in tests and debug builds: no two
//! robots overlap, every robot is inside the map, nothing is NaN, node
//! loads agree with the robots' waypoints, each robot's copy of its next
//! waypoint's position is right, letters are conserved, the stored-bucket
//! index agrees with the buckets, no robot moved farther than a step's
//! reach, and every conflict-scan horizon is still justified.

use super::Simulation;
use super::loads::NodeLoads;
use crate::engine::{Broken, Engine};
use crate::world::{BucketId, Place};

impl Simulation {
    /// Returns the first broken invariant, if any.
    pub fn check(&self) -> Result<(), Broken> {
        self.check_robots()?;
        self.check_copies()?;
        self.check_overlaps()?;
        self.check_horizons()?;
        self.spatial.stored.check(&self.world.buckets)?;
        self.check_letters()
    }

    /// Every robot's state is finite and its disc inside the map.
    fn check_robots(&self) -> Result<(), Broken> {
        let size = self.world.layout.size;
        let r = self.table().robot_radius;
        for (i, a) in self.world.robots.iter().enumerate() {
            if !(a.pos.is_finite()
                && a.vel.is_finite()
                && a.speed.is_finite()
                && a.heading.is_finite())
            {
                return Err(Broken::NonFinite {
                    robot: i,
                    state: format!(
                        "pos {:?}, vel {:?}, speed {}, heading {}",
                        a.pos, a.vel, a.speed, a.heading
                    ),
                });
            }
            if a.pos.x < r - 1e-9
                || a.pos.y < r - 1e-9
                || a.pos.x > size.width - r + 1e-9
                || a.pos.y > size.length - r + 1e-9
            {
                return Err(Broken::Outside {
                    robot: i,
                    pos: a.pos,
                });
            }
        }
        Ok(())
    }

    /// What the step keeps beside the robots agrees with them: each copy of
    /// a next waypoint's position, the move phase's position mirror, the
    /// waypoints' loads.
    fn check_copies(&self) -> Result<(), Broken> {
        // A robot's copy of its next waypoint's position must be the layout's.
        let layout = &self.world.layout;
        for a in &self.world.robots {
            if let Some(n) = a.next
                && layout.pos[n.idx()] != a.next_pos
            {
                return Err(Broken::WaypointCopy {
                    robot: a.id.idx(),
                    kept: a.next_pos,
                    waypoint: n.idx(),
                    at: layout.pos[n.idx()],
                });
            }
        }
        // The move phase's position mirror must agree with the robots.
        if let Some(i) =
            (0..self.cur_pos.len()).find(|&i| self.cur_pos[i] != self.world.robots[i].pos)
        {
            return Err(Broken::StaleCopy {
                robot: i,
                pos: self.world.robots[i].pos,
                copy: self.cur_pos[i],
            });
        }
        let loads = NodeLoads::count(self.world.layout.n_nodes(), &self.world.robots);
        if let Some(n) = (0..loads.0.len()).find(|&n| loads.0[n] != self.loads.0[n]) {
            return Err(Broken::NodeLoad {
                node: n,
                kept: self.loads.0[n].into(),
                counted: loads.0[n].into(),
            });
        }
        Ok(())
    }

    /// No two robots' discs overlap (all pairs through a grid of their
    /// positions).
    fn check_overlaps(&self) -> Result<(), Broken> {
        let r = self.table().robot_radius;
        let min_d2 = (2.0 * r) * (2.0 * r) - 1e-9;
        let pos: Vec<glam::DVec2> = self.world.robots.iter().map(|a| a.pos).collect();
        let mut grid = self.spatial.robot_grid.clone();
        grid.rebuild(pos.iter().copied());
        for (i, &p) in pos.iter().enumerate() {
            let mut bad = None;
            grid.for_each_near(p, 2.0 * r, |j| {
                if (j as usize) > i && pos[j as usize].distance_squared(p) < min_d2 {
                    bad = Some(j);
                }
            });
            if let Some(j) = bad {
                return Err(Broken::Overlap {
                    a: i,
                    b: j as usize,
                    distance: p.distance(pos[j as usize]),
                    radius: r,
                });
            }
        }
        Ok(())
    }

    /// Letters are conserved (created = in buckets + at stations + ordered +
    /// placed), no bucket holds more than its capacity, and each stored
    /// bucket's spot names it.
    fn check_letters(&self) -> Result<(), Broken> {
        let capacity = self.table().bucket_capacity;
        let size_b = self.alloc.stock.bundle_size as u64;
        let in_buckets: u64 = self.world.buckets.iter().map(|b| b.count as u64).sum();
        let at_stations: u64 = self
            .world
            .stations
            .iter()
            .map(|s| s.bundles.len() as u64)
            .sum::<u64>()
            * size_b;
        let backlog = self.alloc.stock.backlog.len() as u64 * size_b;
        let total = in_buckets + at_stations + backlog + self.world.letters_placed;
        if total != self.world.letters_created {
            return Err(Broken::Letters {
                in_buckets,
                at_stations,
                ordered: backlog,
                placed: self.world.letters_placed,
                created: self.world.letters_created,
            });
        }
        for (i, b) in self.world.buckets.iter().enumerate() {
            if b.count > capacity {
                return Err(Broken::OverCapacity {
                    bucket: i,
                    count: b.count,
                    capacity,
                });
            }
            if let Place::Stored(spot) = b.place
                && self.world.stored_at[spot.idx()] != Some(BucketId(i as u32))
            {
                return Err(Broken::SpotIndex {
                    bucket: i,
                    spot: spot.idx(),
                    named: self.world.stored_at[spot.idx()].map(|b| b.idx()),
                });
            }
        }
        Ok(())
    }

    /// No robot moved farther than the last step's reach, and what every
    /// robot's last conflict scan vouches for at the step just taken
    /// (`Robot::seen`, read through `decide::Horizon`) is true of the
    /// step's snapshot: no other robot nearer than the robot bound, no
    /// stored bucket nearer than the bucket bound. That is the argument for
    /// skipping scans and move checks, so a bucket set down near a robot
    /// without clearing its record is caught even when nothing comes of it.
    fn check_horizons(&self) -> Result<(), Broken> {
        if self.core().steps() == 0 {
            return Ok(());
        }
        let start = self.core().t() - self.last_dt;
        let h = &self.params.horizon;
        let reach = h.reach(self.last_dt) + 1e-9;
        let sp = &self.spatial;
        for (i, a) in self.world.robots.iter().enumerate() {
            // The bound every horizon rests on: no robot moves faster than
            // v_max.
            let moved = a.pos.distance(sp.snapshot[i]);
            if moved > reach {
                return Err(Broken::TooFar {
                    robot: i,
                    moved,
                    t: start,
                    reach,
                    dt: self.last_dt,
                });
            }
            let p = sp.snapshot[i];
            let mut bad = None;
            let r = h.robots_beyond(&a.seen, start);
            if r > 0.0 {
                sp.robot_grid.for_each_near(p, r, |j| {
                    let d = sp.snapshot[j as usize].distance(p);
                    if j as usize != i && d < r - 1e-9 {
                        bad = Some(("robot", d, r));
                    }
                });
            }
            let r = h.buckets_beyond(&a.seen, start);
            if r > 0.0 {
                sp.stored.index.for_each_near(p, r, |b| {
                    let d = sp.stored.pos[b as usize].distance(p);
                    if d < r - 1e-9 {
                        bad = Some(("stored bucket", d, r));
                    }
                });
            }
            if let Some((what, distance, needed)) = bad {
                return Err(Broken::Horizon {
                    robot: i,
                    scanned: a.seen.at,
                    t: start,
                    what,
                    distance,
                    needed,
                });
            }
        }
        Ok(())
    }
}
