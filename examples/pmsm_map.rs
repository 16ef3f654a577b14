//! The bus motor's efficiency (motor and inverter, from the loss model) against FASTSim's
//! baseline curve for large motors (docs/validation.md §8.2).
//!
//! FASTSim gives the efficiency of a motor and its controller as a function of the output
//! power as a fraction of the peak: `LARGE_BASELINE_EFF` = [0.83, 0.85, 0.87, 0.89, 0.90,
//! 0.91, 0.93, 0.94, 0.94, 0.93, 0.92] at [0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.2, 0.4, 0.6, 0.8,
//! 1.0], shifted so that its peak is `modern_max` = 0.95 (fastsim-core `params.rs` and
//! `vehicle` set-up). Prints our efficiency along that axis at four motor speeds, and the
//! motoring energy of the nominal WLTC class 3 low trip through both curves; with `--plot DIR`
//! draws them.
//!
//! `cargo run --release --example pmsm_map -- [--plot DIR]`

use ecotwin::driver::Policy;
use ecotwin::plot::{Axis, Figure, Line, Panel};
use ecotwin::sim::policy_problem::BusPolicyProblem;
use ecotwin::vehicle::{presets, Vehicle};

const FRACTIONS: [f64; 11] = [0.0, 0.02, 0.04, 0.06, 0.08, 0.1, 0.2, 0.4, 0.6, 0.8, 1.0];
const LARGE_BASELINE_EFF: [f64; 11] = [
    0.83, 0.85, 0.87, 0.89, 0.90, 0.91, 0.93, 0.94, 0.94, 0.93, 0.92,
];
const MODERN_MAX: f64 = 0.95;

fn fastsim_eff(fraction: f64) -> f64 {
    let shift = MODERN_MAX - 0.94;
    let f = fraction.clamp(0.0, 1.0);
    let k = FRACTIONS
        .partition_point(|&x| x <= f)
        .clamp(1, FRACTIONS.len() - 1);
    let (x0, x1) = (FRACTIONS[k - 1], FRACTIONS[k]);
    let (y0, y1) = (LARGE_BASELINE_EFF[k - 1], LARGE_BASELINE_EFF[k]);
    y0 + (y1 - y0) * (f - x0) / (x1 - x0) + shift
}

fn main() -> Result<(), ecotwin::Error> {
    let args: Vec<String> = std::env::args().collect();
    let Vehicle::PmsmEv(bus) = presets::vehicle("ebus-12m")? else {
        unreachable!("ebus-12m is a PMSM EV")
    };
    let m = &bus.motor;
    let p_peak = m.params.peak_power_w;
    let mut lines = Vec::new();
    println!("| output power / peak | FASTSim large motor | ours at 500 rpm | 1000 rpm | 1500 rpm | 2200 rpm |");
    println!("|---|---|---|---|---|---|");
    let speeds_rpm = [500.0, 1000.0, 1500.0, 2200.0];
    let fr: Vec<f64> = (1..=50).map(|i| i as f64 / 50.0).collect();
    for &f in &FRACTIONS[1..] {
        let mut row = format!("| {f:.2} | {:.3} |", fastsim_eff(f));
        for &n in &speeds_rpm {
            let w = n * std::f64::consts::PI / 30.0;
            let t = f * p_peak / w;
            let e = if t <= m.max_torque_nm(w) {
                m.efficiency(t, w)
            } else {
                f64::NAN
            };
            row += &if e.is_nan() {
                " – |".to_string()
            } else {
                format!(" {e:.3} |")
            };
        }
        println!("{row}");
    }
    for &n in &speeds_rpm {
        let w = n * std::f64::consts::PI / 30.0;
        let eff: Vec<f64> = fr
            .iter()
            .map(|&f| {
                let t = f * p_peak / w;
                if t <= m.max_torque_nm(w) {
                    m.efficiency(t, w)
                } else {
                    f64::NAN
                }
            })
            .collect();
        lines.push(Line::new(format!("loss model, {n:.0} rpm"), &fr, &eff));
    }
    let fs: Vec<f64> = fr.iter().map(|&f| fastsim_eff(f)).collect();
    lines.push(Line::new("FASTSim large-motor baseline", &fr, &fs));

    // the nominal trip's motoring energy through both curves
    let problem = BusPolicyProblem::default_bus()?;
    let run = problem.run(&Policy::builtin("nominal")?, true)?;
    let (mut shaft, mut dc_ours, mut dc_fastsim) = (0.0, 0.0, 0.0);
    let mut t_prev = 0.0;
    for r in &run.trace.rows {
        let dt = r.time_s - t_prev;
        t_prev = r.time_s;
        let mech = r.motor_torque_nm * r.motor_speed_rad_s;
        if mech > 0.0 {
            let (dc, _) = m.dc_power_w(r.motor_torque_nm, r.motor_speed_rad_s);
            shaft += mech * dt;
            dc_ours += dc * dt;
            dc_fastsim += mech / fastsim_eff(mech / p_peak) * dt;
        }
    }
    println!();
    println!(
        "nominal WLTC class 3 low trip, motoring: shaft {:.3} kWh; DC input {:.3} kWh with the loss model (mean efficiency {:.3}), {:.3} kWh with FASTSim's curve ({:.3}): {:+.1} %",
        shaft / 3.6e6,
        dc_ours / 3.6e6,
        shaft / dc_ours,
        dc_fastsim / 3.6e6,
        shaft / dc_fastsim,
        100.0 * (dc_ours / dc_fastsim - 1.0)
    );
    if let Some(dir) = args
        .iter()
        .position(|a| a == "--plot")
        .and_then(|i| args.get(i + 1))
    {
        let y = Axis::new("efficiency", "-").with_range(0.6, 1.0);
        let mut x = Axis::new("output power / peak power", "-").with_range(0.0, 1.0);
        x.ticks = Some(
            (0..=5)
                .map(|i| (i as f64 / 5.0, format!("{:.1}", i as f64 / 5.0)))
                .collect(),
        );
        let fig = Figure::new(
            "ebus-12m motor and inverter efficiency against FASTSim's large-motor curve",
        )
        .with_panel(Panel::lines(x, y, lines));
        let dir = std::path::Path::new(dir);
        fig.write_svg(&dir.join("pmsm-efficiency.svg"))?;
        fig.to_png(&dir.join("pmsm-efficiency.png"))?;
    }
    Ok(())
}
