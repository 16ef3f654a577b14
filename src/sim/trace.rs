//! Per-step record of every signal of a run, and its CSV form (units in the headers).

use std::fmt::Write as _;

use super::ledger::{Flow, Ledger};

/// Every signal at the end of one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct TraceRow {
    pub time_s: f64,
    pub distance_m: f64,
    pub speed_mps: f64,
    pub accel_mps2: f64,
    pub elevation_m: f64,
    pub throttle: f64,
    pub duty: f64,
    pub motor_speed_rad_s: f64,
    pub motor_current_a: f64,
    pub motor_torque_nm: f64,
    /// Freewheel engaged (1) or overrunning (0).
    pub engaged: bool,
    pub controller_efficiency: f64,
    pub battery_current_a: f64,
    pub battery_voltage_v: f64,
    pub battery_power_w: f64,
    pub soc: f64,
    pub drive_force_n: f64,
    pub rolling_force_n: f64,
    pub aero_force_n: f64,
    pub grade_force_n: f64,
    pub cornering_force_n: f64,
    /// Cumulative energies [J].
    pub energy: Ledger,
}

/// All rows of a run.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trace {
    pub rows: Vec<TraceRow>,
}

impl Trace {
    /// CSV text: one header row with units, one row per step.
    pub fn to_csv(&self) -> String {
        let mut out = String::with_capacity(self.rows.len() * 400 + 1000);
        out.push_str(
            "time_s,distance_m,speed_mps,accel_mps2,elevation_m,throttle,duty,motor_speed_rad_s,\
motor_current_a,motor_torque_nm,freewheel_engaged,controller_efficiency,battery_current_a,\
battery_voltage_v,battery_power_w,soc,drive_force_n,rolling_force_n,aero_force_n,grade_force_n,\
cornering_force_n,battery_energy_j,battery_chemical_energy_j,grade_work_j",
        );
        Ledger::write_loss_header(&mut out);
        out.push('\n');
        for r in &self.rows {
            let _ = write!(
                out,
                "{:.3},{:.3},{:.5},{:.5},{:.3},{:.4},{:.4},{:.3},{:.4},{:.5},{},{:.4},{:.4},{:.3},{:.3},{:.6},{:.4},{:.4},{:.4},{:.4},{:.4},{:.3},{:.3},{:.3}",
                r.time_s,
                r.distance_m,
                r.speed_mps,
                r.accel_mps2,
                r.elevation_m,
                r.throttle,
                r.duty,
                r.motor_speed_rad_s,
                r.motor_current_a,
                r.motor_torque_nm,
                u8::from(r.engaged),
                r.controller_efficiency,
                r.battery_current_a,
                r.battery_voltage_v,
                r.battery_power_w,
                r.soc,
                r.drive_force_n,
                r.rolling_force_n,
                r.aero_force_n,
                r.grade_force_n,
                r.cornering_force_n,
                r.energy.get(Flow::BatteryTerminal),
                r.energy.get(Flow::BatteryChemical),
                r.energy.get(Flow::GradeWork),
            );
            r.energy.write_losses_row(&mut out, 4);
        }
        out
    }
}
