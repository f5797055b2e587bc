//! The learner's standing check: `Agent` on Pendulum-v1 (`dual_arm_sac::sac::pendulum`), the
//! deterministic mean return of 10 episodes every 2 000 steps.
//!
//! ```sh
//! cargo run --release --example pendulum -- [STEPS] [WIDTH]
//! ```

use dual_arm_sac::sac::NetworkShape;
use dual_arm_sac::sac::pendulum::{evaluate, pendulum_config, train_pendulum};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    let steps: usize = args.get(1).map_or(Ok(20_000), |s| s.parse())?;
    let width: usize = args.get(2).map_or(Ok(256), |s| s.parse())?;
    let config = pendulum_config(NetworkShape {
        hidden_width: width,
        hidden_layers: 2,
    });
    let start = std::time::Instant::now();
    train_pendulum(config, steps, 0, 2_000, |step, agent| {
        println!(
            "step {step:6}: mean return {:8.1} (10 episodes, deterministic), α {:.3}, {:.0} s",
            evaluate(agent, 10, 99),
            agent.alpha(),
            start.elapsed().as_secs_f64()
        );
    })?;
    Ok(())
}
