//! A digest of the fixed-size kernel's Q-values, bit for bit, over the real Halifax views of
//! the bench's walk and some random non-binary ones: an optimisation of the kernel that claims
//! to change no bit must leave it unchanged (on the same CPU and instruction level).
//! `cargo run --release -p vnplv-tools --example kernel_digest -- [POLICY.onnx] [STEPS] [portable]`

use vnplv_controller::interfaces::{LandGrid, RoutePlanner, WaypointTable};
use vnplv_controller::policy::load_policy;
use vnplv_controller::synthetic_walk::{WalkConfig, synthetic_missions};
use vnplv_controller::{QEngine, StaticQNet, build_local_view};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args
        .first()
        .map_or("data/halifax/policies/vnplv.onnx", |s| s.as_str());
    let steps: usize = args.get(1).map_or(Ok(20_000), |s| s.parse())?;
    let policy = load_policy(path)?;
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/halifax");
    let map = std::fs::read(data.join("map.bin"))?;
    let table = std::fs::read(data.join("waypoints.bin"))?;
    let grid = LandGrid::from_bytes(&map)?;
    let planner = RoutePlanner::new(WaypointTable::from_bytes(&table)?, grid)?;
    let missions = synthetic_missions(&planner, steps, &WalkConfig::default());
    let mut engine = policy.static_engine()?;
    if let (Some("portable"), StaticQNet::Vnplv(n)) =
        (args.get(2).map(|s| s.as_str()), engine.as_mut())
    {
        n.set_isa(vnplv_controller::Isa::portable());
    }
    let layout = policy.family().view_layout().unwrap_or_default();
    let mut view = vec![0.0f32; layout.len()];
    // FNV-1a over the Q-values' bits.
    let mut digest: u64 = 0xcbf2_9ce4_8422_2325;
    let mut add = |q: &[f32; 8]| {
        for v in q {
            digest = (digest ^ u64::from(v.to_bits())).wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut views = 0usize;
    for m in &missions {
        for o in &m.observations {
            build_local_view(&grid, o, m.destination, layout, &mut view)?;
            let mut q = [0.0f32; 8];
            engine.q_values(view.as_slice(), &mut q)?;
            add(&q);
            views += 1;
        }
    }
    let mut s: u32 = 7;
    for _ in 0..300 {
        for v in view.iter_mut() {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            *v = if s.is_multiple_of(3) {
                (s % 1000) as f32 / 1000.0
            } else {
                0.0
            };
        }
        let mut q = [0.0f32; 8];
        engine.q_values(view.as_slice(), &mut q)?;
        add(&q);
        views += 1;
    }
    let isa = match engine.as_ref() {
        StaticQNet::Vnplv(n) => n.isa().name(),
        StaticQNet::Vvn(_) => "mlp",
    };
    println!("{views} views, isa {isa}, digest {digest:016x}");
    Ok(())
}
