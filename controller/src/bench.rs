//! The controller benchmark behind `vnplv bench controller`: whole steps on realistic
//! observations, the fixed-size kernel and tract over the same policy, in the same run.
//!
//! Both controllers see the same observations ([`crate::synthetic_walk`] on the given map);
//! each mission is planned with [`Controller::start_mission`] outside the timed step, as a
//! mission upload is, so the figures are the control loop's. Allocations are counted while
//! the fixed-size controller steps, when [`crate::alloc_count::CountingAllocator`] is the
//! global allocator.

use std::string::String;
use std::time::Instant;
use std::vec::Vec;

use crate::alloc_count::{is_installed, thread_allocations};
use crate::config::ControllerConfig;
use crate::controller::Controller;
use crate::interfaces::RoutePlanner;
use crate::policy::{Policy, PolicyError};
use crate::q_engine::QEngine;
use crate::synthetic_walk::{Mission, WalkConfig, synthetic_missions};

/// Latency percentiles, nanoseconds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LatencyNs {
    /// Median.
    pub p50: u64,
    /// 99th percentile.
    pub p99: u64,
    /// Worst.
    pub max: u64,
}

impl LatencyNs {
    /// Percentiles of samples (sorted in place).
    pub fn of(samples: &mut [u64]) -> Self {
        samples.sort_unstable();
        let at = |q: f64| {
            let i = ((samples.len() as f64 - 1.0) * q).round() as usize;
            samples.get(i).copied().unwrap_or(0)
        };
        Self {
            p50: at(0.5),
            p99: at(0.99),
            max: samples.last().copied().unwrap_or(0),
        }
    }
}

/// What the benchmark measured.
#[derive(Debug, Clone, PartialEq)]
pub struct BenchReport {
    /// Steps timed for each engine.
    pub steps: usize,
    /// The fixed-size kernel's step.
    pub static_ns: LatencyNs,
    /// tract's step.
    pub tract_ns: LatencyNs,
    /// tract's median over the kernel's.
    pub speedup_p50: f64,
    /// Allocations per step of the fixed-size controller; `None` when the counting allocator
    /// is not installed.
    pub allocs_per_step: Option<f64>,
    /// Steps whose commands differed between the two engines.
    pub command_mismatches: usize,
    /// The kernel's instruction level.
    pub isa: &'static str,
}

impl BenchReport {
    /// `{"static_ns":{"p50":…,"p99":…,"max":…},"tract_ns":{…},"speedup_p50":…,"allocs_per_step":…}`
    /// plus `steps`, `command_mismatches` and `isa`; `allocs_per_step` is `null` when not
    /// counted.
    pub fn to_json(&self) -> String {
        let l =
            |l: &LatencyNs| std::format!(r#"{{"p50":{},"p99":{},"max":{}}}"#, l.p50, l.p99, l.max);
        let allocs = self
            .allocs_per_step
            .map_or_else(|| "null".into(), |a| std::format!("{a}"));
        std::format!(
            r#"{{"static_ns":{},"tract_ns":{},"speedup_p50":{:.2},"allocs_per_step":{},"steps":{},"command_mismatches":{},"isa":"{}"}}"#,
            l(&self.static_ns),
            l(&self.tract_ns),
            self.speedup_p50,
            allocs,
            self.steps,
            self.command_mismatches,
            self.isa
        )
    }
}

/// The most steps [`bench_controller`] times: each is an observation held in memory (440 B)
/// and a tract step (tens of µs), so a million is half a GB and a minute or two.
pub const MAX_BENCH_STEPS: usize = 1_000_000;

/// Runs `steps` (1 ..= [`MAX_BENCH_STEPS`]; more are cut to it) timed steps of each engine
/// over `policy` on `planner`'s map.
pub fn bench_controller(
    planner: RoutePlanner<'_>,
    policy: &Policy,
    steps: usize,
    seed: u64,
) -> Result<BenchReport, PolicyError> {
    let steps = steps.min(MAX_BENCH_STEPS);
    let walk = WalkConfig {
        seed,
        ..WalkConfig::default()
    };
    let missions = synthetic_missions(&planner, steps, &walk);
    let config = ControllerConfig::for_map(planner.grid());
    let mut fast = Controller::<_>::new(planner, policy.static_engine()?, config)
        .map_err(|e| PolicyError::Unsupported(std::format!("{e}")))?;
    let isa = match fast.engine().as_ref() {
        crate::StaticQNet::Vnplv(n) => n.isa().name(),
        crate::StaticQNet::Vvn(_) => "portable",
    };
    let mut reference = Controller::<_>::new(planner, policy.tract_engine()?, config)
        .map_err(|e| PolicyError::Unsupported(std::format!("{e}")))?;
    let counting = is_installed();
    let (mut fast_ns, fast_cmds, allocs) = run(&mut fast, &missions, steps, counting);
    let (mut tract_ns, tract_cmds, _) = run(&mut reference, &missions, steps, false);
    let command_mismatches = fast_cmds
        .iter()
        .zip(&tract_cmds)
        .filter(|(a, b)| (a.action, a.status) != (b.action, b.status))
        .count();
    let (static_ns, tract_ns) = (LatencyNs::of(&mut fast_ns), LatencyNs::of(&mut tract_ns));
    Ok(BenchReport {
        steps: fast_ns.len(),
        static_ns,
        tract_ns,
        speedup_p50: tract_ns.p50 as f64 / static_ns.p50.max(1) as f64,
        allocs_per_step: counting.then(|| allocs as f64 / fast_ns.len().max(1) as f64),
        command_mismatches,
        isa,
    })
}

/// Steps through the missions; returns per-step nanoseconds, the commands and the allocations
/// made inside the timed steps.
fn run<E: QEngine>(
    c: &mut Controller<'_, E>,
    missions: &[Mission],
    steps: usize,
    count_allocs: bool,
) -> (Vec<u64>, Vec<crate::interfaces::Command>, u64) {
    let mut ns = Vec::with_capacity(steps);
    let mut cmds = Vec::with_capacity(steps);
    let mut allocs = 0;
    'all: for m in missions {
        // Untimed, like a mission upload. A failure shows up as NoRoute steps.
        let _ = c.start_mission(m.origin, m.destination);
        for obs in &m.observations {
            if ns.len() == steps {
                break 'all;
            }
            let before = if count_allocs {
                thread_allocations()
            } else {
                0
            };
            let t = Instant::now();
            let cmd = c.step(obs);
            let dt = t.elapsed();
            if count_allocs {
                allocs += thread_allocations() - before;
            }
            ns.push(dt.as_nanos() as u64);
            cmds.push(cmd);
        }
    }
    (ns, cmds, allocs)
}
