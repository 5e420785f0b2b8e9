//! Times 200 s of simulated time at 1 kHz (the offline simulator's budget), for a TB3 in an
//! inverse-square field with a noisy, delayed 50 Hz sensor. Run with
//! `cargo run --release -p lightseek-world --example step_cost`.

use std::time::Instant;

use lightseek_world::{
    Field, InverseSquareField, LightSensorModel, PlantCommand, PlantConfig, PoseReference, SourcePath, Tb3PlantParams,
    World, WorldConfig,
};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let config = WorldConfig {
        dt_s: 0.001,
        field: Field::from(InverseSquareField::from_peak(1000.0, 0.05, 0.5, SourcePath::fixed(1.0, 1.0))?),
        plant: PlantConfig::Tb3 {
            x_m: 0.0,
            y_m: 0.0,
            theta_rad: 0.0,
            reference: PoseReference::Axle,
            params: Tb3PlantParams::default(),
        },
        sensor: LightSensorModel { noise_rel: 0.01, latency_s: 0.01, ..LightSensorModel::ideal(0.02) },
    };
    let mut world = World::new(&config)?;
    let start = Instant::now();
    let mut sum = 0.0;
    for i in 0..200_000u32 {
        let t = f64::from(i) * 0.001;
        let cmd = PlantCommand::Wheels { left_radps: 3.0 + (30.0 * t).sin(), right_radps: 3.0 + (30.0 * t).cos() };
        if let Some(r) = world.step(cmd)? {
            sum += r.value;
        }
        // What a recorder would read every step.
        sum += world.ground_truth().true_light * 1e-9;
    }
    let elapsed = start.elapsed();
    println!(
        "200000 steps in {:.1} ms ({:.0} ns/step), checksum {sum:.3}",
        elapsed.as_secs_f64() * 1e3,
        elapsed.as_secs_f64() * 1e9 / 200_000.0
    );
    Ok(())
}
