//! scratch
use grasp_solvers::random::{GraspSampler, wrench_directions};
use grasp_solvers::*;
use rand::SeedableRng;
fn main() {
    let mag: Magnitude = std::env::args()
        .nth(1)
        .unwrap_or("normal-max".into())
        .parse()
        .unwrap();
    let grasps = GraspSampler::default().sample_many(1, 20).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2);
    let mut total = 0.0;
    let mut n = 0;
    let mut it = 0;
    for _ in 0..5 {
        for s in &grasps {
            let mut p = RayShooting::new(RayShootingSettings {
                dual_smoothing: std::env::var("SMOOTH")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(0.4),
                newton_gap: std::env::var("NGAP")
                    .ok()
                    .and_then(|v| v.parse().ok())
                    .unwrap_or(3e-2),
                ..Default::default()
            })
            .prepare(&s.grasp, mag)
            .unwrap();
            let ws = wrench_directions(&s.grasp, 200, &mut rng);
            let t = std::time::Instant::now();
            for d in &ws {
                let sol = p.solve(d).unwrap();
                it += sol.iterations;
            }
            total += t.elapsed().as_secs_f64();
            n += ws.len();
        }
    }
    println!(
        "{mag}: mean {:.2} us/solve, {:.1} it/solve, {:.0} ns/it",
        total / n as f64 * 1e6,
        it as f64 / n as f64,
        total * 1e9 / it as f64
    );
}
