//! `vnplv-train`: trains a VNPLV or VVN policy and exports `DIR/policy.onnx`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, ValueEnum};
use vnplv_controller::interfaces::local_view::ViewLayout;
use vnplv_controller::network::Family;
use vnplv_simulator::mission::parse_missions_per_bin;
use vnplv_simulator::scene::MapData;
use vnplv_trainer::preset::{Hyper, ShieldTraining};
use vnplv_trainer::train::{TrainRequest, train};

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Algo {
    /// The CNN over the local view, toward the planner's intermediary goals.
    Vnplv,
    /// The MLP on origin and destination only (the paper's baseline).
    Vvn,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum TrainShield {
    /// No shield: collisions are sailed and end the mission with their penalty.
    Off,
    /// The shield replaces unsafe moves; the network never meets a collision.
    On,
    /// As `on`, and each first choice the shield replaced is stored ending with a
    /// collision's penalty.
    Penalised,
}

/// A `--view` value: a layout's name.
fn parse_layout(s: &str) -> Result<ViewLayout, String> {
    ViewLayout::parse(s).ok_or_else(|| {
        "must be snapshot, or motion channels joined by + (next, swept, zone: e.g. zone, next+zone)"
            .to_string()
    })
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Preset {
    /// The paper's DQN settings (RMSprop, batch 32, an update every 100 steps, no mask).
    Paper,
    /// Double DQN, Huber, Adam, 3-step returns, 8 symmetries, the safety mask, no traffic
    /// shield.
    Improved,
}

/// Trains a policy with DQN in the in-process simulator and writes DIR/policy.onnx,
/// DIR/train.csv, DIR/curves.png, DIR/summary.json and DIR/checkpoint/.
#[derive(Debug, Parser)]
#[command(version, about)]
struct Args {
    /// Which agent.
    #[arg(long, value_enum, default_value_t = Algo::Vnplv)]
    algo: Algo,
    /// Which settings.
    #[arg(long, value_enum, default_value_t = Preset::Improved)]
    preset: Preset,
    /// The local view the VNPLV network reads (local view v2): `snapshot` (v1: land,
    /// obstacles, goal) or motion channels joined by + (`next`, `swept`, `zone`) [default:
    /// zone; not read with --algo vvn, whose input is four coordinates].
    #[arg(long, value_name = "LAYOUT", value_parser = parse_layout)]
    view: Option<ViewLayout>,
    /// Override how the preset trains with the traffic shield (both presets: off).
    #[arg(long, value_enum)]
    train_shield: Option<TrainShield>,
    /// Environment steps (decisions) in all.
    #[arg(long, default_value_t = 200_000)]
    steps: u64,
    /// Seed of the network, missions, traffic and exploration.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output folder.
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// Map folder holding map.bin, waypoints.bin and land.geojson.
    #[arg(long, value_name = "DIR", default_value = "data/halifax")]
    map: PathBuf,
    /// Train without other vessels.
    #[arg(long)]
    no_traffic: bool,
    /// Training missions per distance bin.
    #[arg(long, default_value_t = 200, value_parser = parse_missions_per_bin)]
    missions_per_bin: usize,
    /// Steps between rows of train.csv.
    #[arg(long, default_value_t = 2_000)]
    log_every: u64,
    /// Steps between checkpoints.
    #[arg(long, default_value_t = 20_000)]
    checkpoint_every: u64,
    /// Continue from DIR/checkpoint (weights, optimiser state, step count; the replay buffer
    /// is refilled).
    #[arg(long)]
    resume: bool,
    /// Inputs on which the export is checked against tract and the fixed-size engine.
    #[arg(long, default_value_t = 1_000)]
    check_inputs: usize,
    /// Threads for burn's kernels (0: all cores).
    #[arg(long, default_value_t = 0)]
    threads: usize,
    /// Override the preset's environment steps per update.
    #[arg(long)]
    train_every: Option<usize>,
    /// Only redraw DIR/curves.png from DIR/train.csv, then exit.
    #[arg(long)]
    curves_only: bool,
    /// Override the preset's batch size.
    #[arg(long)]
    batch: Option<usize>,
    /// Override the preset's learning rate.
    #[arg(long, allow_negative_numbers = true)]
    lr: Option<f64>,
}

fn main() -> std::process::ExitCode {
    // One line, whatever RUST_BACKTRACE says: the reasons chained, no backtrace.
    match run(Args::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("vnplv-train: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(a: Args) -> Result<()> {
    if a.curves_only {
        let csv = a.out.join("train.csv");
        let rows = vnplv_trainer::curves::read(&csv)
            .with_context(|| format!("reading {}", csv.display()))?;
        // An empty or cut log drew a blank chart over the run's curves.
        anyhow::ensure!(
            !rows.is_empty(),
            "{}: no rows to draw (not a vnplv-train log, or one cut short)",
            csv.display()
        );
        let png = a.out.join("curves.png");
        vnplv_trainer::curves::draw(&rows, &png).map_err(anyhow::Error::msg)?;
        eprintln!("wrote {} from {} rows", png.display(), rows.len());
        return Ok(());
    }
    for (name, v) in [
        ("--steps", a.steps),
        ("--log-every", a.log_every),
        ("--checkpoint-every", a.checkpoint_every),
        ("--check-inputs", a.check_inputs as u64),
        ("--batch", a.batch.map_or(1, |b| b as u64)),
        ("--train-every", a.train_every.map_or(1, |k| k as u64)),
    ] {
        anyhow::ensure!(v >= 1, "{name} must be at least 1");
    }
    // As `vnplv eval`'s bound: more threads than any machine here has only thrash, and a
    // hundred thousand of them filled 31 GB of address space before the first step.
    anyhow::ensure!(
        a.threads <= 1024,
        "--threads {} is more than 1024",
        a.threads
    );
    if a.threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(a.threads)
            .build_global()
            .context("starting the thread pool")?;
    }
    anyhow::ensure!(
        a.algo == Algo::Vnplv || a.view.is_none(),
        "--view is not read with --algo vvn (its network reads four coordinates, no view)"
    );
    let family = match a.algo {
        Algo::Vnplv => Family::Vnplv(a.view.unwrap_or(ViewLayout::DEFAULT)),
        Algo::Vvn => Family::Vvn,
    };
    let mut hyper = match a.preset {
        Preset::Paper => Hyper::paper(family),
        Preset::Improved => Hyper::improved(family),
    };
    if let Some(s) = a.train_shield {
        anyhow::ensure!(
            hyper.masked || s == TrainShield::Off,
            "--train-shield {} needs the safety mask, which --preset paper trains without",
            format!("{s:?}").to_lowercase()
        );
        hyper.shield = match s {
            TrainShield::Off => ShieldTraining::Off,
            TrainShield::On => ShieldTraining::On,
            TrainShield::Penalised => ShieldTraining::Penalised,
        };
    }
    if let Some(k) = a.train_every {
        hyper.train_every = k;
    }
    if let Some(b) = a.batch {
        hyper.batch = b;
    }
    if let Some(lr) = a.lr {
        anyhow::ensure!(
            lr.is_finite() && lr > 0.0 && lr <= 1.0,
            "--lr must be in (0, 1]"
        );
        hyper.lr = lr;
    }
    // Fewer steps than the warm-up exported an untrained policy with a zero exit.
    let first_update = (hyper.warmup.min(hyper.replay) as u64).max(hyper.train_every as u64);
    anyhow::ensure!(
        a.steps > first_update,
        "--steps must exceed {first_update}: the first update comes after the preset's warm-up"
    );
    anyhow::ensure!(hyper.batch <= 4_096, "--batch must be 1..=4096");
    anyhow::ensure!(
        a.check_inputs <= 100_000,
        "--check-inputs must be 1..=100000 (each holds a whole view)"
    );
    let data = MapData::load(&a.map).with_context(|| format!("loading {}", a.map.display()))?;
    let scene = data.scene()?;
    let req = TrainRequest {
        family,
        preset: format!("{:?}", a.preset).to_lowercase(),
        hyper,
        steps: a.steps,
        seed: a.seed,
        out: a.out.clone(),
        traffic: !a.no_traffic,
        missions_per_bin: a.missions_per_bin,
        log_every: a.log_every,
        checkpoint_every: a.checkpoint_every,
        resume: a.resume,
        check_inputs: a.check_inputs,
    };
    let bar = indicatif::ProgressBar::new(a.steps).with_style(
        indicatif::ProgressStyle::with_template(
            "[{elapsed_precise}] [{bar:25}] {pos}/{len} steps  {msg}  eta {eta}",
        )
        .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    // Without a terminal the bar draws nothing (under nohup, CI or tee a 20-minute run said
    // nothing until its end): each report goes out as a line instead.
    let lines = bar.is_hidden();
    let summary = train(&scene, &req, &|step, total, msg| {
        bar.set_position(step);
        bar.set_message(msg.to_string());
        if lines {
            eprintln!("step {step}/{total}: {msg}");
        }
    })?;
    bar.finish_and_clear();
    println!("{}", serde_json::to_string_pretty(&summary)?);
    eprintln!(
        "wrote {} ({} steps, {:.0} s, {:.0} steps/s; tract max rel |ΔQ| {:.1e}, fixed-size {:.1e} on {} inputs)",
        summary.policy.display(),
        summary.steps,
        summary.wall_s,
        summary.steps_per_s,
        summary.agreement.tract_max_rel,
        summary.agreement.static_max_rel,
        summary.agreement.inputs
    );
    Ok(())
}
