//! `ecotwin presets`, `ecotwin vehicle show`, `ecotwin track show`, `ecotwin strategy show`.

use std::io::Write;

use anyhow::Result;
use ecotwin::vehicle::presets;

pub fn list(out: &mut dyn Write) -> Result<()> {
    writeln!(out, "vehicles:")?;
    for (name, _) in presets::VEHICLES {
        let v = presets::vehicle(name)?;
        let default = if *name == presets::DEFAULT_VEHICLE {
            " (default)"
        } else {
            ""
        };
        writeln!(out, "  {name:<22} {:>7.0} kg{default}", v.mass_kg())?;
    }
    writeln!(out, "tracks:")?;
    for (name, _, _) in presets::TRACKS {
        let t = presets::track(name)?;
        let default = if *name == presets::DEFAULT_TRACK {
            " (default)"
        } else {
            ""
        };
        let limit = t
            .time_limit_s()
            .map(|s| format!("{s:.1} s limit"))
            .unwrap_or_default();
        writeln!(
            out,
            "  {name:<22} {:>7.1} m x {} lap, {:.1} m climb, {limit}{default}",
            t.meta.lap_length_m,
            t.meta.laps,
            t.climb_per_lap_m()
        )?;
    }
    writeln!(out, "strategies:")?;
    for (name, _) in presets::STRATEGIES {
        let s = presets::strategy(name)?;
        let default = if *name == presets::DEFAULT_STRATEGY {
            " (default)"
        } else {
            ""
        };
        writeln!(out, "  {name:<22} {}{default}", s.description)?;
    }
    Ok(())
}

pub fn show_vehicle(name: &str, out: &mut dyn Write) -> Result<()> {
    out.write_all(presets::vehicle_toml(name)?.as_bytes())?;
    Ok(())
}

pub fn show_track(name: &str, out: &mut dyn Write) -> Result<()> {
    let (_, toml, _) = presets::TRACKS
        .iter()
        .find(|t| t.0 == name)
        .ok_or_else(|| anyhow::anyhow!("unknown track preset `{name}`"))?;
    out.write_all(toml.as_bytes())?;
    Ok(())
}

pub fn show_strategy(name: &str, out: &mut dyn Write) -> Result<()> {
    let (_, toml) = presets::STRATEGIES
        .iter()
        .find(|t| t.0 == name)
        .ok_or_else(|| anyhow::anyhow!("unknown strategy preset `{name}`"))?;
    out.write_all(toml.as_bytes())?;
    Ok(())
}
