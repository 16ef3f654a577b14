//! Body and road load.
//!
//! Forces at the contact patch, positive when they oppose forward motion (docs/model.md §1):
//!
//! - rolling:   F_roll  = m·g·cos θ · (C_rr + C_rr,v · v)            [N]  (speed term optional)
//! - aero:      F_aero  = ½ · ρ · C_dA · v²                          [N]
//! - grade:     F_grade = m·g·sin θ                                   [N]
//! - cornering: F_corner = F_y² / C_α,   F_y = m·v²·κ                 [N]
//!
//! The cornering term is the induced drag of the slip angle α = F_y / C_α needed to carry the
//! lateral force F_y (linear tyre, small angles: F_x = F_y·sin α ≈ F_y²/C_α; Pacejka,
//! *Tire and Vehicle Dynamics*, 3rd ed., §1.2). Inertia: m_eff = m + n_w·J_w/r² (+ the motor
//! rotors while the freewheel is engaged, added by the drivetrain).
//!
//! Sources: the standard road-load equation (e.g. Gillespie, "Fundamentals of Vehicle
//! Dynamics", SAE 1992, ch. 4); C_dA = 0.0969 m² from the published coast-down of the
//! reference car; wheel inertia from the FuelFighter SEM simulation (0.204 kg·m² per wheel;
//! GitHub FuelFighter/Car_Simulation, `initialization.m`).

use serde::{Deserialize, Serialize};

use crate::error::{check_range, Result};

/// Standard gravity [m/s²].
pub const GRAVITY_MPS2: f64 = 9.81;

/// Body parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Vehicle mass without driver (sprung + unsprung) [kg].
    pub vehicle_mass_kg: f64,
    /// Driver (and payload) mass [kg].
    pub driver_mass_kg: f64,
    /// Rolling-resistance coefficient at zero speed [-].
    pub crr: f64,
    /// Speed term of the rolling-resistance coefficient [s/m]: C_rr(v) = crr + crr_per_mps·v.
    #[serde(default)]
    pub crr_per_mps: f64,
    /// Drag area C_d·A [m²].
    pub cda_m2: f64,
    /// Air density [kg/m³].
    pub air_density_kg_m3: f64,
    /// Rolling radius of the wheels [m].
    pub wheel_radius_m: f64,
    /// Number of wheels.
    pub wheel_count: u32,
    /// Rotational inertia of one wheel [kg·m²].
    pub wheel_inertia_kg_m2: f64,
    /// Total cornering stiffness of all tyres [N/rad]; 0 disables cornering drag.
    #[serde(default)]
    pub cornering_stiffness_n_per_rad: f64,
}

/// Road-load forces at one instant [N], each positive when it opposes motion.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RoadLoad {
    pub rolling_n: f64,
    pub aero_n: f64,
    pub grade_n: f64,
    pub cornering_n: f64,
}

impl RoadLoad {
    /// Sum of all resisting forces [N].
    #[inline]
    pub fn total_n(&self) -> f64 {
        self.rolling_n + self.aero_n + self.grade_n + self.cornering_n
    }
}

impl Body {
    /// Total mass m [kg].
    #[inline]
    pub fn mass_kg(&self) -> f64 {
        self.vehicle_mass_kg + self.driver_mass_kg
    }

    /// Translational mass plus the wheels' rotational inertia, m + n_w·J_w/r² [kg].
    #[inline]
    pub fn inertial_mass_kg(&self) -> f64 {
        self.mass_kg()
            + self.wheel_count as f64 * self.wheel_inertia_kg_m2
                / (self.wheel_radius_m * self.wheel_radius_m)
    }

    /// Road load at speed `speed_mps` on a road with `sin θ`, `cos θ` and curvature κ [1/m].
    ///
    /// Rolling resistance acts only while moving (the car is held by its brakes at rest).
    #[inline]
    pub fn road_load(
        &self,
        speed_mps: f64,
        sin_grade: f64,
        cos_grade: f64,
        curvature_1pm: f64,
    ) -> RoadLoad {
        let m = self.mass_kg();
        let v = speed_mps.max(0.0);
        let rolling_n = if v > 0.0 {
            m * GRAVITY_MPS2 * cos_grade * (self.crr + self.crr_per_mps * v)
        } else {
            0.0
        };
        let aero_n = 0.5 * self.air_density_kg_m3 * self.cda_m2 * v * v;
        let grade_n = m * GRAVITY_MPS2 * sin_grade;
        let cornering_n = if self.cornering_stiffness_n_per_rad > 0.0 {
            let fy = m * v * v * curvature_1pm;
            fy * fy / self.cornering_stiffness_n_per_rad
        } else {
            0.0
        };
        RoadLoad {
            rolling_n,
            aero_n,
            grade_n,
            cornering_n,
        }
    }

    /// Checks every parameter's range; errors name the key.
    pub fn validate(&self, context: &str) -> Result<()> {
        let c = format!("{context} [body]");
        // physical ranges (docs/guide.md, "Limits"): a 10 kg prototype to a 60 t bus
        check_range(&c, "vehicle_mass_kg", self.vehicle_mass_kg, 10.0, 60_000.0)?;
        check_range(&c, "driver_mass_kg", self.driver_mass_kg, 0.0, 40_000.0)?;
        check_range(&c, "crr", self.crr, 0.0, 0.05)?;
        check_range(&c, "crr_per_mps", self.crr_per_mps, 0.0, 0.01)?;
        check_range(&c, "cda_m2", self.cda_m2, 0.0, 15.0)?;
        check_range(&c, "air_density_kg_m3", self.air_density_kg_m3, 0.5, 1.6)?;
        check_range(&c, "wheel_radius_m", self.wheel_radius_m, 0.05, 2.0)?;
        check_range(
            &c,
            "wheel_inertia_kg_m2",
            self.wheel_inertia_kg_m2,
            0.0,
            100.0,
        )?;
        check_range(
            &c,
            "cornering_stiffness_n_per_rad",
            self.cornering_stiffness_n_per_rad,
            0.0,
            1e7,
        )?;
        if !(1..=32).contains(&self.wheel_count) {
            return Err(crate::error::Error::param(
                &c,
                "wheel_count",
                self.wheel_count as f64,
                "expected 1 to 32 wheels",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn body() -> Body {
        Body {
            vehicle_mass_kg: 92.0,
            driver_mass_kg: 70.0,
            crr: 0.002,
            crr_per_mps: 0.0,
            cda_m2: 0.1,
            air_density_kg_m3: 1.2,
            wheel_radius_m: 0.28,
            wheel_count: 4,
            wheel_inertia_kg_m2: 0.1,
            cornering_stiffness_n_per_rad: 10_000.0,
        }
    }

    #[test]
    fn road_load_terms() {
        let b = body();
        let l = b.road_load(10.0, 0.01, (1.0f64 - 1e-4).sqrt(), 0.02);
        assert!((l.aero_n - 6.0).abs() < 1e-12);
        assert!((l.grade_n - 162.0 * 9.81 * 0.01).abs() < 1e-12);
        let fy: f64 = 162.0 * 100.0 * 0.02;
        assert!((l.cornering_n - fy * fy / 10_000.0).abs() < 1e-12);
        assert_eq!(b.road_load(0.0, 0.0, 1.0, 0.0).rolling_n, 0.0);
    }

    #[test]
    fn negative_mass_is_rejected_by_key() {
        let mut b = body();
        b.vehicle_mass_kg = -5.0;
        let e = b.validate("car.toml").unwrap_err().to_string();
        assert!(
            e.contains("vehicle_mass_kg") && e.contains("car.toml"),
            "{e}"
        );
    }
}
