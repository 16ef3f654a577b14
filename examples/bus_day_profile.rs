//! One day of bus duty as an SoC/temperature profile, for the side-by-side check against NREL
//! BLAST-Lite (`benches/blast_lite_check.sh`, docs/validation.md §9).
//!
//! The day: `--trips N` runs (default 40) of `ebus-12m` on WLTC class 3 low under `--policy`
//! (default nominal) back to back, each starting where the last ended; a charge back to the
//! start SoC at 0.2C; rest at the start SoC for the rest of the 24 h. The trip's own SoC and
//! cell temperature are taken every second.
//!
//! Writes the profile (`time_s,soc,temperature_c`) to `--out FILE` and prints one JSON object:
//! our service life from the same profile (every cycle model with the calendar model), and
//! the shortcut of `DrivenRun::service_life` at the same duty, which it should match.
//!
//! `cargo run --release --example bus_day_profile -- --out target/bus-day.csv [--policy P]`

use std::fmt::Write as _;

use ecotwin::degradation::{
    cycle_models, profile_stress, CalendarAgeing, DailyDuty, Swierczynski2015,
};
use ecotwin::driver::Policy;
use ecotwin::sim::policy_problem::BusPolicyProblem;

fn main() -> Result<(), ecotwin::Error> {
    let args: Vec<String> = std::env::args().collect();
    let arg = |k: &str| {
        args.iter()
            .position(|a| a == k)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let policy = Policy::builtin(&arg("--policy").unwrap_or_else(|| "nominal".into()))?;
    let trips: usize = arg("--trips").and_then(|s| s.parse().ok()).unwrap_or(40);
    let problem = BusPolicyProblem::default_bus()?;
    let run = problem.run(&policy, true)?;
    let rows = &run.trace.rows;
    let duty = DailyDuty {
        trips_per_day: trips as f64,
        ..DailyDuty::default()
    };
    let (mut t, mut soc, mut temp) = (vec![0.0], vec![run.start_soc], vec![25.0]);
    let trip_s = run.summary.time_s;
    for i in 0..trips {
        let t0 = i as f64 * trip_s;
        let ds = i as f64 * run.delta_soc;
        let mut next = 1.0;
        for r in rows {
            if r.time_s + 1e-9 >= next || std::ptr::eq(r, rows.last().unwrap_or(r)) {
                t.push(t0 + r.time_s);
                soc.push(r.soc - ds);
                temp.push(r.cell_temperature_c);
                next = r.time_s.floor() + 1.0;
            }
        }
    }
    // charge back to the start SoC at the duty's rate, then rest
    let (soc_end, t_end) = (*soc.last().unwrap_or(&0.0), *t.last().unwrap_or(&0.0));
    let charge_s = (run.start_soc - soc_end) / duty.charge_c_rate * 3600.0;
    let steps = (charge_s / 60.0).ceil().max(1.0) as usize;
    for k in 1..=steps {
        let f = k as f64 / steps as f64;
        t.push(t_end + f * charge_s);
        soc.push(soc_end + f * (run.start_soc - soc_end));
        temp.push(duty.rest_temperature_c);
    }
    let rest_start = *t.last().unwrap_or(&0.0);
    let mut tr = rest_start;
    while tr + 600.0 < 86_400.0 {
        tr += 600.0;
        t.push(tr);
        soc.push(run.start_soc);
        temp.push(duty.rest_temperature_c);
    }
    t.push(86_400.0);
    soc.push(run.start_soc);
    temp.push(duty.rest_temperature_c);

    let models = cycle_models();
    let stress = profile_stress(&t, &soc, &temp, run.cell_capacity_ah, &models)?;
    let from_profile = stress.years_to_loss(100.0 - duty.target_capacity_pct);
    let shortcut = run.service_life(&duty)?;
    if let Some(path) = arg("--out") {
        let mut csv = String::from("time_s,soc,temperature_c\n");
        for k in 0..t.len() {
            let _ = writeln!(csv, "{:.3},{:.7},{:.4}", t[k], soc[k], temp[k]);
        }
        ecotwin::io::write_atomic(std::path::Path::new(&path), csv.as_bytes())?;
    }
    // calendar only, at rest at the start SoC and 25 °C
    let cal = Swierczynski2015;
    let k = cal.rate_pct(run.start_soc, duty.rest_temperature_c);
    let months = ((100.0 - duty.target_capacity_pct) / k).powf(1.0 / cal.exponent());
    let json = serde_json::json!({
        "calendar_only_years": months * cal.time_unit_s() / (365.25 * 86_400.0),
        "start_soc": run.start_soc,
        "policy": policy.name,
        "trips_per_day": trips,
        "trip_s": trip_s,
        "delta_soc_per_trip": run.delta_soc,
        "cell_capacity_ah": run.cell_capacity_ah,
        "day_cell_throughput_ah": stress.cell_throughput_ah,
        "day_equivalent_full_cycles": stress.cell_throughput_ah / (2.0 * run.cell_capacity_ah),
        "life_from_profile": from_profile
            .iter()
            .map(|(m, y, cyc, cal)| serde_json::json!({
                "cycle_model": m, "years": y, "cycle_loss_pct": cyc, "calendar_loss_pct": cal
            }))
            .collect::<Vec<_>>(),
        "life_shortcut": shortcut,
    });
    println!("{json}");
    Ok(())
}
