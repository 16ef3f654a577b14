//! A throttle plan of any form projected onto the GA's pulse encoding, to seed the GA with
//! the DP's and the planner's plans (the hybrid method).
//!
//! The plan is run by the twin, and each stretch of positive throttle becomes one pulse of
//! the encoding ([`super::encoding`]): its level is the allowed level closest to the
//! stretch's mean throttle (at least 50 %), its ramp a fifth of the stretch (to the 1 s
//! resolution, at most 15 s) and its hold such that the pulse keeps the stretch's
//! throttle-time area ∫h dt (a pulse of level L, ramp r and hold b has area L·(r + b)).
//! A hold longer than 15 s is continued by merged pulses (delay 0, no ramp), and a gap
//! longer than the largest delay code by pulses of no duration, which move the clock or the
//! trigger position on and do nothing else. A time-indexed pulse starts its delay after
//! the previous pulse's end in the projected timeline; a distance-indexed one at the
//! stretch's start position. What does not fit into the genome's pulses is dropped, and
//! [`Projection::dropped`] says how many stretches were.

use crate::error::Result;
use crate::sim::forward::simulate_plan;
use crate::sim::SimOptions;
use crate::strategy::{Index, Strategy};
use crate::track::Track;
use crate::vehicle::SemCar;

use super::encoding::{
    Encoding, Genome, PulseGenes, DELAY_BITS, HOLD_BITS, LEVEL_TABLE_PERCENT, RAMP_BITS,
};

/// A plan as a genome.
#[derive(Debug, Clone, PartialEq)]
pub struct Projection {
    pub genome: Genome,
    /// Stretches of throttle in the plan.
    pub stretches: usize,
    /// Stretches left out for want of pulses.
    pub dropped: usize,
    /// The factor α the holds were lengthened by to make the projection feasible.
    pub hold_scale: f64,
}

/// One stretch of positive throttle: start and end time [s] and position [m], and its
/// throttle-time area [s].
#[derive(Debug, Clone, Copy)]
struct Stretch {
    t0: f64,
    t1: f64,
    s0: f64,
    s1: f64,
    area_s: f64,
}

/// The stretches of positive throttle of `plan` driven by the twin.
fn stretches(car: &SemCar, track: &Track, plan: &Strategy, opts: &SimOptions) -> Vec<Stretch> {
    let o = SimOptions {
        record_trace: true,
        ..opts.clone()
    };
    let (_, trace) = simulate_plan(car, track, &plan.plan(), &plan.name, &o);
    let mut out: Vec<Stretch> = Vec::new();
    let mut open: Option<Stretch> = None;
    for w in trace.rows.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        let h = 0.5 * (a.throttle + b.throttle);
        if h > 0.005 {
            let st = open.get_or_insert(Stretch {
                t0: a.time_s,
                t1: a.time_s,
                s0: a.distance_m,
                s1: a.distance_m,
                area_s: 0.0,
            });
            st.t1 = b.time_s;
            st.s1 = b.distance_m;
            st.area_s += h * (b.time_s - a.time_s);
        } else if let Some(st) = open.take() {
            out.push(st);
        }
    }
    out.extend(open);
    out
}

/// The level code nearest to `h` among the levels of at least 50 %.
fn level_code(h: f64) -> u32 {
    (1..LEVEL_TABLE_PERCENT.len() as u32 - 1)
        .min_by(|&a, &b| {
            let da = (f64::from(LEVEL_TABLE_PERCENT[a as usize]) / 100.0 - h).abs();
            let db = (f64::from(LEVEL_TABLE_PERCENT[b as usize]) / 100.0 - h).abs();
            da.total_cmp(&db)
        })
        .unwrap_or(6)
}

/// `plan`, as the twin drives it on `track`, projected onto `encoding` (module docs). The
/// projection keeps each stretch's area; coarser levels and ramps then usually leave the
/// projected plan short of the line in time, so the holds are lengthened by the least
/// factor α ∈ [1, 4] (bisected, 12 steps) that makes the projected plan feasible when the
/// twin runs it with `opts` ([`Projection::hold_scale`]).
pub fn project(
    car: &SemCar,
    track: &Track,
    plan: &Strategy,
    encoding: &Encoding,
    opts: &SimOptions,
) -> Result<Projection> {
    encoding.validate()?;
    let found = stretches(car, track, plan, opts);
    let feasible = |p: &Projection| {
        let s = encoding.strategy(&p.genome, "projection");
        simulate_plan(car, track, &s.plan(), &s.name, opts)
            .0
            .feasible
    };
    let first = project_scaled(&found, encoding, 1.0)?;
    if feasible(&first) {
        return Ok(first);
    }
    let (mut lo, mut hi) = (1.0, 4.0);
    let mut best = None;
    for _ in 0..12 {
        let mid = 0.5 * (lo + hi);
        let p = project_scaled(&found, encoding, mid)?;
        if feasible(&p) {
            hi = mid;
            best = Some(p);
        } else {
            lo = mid;
        }
    }
    Ok(best.unwrap_or(first))
}

/// The projection with every hold lengthened by `alpha`.
fn project_scaled(found: &[Stretch], encoding: &Encoding, alpha: f64) -> Result<Projection> {
    let max_delay = (1u32 << DELAY_BITS) - 1;
    let max_ramp = (1u32 << RAMP_BITS) - 1;
    let max_hold = (1u32 << HOLD_BITS) - 1;
    let step = match encoding.index {
        Index::Time => 1.0,
        Index::Distance => encoding.distance_step_m,
    };
    let mut genes: Vec<PulseGenes> = Vec::new();
    let n_found = found.len();
    let found = found.iter();
    // the end of the last projected pulse, in seconds (time) or its trigger in metres
    let mut clock = 0.0;
    let mut used = 0;
    for (i, st) in found.enumerate() {
        let mut pulse = Vec::new();
        let duration = st.t1 - st.t0;
        let level = level_code((st.area_s / duration.max(1e-9)).max(0.5));
        let l = f64::from(LEVEL_TABLE_PERCENT[level as usize]) / 100.0;
        let ramp = ((0.2 * duration).round() as u32).min(max_ramp);
        let mut hold = ((alpha * st.area_s / l - f64::from(ramp)).round().max(0.0)) as u32;
        // the gap before the pulse, in codes
        let start = match encoding.index {
            Index::Time => st.t0,
            Index::Distance => st.s0,
        };
        let mut gap = ((start - clock) / step).round().max(0.0) as u32;
        if i > 0 {
            gap = gap.max(1); // a zero delay would merge it with the previous pulse
        }
        while gap > max_delay {
            pulse.push(PulseGenes {
                delay: max_delay,
                ramp_s: 0,
                hold_s: 0,
                level: 1,
            });
            gap -= max_delay;
        }
        let first = hold.min(max_hold);
        // after spacers, a zero delay would merge the pulse into the last spacer
        let after_spacers = u32::from(!pulse.is_empty());
        pulse.push(PulseGenes {
            delay: gap.max(after_spacers),
            ramp_s: ramp,
            hold_s: first,
            level,
        });
        hold -= first;
        while hold > 0 {
            let h = hold.min(max_hold);
            pulse.push(PulseGenes {
                delay: 0,
                ramp_s: 0,
                hold_s: h,
                level,
            });
            hold -= h;
        }
        if genes.len() + pulse.len() > encoding.max_pulses {
            break;
        }
        clock = match encoding.index {
            // the projected pulse's own end in the projected timeline
            Index::Time => {
                let length: u32 = pulse.iter().map(|p| p.delay + p.ramp_s + p.hold_s).sum();
                clock + f64::from(length + ramp)
            }
            // a distance trigger counts from where the previous pulse ended: the
            // stretch's end in the plan
            Index::Distance => st.s1,
        };
        genes.extend(pulse);
        used += 1;
    }
    Ok(Projection {
        genome: encoding.encode(&genes)?,
        stretches: n_found,
        dropped: n_found - used,
        hold_scale: alpha,
    })
}
