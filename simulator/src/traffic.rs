//! Other vessels: random traffic generated near the route ahead, or recorded traffic replayed.

use rand::{Rng, RngExt};
use vnplv_interfaces::LandGrid;

use crate::ais::{StaticVessel, Track};
use crate::config::TrafficConfig;

/// Where the other vessels come from.
#[derive(Debug, Clone, Default, PartialEq)]
pub enum TrafficSource {
    /// No other vessels.
    #[default]
    None,
    /// Random vessels near the route ahead (see [`TrafficConfig`]).
    Random,
    /// Recorded traffic: static vessels and AIS tracks (the paper's scenario, or any AIS CSV).
    Replay {
        /// Vessels at anchor.
        statics: Vec<StaticVessel>,
        /// Vessels under way.
        tracks: Vec<Track>,
        /// Hull radius of the tracked vessels, metres.
        track_radius_m: f32,
    },
}

/// One other vessel now.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrafficVessel {
    /// Stable identifier within a mission.
    pub id: u32,
    /// Metres.
    pub position: [f32; 2],
    /// Metres per second.
    pub velocity: [f32; 2],
    /// Hull radius, metres.
    pub radius: f32,
    /// Whether it takes part (a random slot with no room to appear is idle).
    pub active: bool,
}

/// What random traffic needs to know of the world.
#[derive(Debug, Clone, Copy)]
pub struct TrafficContext<'a> {
    /// The land raster.
    pub grid: &'a LandGrid<'a>,
    /// Our vessel's route from its current position on: where traffic appears.
    pub route_ahead: &'a [[f32; 2]],
    /// Our vessel.
    pub vessel: [f32; 2],
}

/// The other vessels of one environment.
#[derive(Debug, Clone, Default)]
pub struct Traffic {
    /// Every vessel, active or not, in a fixed order.
    pub vessels: Vec<TrafficVessel>,
    next_id: u32,
}

impl Traffic {
    /// Places the traffic of a new mission at time 0.
    pub fn reset(
        &mut self,
        source: &TrafficSource,
        cfg: &TrafficConfig,
        ctx: TrafficContext<'_>,
        rng: &mut impl Rng,
    ) {
        self.vessels.clear();
        self.next_id = 1;
        match source {
            TrafficSource::None => {}
            TrafficSource::Random => {
                for _ in 0..cfg.count {
                    let v = self.spawn(cfg, ctx, rng);
                    self.vessels.push(v);
                }
            }
            TrafficSource::Replay {
                statics,
                tracks,
                track_radius_m,
            } => {
                for s in statics {
                    let id = self.take_id();
                    self.vessels.push(TrafficVessel {
                        id,
                        position: s.position,
                        velocity: [0.0; 2],
                        radius: s.radius,
                        active: true,
                    });
                }
                // A vessel first reported hours into the file was on the water from the start,
                // on its track's mirror image: a day's file put the whole day's vessels out at
                // once.
                for t in tracks {
                    let id = self.take_id();
                    let (position, velocity) = t.at(0.0);
                    self.vessels.push(TrafficVessel {
                        id,
                        position,
                        velocity,
                        radius: *track_radius_m,
                        active: t.first_seen() <= 0.0,
                    });
                }
            }
        }
    }

    /// Random traffic decides, once a decision: vessels left far behind appear ahead again,
    /// and a vessel about to meet land turns.
    pub fn decide(
        &mut self,
        source: &TrafficSource,
        cfg: &TrafficConfig,
        ctx: TrafficContext<'_>,
        rng: &mut impl Rng,
    ) {
        if *source != TrafficSource::Random {
            return;
        }
        for i in 0..self.vessels.len() {
            let v = self.vessels[i];
            if !v.active || dist(v.position, ctx.vessel) > cfg.despawn_m {
                self.vessels[i] = self.spawn(cfg, ctx, rng);
                continue;
            }
            // A vessel that found no water heading stood still, and the way ahead of a standing
            // vessel is always clear: it stayed parked, across a channel as like as not, until
            // it was despawned. It looks again, at a speed of its own.
            let speed = norm(v.velocity);
            if speed == 0.0 || !clear_ahead(ctx.grid, v.position, v.velocity, cfg.lookahead_s) {
                let speed = if speed > 0.0 {
                    speed
                } else {
                    rng.random_range(cfg.speed_mps[0]..=cfg.speed_mps[1])
                };
                self.vessels[i].velocity =
                    water_heading(ctx.grid, v.position, speed, cfg.lookahead_s, rng)
                        .unwrap_or([0.0; 2]);
            }
        }
    }

    /// Moves every vessel to time `t` (seconds since the mission began), `dt` after the last.
    pub fn advance(&mut self, source: &TrafficSource, t: f64, dt: f32) {
        match source {
            TrafficSource::None => {}
            TrafficSource::Random => {
                for v in self.vessels.iter_mut().filter(|v| v.active) {
                    v.position = [
                        v.position[0] + v.velocity[0] * dt,
                        v.position[1] + v.velocity[1] * dt,
                    ];
                }
            }
            TrafficSource::Replay {
                statics, tracks, ..
            } => {
                for (v, tr) in self.vessels[statics.len()..].iter_mut().zip(tracks) {
                    let (p, vel) = tr.at(t);
                    v.position = p;
                    v.velocity = vel;
                    v.active = t >= tr.first_seen();
                }
            }
        }
    }

    fn take_id(&mut self) -> u32 {
        self.next_id += 1;
        self.next_id - 1
    }

    /// A new random vessel near the route ahead, in water, clear of ours; idle if no place
    /// was found in a few tries.
    fn spawn(
        &mut self,
        cfg: &TrafficConfig,
        ctx: TrafficContext<'_>,
        rng: &mut impl Rng,
    ) -> TrafficVessel {
        let id = self.take_id();
        for _ in 0..24 {
            let s = rng.random_range(cfg.ahead_m[0]..cfg.ahead_m[1]);
            let Some((p, dir)) = point_along(ctx.route_ahead, s) else {
                break;
            };
            let off = rng.random_range(-cfg.lateral_m..=cfg.lateral_m);
            let q = [p[0] - dir[1] * off, p[1] + dir[0] * off];
            if ctx.grid.is_land(q[0], q[1]) || dist(q, ctx.vessel) < cfg.min_spawn_gap_m {
                continue;
            }
            let speed = rng.random_range(cfg.speed_mps[0]..=cfg.speed_mps[1]);
            let Some(velocity) = water_heading(ctx.grid, q, speed, cfg.lookahead_s, rng) else {
                continue;
            };
            return TrafficVessel {
                id,
                position: q,
                velocity,
                radius: cfg.radius_m,
                active: true,
            };
        }
        TrafficVessel {
            id,
            position: [f32::NAN; 2],
            velocity: [0.0; 2],
            radius: cfg.radius_m,
            active: false,
        }
    }
}

/// A random heading at `speed` whose next `lookahead_s` seconds stay in water.
fn water_heading(
    grid: &LandGrid<'_>,
    p: [f32; 2],
    speed: f32,
    lookahead_s: f32,
    rng: &mut impl Rng,
) -> Option<[f32; 2]> {
    (0..12).find_map(|_| {
        let a: f32 = rng.random_range(0.0..std::f32::consts::TAU);
        let v = [speed * a.cos(), speed * a.sin()];
        clear_ahead(grid, p, v, lookahead_s).then_some(v)
    })
}

fn clear_ahead(grid: &LandGrid<'_>, p: [f32; 2], v: [f32; 2], lookahead_s: f32) -> bool {
    grid.segment_is_water(
        (p[0], p[1]),
        (p[0] + v[0] * lookahead_s, p[1] + v[1] * lookahead_s),
    )
}

/// The point at arc length `s` along a polyline and the unit direction there; past its end,
/// along its last leg carried on. (Clamped to the end, every draw past it put a vessel on the
/// destination: 78 % of the traffic of the 0.01° bin started within 300 m of it.)
fn point_along(line: &[[f32; 2]], mut s: f32) -> Option<([f32; 2], [f32; 2])> {
    for w in line.windows(2) {
        let l = dist(w[0], w[1]);
        if l <= 0.0 {
            continue;
        }
        let dir = [(w[1][0] - w[0][0]) / l, (w[1][1] - w[0][1]) / l];
        if s <= l {
            return Some(([w[0][0] + dir[0] * s, w[0][1] + dir[1] * s], dir));
        }
        s -= l;
    }
    let last = line.windows(2).rev().find(|w| dist(w[0], w[1]) > 0.0)?;
    let l = dist(last[0], last[1]);
    let dir = [(last[1][0] - last[0][0]) / l, (last[1][1] - last[0][1]) / l];
    Some(([last[1][0] + dir[0] * s, last[1][1] + dir[1] * s], dir))
}

/// Euclidean distance.
pub fn dist(a: [f32; 2], b: [f32; 2]) -> f32 {
    (a[0] - b[0]).hypot(a[1] - b[1])
}

fn norm(v: [f32; 2]) -> f32 {
    v[0].hypot(v[1])
}
