//! The rolling-wave plan: the route's waypoints as a queue of intermediary goals.
//!
//! The planner's route (land-safe, simplified) is computed once per mission into fixed
//! buffers; the vessel steers for one waypoint at a time and moves on when it comes within the
//! target radius. A vessel that has drifted far from the leg it is on (avoiding a contact,
//! pushed by current) gets a fresh route from where it is rather than being sent back.

use crate::interfaces::rdp::segment_distance;
use crate::interfaces::{RouteBuffers, RouteError, RoutePlanner, RouteSummary};

/// Route points a plan holds: a table of `n` nodes needs at most `n + 2`; Halifax has 1,379.
pub const ROUTE_CAPACITY: usize = 2048;

/// What advancing the plan found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Progress {
    /// Steering for goal `index` of the waypoints.
    Goal(usize),
    /// Within the target radius of the destination.
    Arrived,
    /// No route is held.
    Idle,
}

/// The waypoints of one mission and the goal being steered for.
#[derive(Debug, Clone)]
pub struct RollingPlan<const N: usize = ROUTE_CAPACITY> {
    buf: RouteBuffers<N>,
    next: usize,
    destination: [f32; 2],
    active: bool,
}

impl<const N: usize> Default for RollingPlan<N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<const N: usize> RollingPlan<N> {
    /// An empty plan.
    pub const fn new() -> Self {
        Self {
            buf: RouteBuffers::new(),
            next: 0,
            destination: [0.0; 2],
            active: false,
        }
    }

    /// Plans from `from` to `to`; on error the plan is empty.
    pub fn plan(
        &mut self,
        planner: &RoutePlanner<'_>,
        from: [f32; 2],
        to: [f32; 2],
    ) -> Result<RouteSummary, RouteError> {
        self.active = false;
        let summary = planner.route(from, to, &mut self.buf)?;
        let n = self.buf.waypoints().len();
        if n == 0 {
            return Err(RouteError::BrokenTable);
        }
        // Waypoint 0 is where the vessel is; the first goal is the one after it.
        self.next = 1.min(n - 1);
        self.destination = to;
        self.active = true;
        Ok(summary)
    }

    /// Forgets the route.
    pub fn clear(&mut self) {
        self.active = false;
    }

    /// Whether a route is held.
    pub fn is_active(&self) -> bool {
        self.active
    }

    /// The mission's destination (meaningful while active).
    pub fn destination(&self) -> [f32; 2] {
        self.destination
    }

    /// The waypoints, origin first (empty when idle).
    pub fn waypoints(&self) -> &[[f32; 2]] {
        if self.active {
            self.buf.waypoints()
        } else {
            &[]
        }
    }

    /// Index of the goal being steered for.
    pub fn goal_index(&self) -> usize {
        self.next
    }

    /// The intermediary goal being steered for.
    pub fn goal(&self) -> Option<[f32; 2]> {
        self.waypoints().get(self.next).copied()
    }

    /// Moves past every goal within `radius_m` of `position`.
    pub fn advance(&mut self, position: [f32; 2], radius_m: f32) -> Progress {
        let w = self.waypoints();
        let Some(last) = w.len().checked_sub(1) else {
            return Progress::Idle;
        };
        let mut next = self.next.min(last);
        while next < last && distance(position, w[next]) <= radius_m {
            next += 1;
        }
        let arrived = next == last && distance(position, w[last]) <= radius_m;
        self.next = next;
        if arrived {
            Progress::Arrived
        } else {
            Progress::Goal(next)
        }
    }

    /// Distance from `position` to the leg being sailed (previous waypoint → goal), metres;
    /// infinite when idle.
    pub fn distance_to_leg(&self, position: [f32; 2]) -> f32 {
        let w = self.waypoints();
        match (
            self.next.checked_sub(1).and_then(|i| w.get(i)),
            w.get(self.next),
        ) {
            (Some(&a), Some(&b)) => segment_distance(position, a, b),
            (None, Some(&b)) => distance(position, b),
            _ => f32::INFINITY,
        }
    }
}

fn distance(a: [f32; 2], b: [f32; 2]) -> f32 {
    libm::hypotf(a[0] - b[0], a[1] - b[1])
}
