//! `best_evade:D`: head for the original's *best evade direction* at full
//! speed for D s.
//!
//! The direction is the original simulator's: only obstacles close to the
//! robot count — other robots (and stored buckets, when loaded) whose discs
//! come within the evade distance of its centre, and walls nearer than the
//! evade distance. Each is an entry with a size, a distance and a bearing;
//! each gap between neighbouring bearings is weighed by
//! (mean size) / ((mean distance) × (angular width)), and the robot heads
//! along the bisector of the gap of lowest weight: a wide gap between small,
//! far obstacles. With one obstacle the gap is the whole circle and the
//! robot heads straight away from it; with none it keeps its heading.

use super::{Active, Sense};
use glam::DVec2;
use smallvec::SmallVec;
use std::f64::consts::{FRAC_PI_2, PI, TAU};

pub fn start(action: u16, duration: f64, s: &Sense<'_>) -> Active {
    Active::cruise(action, s.t, duration, most_vacant_direction(s))
}

/// One obstacle as the direction sees it.
#[derive(Debug, Clone, Copy)]
struct Entry {
    /// Bearing from the robot, rad in (−π, π].
    bearing: f64,
    /// Diameter of a disc, or the chord a wall cuts from the evade circle, u.
    size: f64,
    /// Centre (or wall) distance, u.
    dist: f64,
}

/// The original's best evade direction (module docs); the current heading
/// when no obstacle is close.
pub fn most_vacant_direction(s: &Sense<'_>) -> DVec2 {
    let de = s.frame.evade_distance;
    // A robot seldom has more than a few obstacles this close; the list
    // stays on the stack up to 16 (this runs at every start of the method,
    // and of `original`'s cruises).
    let mut entries: SmallVec<[Entry; 16]> = SmallVec::new();
    let mut discs = |points: &[DVec2], radius: f64| {
        for &p in points {
            let d = p - s.pos;
            let dist = d.length();
            // The disc comes within the evade distance of the centre.
            if dist - radius < de {
                entries.push(Entry {
                    bearing: d.y.atan2(d.x),
                    size: 2.0 * radius,
                    dist,
                });
            }
        }
    };
    discs(s.robots(), s.frame.robot_radius);
    if s.loaded {
        discs(s.buckets(), s.frame.obstacle_radius);
    }
    // Walls nearer than the evade distance: the chord each cuts from the
    // evade circle, along the wall's normal.
    for (w, bearing) in [
        (s.pos.x, PI),
        (s.frame.width - s.pos.x, 0.0),
        (s.pos.y, -FRAC_PI_2),
        (s.frame.length - s.pos.y, FRAC_PI_2),
    ] {
        if w < de {
            let w = w.max(0.0);
            entries.push(Entry {
                bearing,
                size: 2.0 * (de * de - w * w).sqrt(),
                dist: w,
            });
        }
    }
    if entries.is_empty() {
        return s.heading;
    }
    entries.sort_by(|a, b| a.bearing.total_cmp(&b.bearing));
    // Gaps between neighbours, the last closing the circle to the first
    // (repeated at +2π); ties keep the first gap in bearing order.
    let n = entries.len();
    let mut best: Option<(f64, f64)> = None; // (weight, bisector)
    for k in 0..n {
        let a = entries[k];
        let (b, b_bearing) = if k + 1 < n {
            (entries[k + 1], entries[k + 1].bearing)
        } else {
            (entries[0], entries[0].bearing + TAU)
        };
        let width = b_bearing - a.bearing;
        let weight = gap_weight(a, b, width);
        if best.is_none_or(|(w, _)| weight < w) {
            best = Some((weight, a.bearing + width / 2.0));
        }
    }
    let (_, bisector) = best.expect("at least one gap");
    DVec2::from_angle(bisector)
}

/// Weight of the gap of angular width `width` between entries `a` and `b`:
/// (mean size) / ((mean distance) × width); a gap of no width, or between
/// obstacles touching the robot's centre, weighs infinitely much.
fn gap_weight(a: Entry, b: Entry, width: f64) -> f64 {
    let denom = (a.dist + b.dist) / 2.0 * width;
    if denom > 0.0 {
        (a.size + b.size) / 2.0 / denom
    } else {
        f64::INFINITY
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::avoidance::Around;

    const FRAME: crate::avoidance::SenseFrame = crate::avoidance::SenseFrame {
        dt: 0.01,
        width: 200.0,
        length: 300.0,
        sense_radius: 27.6,
        evade_distance: 9.2,
        cone_cos: 0.28,
        robot_radius: 4.0,
        obstacle_radius: 4.0,
        v_max: 50.0,
        a_max: 100.0,
    };

    fn sense<'a>(pos: DVec2, robots: &'a [DVec2], buckets: &'a [DVec2]) -> Sense<'a> {
        Sense {
            frame: &FRAME,
            t: 0.0,
            pos,
            heading: DVec2::Y,
            speed: 0.0,
            loaded: true,
            conflict: pos,
            blocker: None,
            around: Around::Listed { robots, buckets },
            target: None,
            target_occupied: false,
        }
    }

    fn close(a: DVec2, b: DVec2) -> bool {
        a.distance(b) < 1e-9
    }

    #[test]
    fn one_obstacle_sends_the_robot_straight_away() {
        let pos = DVec2::new(100.0, 100.0);
        for k in 0..12 {
            let dir = DVec2::from_angle(k as f64 * 0.5);
            let other = [pos + dir * 9.0];
            let d = most_vacant_direction(&sense(pos, &other, &[]));
            assert!(close(d, -dir), "{k}: {d}");
        }
    }

    #[test]
    fn only_obstacles_within_the_evade_distance_count() {
        let pos = DVec2::new(100.0, 100.0);
        // A disc whose edge is beyond the evade distance (centre at 13.3 u)
        // is not an obstacle: nothing close, the heading stays.
        let far = [pos + DVec2::X * 13.3];
        assert_eq!(most_vacant_direction(&sense(pos, &far, &[])), DVec2::Y);
        // At 13.1 u its disc reaches within 9.2 u: straight away from it.
        let near = [pos + DVec2::X * 13.1, pos + DVec2::Y * 20.0];
        assert!(close(
            most_vacant_direction(&sense(pos, &near, &[])),
            -DVec2::X
        ));
    }

    #[test]
    fn buckets_count_only_when_loaded() {
        let pos = DVec2::new(100.0, 100.0);
        let bucket = [pos + DVec2::X * 8.0];
        let mut s = sense(pos, &[], &bucket);
        assert!(close(most_vacant_direction(&s), -DVec2::X));
        s.loaded = false;
        assert_eq!(most_vacant_direction(&s), DVec2::Y);
    }

    #[test]
    fn a_near_wall_pushes_the_robot_off_it() {
        // 5 u from the left wall, nothing else: away from the wall (+x).
        let pos = DVec2::new(5.0, 100.0);
        assert!(close(
            most_vacant_direction(&sense(pos, &[], &[])),
            DVec2::X
        ));
        // In a corner, along the diagonal away from both walls.
        let pos = DVec2::new(5.0, 5.0);
        let d = most_vacant_direction(&sense(pos, &[], &[]));
        assert!(close(d, DVec2::new(1.0, 1.0).normalize()), "{d}");
    }

    #[test]
    fn equal_distances_leave_the_widest_gap() {
        // Two robots of equal size: both gaps have the same mean distance,
        // so the wider one (from the second robot round to the first) wins.
        let pos = DVec2::new(100.0, 100.0);
        let a = pos + DVec2::X * 8.5;
        let b = pos + DVec2::from_angle(PI - 0.3) * 12.0;
        let d = most_vacant_direction(&sense(pos, &[a, b], &[]));
        let want = DVec2::from_angle(PI - 0.3 + (PI + 0.3) / 2.0);
        assert!(close(d, want), "{d} vs {want}");
    }

    #[test]
    fn the_lightest_gap_wins_not_the_widest() {
        // 9 u from two walls (each cuts a chord of 2·√(9.2² − 9²) ≈ 3.8 u)
        // with a robot 8.1 u away toward the room: the two gaps beside the
        // robot are 3π/4 wide but weigh (8 + 3.8)/2 / (8.55 · 3π/4) ≈ 0.29;
        // the quarter-circle between the walls weighs 3.8 / (9 · π/2) ≈
        // 0.27, so the robot heads into the corner.
        let pos = DVec2::new(9.0, 9.0);
        let other = [pos + DVec2::from_angle(PI / 4.0) * 8.1];
        let d = most_vacant_direction(&sense(pos, &other, &[]));
        let want = DVec2::from_angle(5.0 * PI / 4.0);
        assert!(close(d, want), "{d} vs {want}");
    }
}
