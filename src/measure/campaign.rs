//! The campaign chain: logged files → measured pieces → corrections → trips.
//!
//! One place turns a set of telemetry files into the [`Trip`]s that `compare`, `diagnose`,
//! `calibrate` and `explain` judge (docs/measurement.md §1–§2), in this order for each file:
//!
//! 1. import ([`Telemetry::from_csv`], with a column mapping for foreign logs); every data
//!    issue of the import is kept as `path:line: message`;
//! 2. rows whose speed is not a measurement (a placeholder) are cut out, and a time gap the
//!    import reported ends a piece ([`Telemetry::measured_pieces`]): the model never drives
//!    across a gap and an unmeasured row is never scored;
//! 3. the enabled corrections ([`corrections::apply`]);
//! 4. the logged auxiliary loads (`*_power_w`) that can be used ([`usable_known_loads`]);
//! 5. the trip ([`Trip::from_telemetry`]) and, last, the trip table's masses
//!    ([`apply_trip_table`]).
//!
//! The lap split (when asked for) is made from each imported file before it is cut.

use std::collections::BTreeMap;
use std::path::PathBuf;

use crate::error::{Error, Result};
use crate::measure::corrections::{self, Corrections};
use crate::measure::laps::{split_laps, LapSettings, LapSplit};
use crate::measure::model::Model;
use crate::measure::telemetry::{IssueKind, Mapping, Telemetry};
use crate::measure::trip::{apply_trip_table, is_known_load, usable_known_loads, TableMass, Trip};

/// How a campaign is read.
#[derive(Debug, Clone, Default)]
pub struct CampaignSettings {
    /// Column mapping for foreign logs (`None`: the ecotwin schema).
    pub mapping: Option<Mapping>,
    /// The data corrections.
    pub corrections: Corrections,
    /// Whether logged `*_power_w` channels are used as known loads.
    pub use_logged_loads: bool,
    /// The trip table: the mass of listed trips, by file stem.
    pub trip_table: BTreeMap<String, TableMass>,
    /// The file the trip table was read from (named in its errors).
    pub trip_table_file: Option<PathBuf>,
    /// Split each file into laps with these settings (`None`: no lap split).
    pub laps: Option<LapSettings>,
}

/// The trips of a set of logs, with what happened to the data on the way.
#[derive(Debug, Clone)]
pub struct Campaign {
    /// Every measured piece of every file, in file order.
    pub trips: Vec<Trip>,
    /// The index (into the files) of the file each trip came from.
    pub trip_file: Vec<usize>,
    /// The data issues: the import's (`path:line: message`) and the load checks'.
    pub data_issues: Vec<String>,
    /// The corrections that changed rows (`piece: message`).
    pub corrections: Vec<String>,
    /// The lap split of each file (empty when no split was asked for).
    pub laps: Vec<(String, LapSplit)>,
    /// The files with no measured energy (their trips are never scored).
    pub unmeasured: Vec<PathBuf>,
}

/// Reads `paths` as one campaign for `model` (module docs). Errors name the file; a trip
/// table naming a trip that is not one of the files is an error, as is a campaign in which
/// no file has a measured energy.
pub fn read_campaign(paths: &[PathBuf], model: &Model, s: &CampaignSettings) -> Result<Campaign> {
    let mut c = Campaign {
        trips: Vec::new(),
        trip_file: Vec::new(),
        data_issues: Vec::new(),
        corrections: Vec::new(),
        laps: Vec::new(),
        unmeasured: Vec::new(),
    };
    let mut stems = Vec::new();
    for (f, path) in paths.iter().enumerate() {
        let (tel, report) = Telemetry::from_csv(path, s.mapping.as_ref())?;
        if let Some(set) = &s.laps {
            c.laps.push((tel.name.clone(), split_laps(&tel, set)?));
        }
        for i in &report.issues {
            c.data_issues
                .push(format!("{}:{}: {}", path.display(), i.line, i.message));
        }
        let gaps: Vec<usize> = report.issues_of(IssueKind::Gap).map(|i| i.row).collect();
        for piece in tel.measured_pieces(&gaps) {
            let trip = piece_trip(&piece, model, s, &mut c)?;
            if trip.measured_j.is_none() {
                c.data_issues.push(format!(
                    "{}: no measured energy (no battery_power_w, nor battery_voltage_v with battery_current_a): this trip is not scored",
                    path.display()
                ));
                c.unmeasured.push(path.clone());
            }
            c.trips.push(trip);
            c.trip_file.push(f);
            stems.push(tel.name.clone());
        }
    }
    check_trip_table(paths, s)?;
    if c.unmeasured.len() == c.trips.len() {
        let files: Vec<String> = c
            .unmeasured
            .iter()
            .map(|p| p.display().to_string())
            .collect();
        return Err(Error::NothingMeasured {
            files: files.join(", "),
        });
    }
    c.trips = apply_trip_table(c.trips, &stems, &s.trip_table, model.mass_kg());
    Ok(c)
}

/// Steps 3–5 of the chain for one measured piece.
fn piece_trip(
    piece: &Telemetry,
    model: &Model,
    s: &CampaignSettings,
    c: &mut Campaign,
) -> Result<Trip> {
    let (fixed, log) = corrections::apply(piece, &s.corrections)?;
    for l in log.iter().filter(|l| l.applied && l.rows_changed > 0) {
        c.corrections.push(format!("{}: {}", piece.name, l.message));
    }
    let logged: Vec<String> = if s.use_logged_loads {
        fixed
            .extra
            .keys()
            .filter(|k| is_known_load(k))
            .cloned()
            .collect()
    } else {
        Vec::new()
    };
    let (known, issues) = usable_known_loads(&fixed, &logged);
    c.data_issues
        .extend(issues.iter().map(|m| format!("{}: {m}", piece.name)));
    Trip::from_telemetry(&fixed, model, &known)
}

/// Every trip the table lists must be one of the files (by file stem).
fn check_trip_table(paths: &[PathBuf], s: &CampaignSettings) -> Result<()> {
    let names: Vec<String> = paths
        .iter()
        .filter_map(|p| p.file_stem().map(|s| s.to_string_lossy().into_owned()))
        .collect();
    match s.trip_table.keys().find(|t| !names.contains(t)) {
        Some(t) => Err(Error::Parse {
            path: s.trip_table_file.clone().unwrap_or_default(),
            message: format!(
                "trip `{t}` is not one of the --telemetry files (their names: {})",
                names.join(", ")
            ),
        }),
        None => Ok(()),
    }
}
