//! One timer for the coupled step's stages, stamped at the end of each (as
//! LAMMPS's `Timer::stamp` and SPARTA's `Update::run` do): the time since the
//! last stamp goes to the stage named, so the stages' times add up to the
//! wall time.

use super::state::WallTimes;
use std::time::{Duration, Instant};

/// The stages of the coupled step that the breakdown tells apart.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Stage {
    Loads,
    Dem,
    Rigid,
    Heat,
    Flow,
    ViewFactors,
    Bookkeeping,
    Output,
}

pub struct Timer {
    start: Instant,
    last: Instant,
}

impl Timer {
    /// A timer that continues the totals of `wall` (a resumed run counts on).
    pub fn resume(wall: &WallTimes) -> Self {
        let now = Instant::now();
        let start = now.checked_sub(Duration::from_secs_f64(wall.total_s.max(0.0))).unwrap_or(now);
        Timer { start, last: now }
    }

    /// Adds the time since the last stamp to `stage`, and the total so far.
    pub fn stamp(&mut self, stage: Stage, wall: &mut WallTimes) {
        let now = Instant::now();
        let dt = (now - self.last).as_secs_f64();
        self.last = now;
        *match stage {
            Stage::Loads => &mut wall.loads_s,
            Stage::Dem => &mut wall.dem_s,
            Stage::Rigid => &mut wall.rigid_s,
            Stage::Heat => &mut wall.heat_s,
            Stage::Flow => &mut wall.flow_s,
            Stage::ViewFactors => &mut wall.view_factors_s,
            Stage::Bookkeeping => &mut wall.bookkeeping_s,
            Stage::Output => &mut wall.output_s,
        } += dt;
        wall.total_s = (now - self.start).as_secs_f64();
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stages_add_up_to_the_total_and_a_resumed_timer_counts_on() {
        let mut w = WallTimes { total_s: 10.0, dem_s: 10.0, ..Default::default() };
        let mut t = Timer::resume(&w);
        std::thread::sleep(Duration::from_millis(5));
        t.stamp(Stage::Flow, &mut w);
        std::thread::sleep(Duration::from_millis(5));
        t.stamp(Stage::Heat, &mut w);
        assert!(w.flow_s >= 0.005 && w.heat_s >= 0.005);
        let parts = w.flow_s + w.view_factors_s + w.dem_s + w.rigid_s + w.heat_s + w.loads_s + w.bookkeeping_s + w.output_s;
        assert!((w.total_s - parts).abs() < 1e-3, "total {} against the parts {parts}", w.total_s);
        assert!(w.total_s >= 10.01);
    }
}
