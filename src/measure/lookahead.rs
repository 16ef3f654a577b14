//! One step of look-ahead for the diagnosis' pick: pairs of energy effects fitted together.
//!
//! The diagnosis ranks effects one at a time, and the loop then adds one effect per step
//! (forward stepwise selection). A general effect can win the first step by absorbing two
//! others: on a generated case with a hidden constant load and a speed-dependent rolling
//! resistance, the three-parameter road load f0 + f1·v + f2·v² fits the windows better
//! (ΔBIC 425) than the rolling term alone (343) — its f0 is a constant force, which at
//! urban speeds looks like a constant load — and once it is in, the load no longer earns
//! its place. Fitting pairs jointly sees this one step ahead: the pair that is the truth
//! (rolling term and load, two parameters) beats every pair that holds the road load.
//!
//! The rule. Among the `K` = [`PAIR_CANDIDATES`] best significant energy candidates (the
//! pick T among them), every pair is fitted jointly, with the effects the model carries
//! refitted, and scored by ΔBIC as a single candidate is (the gain of the profile −2
//! log-likelihood less k·ln n, k the pair's parameters). Let P be the best pair without T.
//! T stands unless P beats T alone by the significance margin (two effects must earn their
//! place against one) and P beats every pair with T:
//!
//! - a pair with T that **generalizes** P (P with one of its effects replaced by T, which
//!   contains it: [`crate::effects::Effect::contains`]) must be better than P by the
//!   significance margin, as the diagnosis asks of a general effect against its nested one
//!   (T's extra parameters earn their place or P's simpler form wins);
//! - any other pair with T must be worse than P by the margin (the greedy pick is not
//!   overturned on a difference the criterion cannot resolve: Kass & Raftery 1995).
//!
//! When P wins, the diagnosis names first the member of P that ranks higher alone; the next
//! step of the loop then finds the other. This is a one-step look-ahead in the sense of
//! stepwise selection with a swap (Miller, *Subset Selection in Regression*, 2nd ed., 2002,
//! §3.5): it costs `K·(K−1)/2` joint fits per diagnosis, and it never acts when T is in the
//! best pair, unless that pair only generalizes a pair without T and is not better by the
//! margin.

use rayon::prelude::*;
use serde::Serialize;

/// How many of the best significant energy candidates are paired.
pub const PAIR_CANDIDATES: usize = 4;

/// Why the look-ahead named another effect than the single-effect ranking.
#[derive(Debug, Clone, Serialize)]
pub struct PairChoice {
    /// The effect named first instead of the ranking's pick.
    pub named: String,
    /// The ranking's pick, which it replaces.
    pub replaced: String,
    /// The best pair without the ranking's pick, and its joint ΔBIC.
    pub pair: [String; 2],
    pub pair_delta_bic: f64,
    /// The best pair with the ranking's pick, and its joint ΔBIC.
    pub best_with_replaced: [String; 2],
    pub best_with_replaced_delta_bic: f64,
}

/// Whether `general` is `nested` with one effect replaced by one that contains it
/// (`contains(a, b)`: effect `a` holds `b` as a special case).
fn generalizes(
    general: &[&str; 2],
    nested: &[&str; 2],
    contains: &impl Fn(&str, &str) -> bool,
) -> bool {
    [*general, [general[1], general[0]]].iter().any(|g| {
        (g[1] == nested[1] && contains(g[0], nested[0]))
            || (g[1] == nested[0] && contains(g[0], nested[1]))
    })
}

/// The look-ahead over `ranked` (candidate names best first, with their single ΔBIC; the
/// first is the pick T, all significant and of the energy channel). `joint(a, b)` is the
/// joint ΔBIC of a pair (`None`: not fittable, or a member physically implausible), and
/// `contains(a, b)` whether effect `a` holds `b` as a special case. `None`: T stands.
pub fn look_ahead(
    ranked: &[(&str, f64)],
    margin: f64,
    joint: impl Fn(&str, &str) -> Option<f64> + Sync,
    contains: impl Fn(&str, &str) -> bool,
) -> Option<PairChoice> {
    let names: Vec<&str> = ranked.iter().take(PAIR_CANDIDATES).map(|c| c.0).collect();
    if names.len() < 3 {
        return None;
    }
    let top = names[0];
    let pairs: Vec<[&str; 2]> = (0..names.len())
        .flat_map(|i| (i + 1..names.len()).map(move |j| (i, j)))
        .map(|(i, j)| [names[i], names[j]])
        .collect();
    let scored: Vec<([&str; 2], f64)> = pairs
        .par_iter()
        .filter_map(|p| joint(p[0], p[1]).filter(|b| b.is_finite()).map(|b| (*p, b)))
        .collect();
    let best = |with_top: bool| {
        scored
            .iter()
            .filter(|(p, _)| p.contains(&top) == with_top)
            .max_by(|a, b| a.1.total_cmp(&b.1))
    };
    let (other, other_bic) = *best(false)?;
    let (with, with_bic) = *best(true)?;
    // two effects must explain the data better than the pick alone, by the margin
    let beaten = other_bic - ranked[0].1 > margin
        && scored
            .iter()
            .filter(|(p, _)| p.contains(&top))
            .all(|(p, b)| {
                if generalizes(p, &other, &contains) {
                    b - other_bic <= margin
                } else {
                    other_bic - b > margin
                }
            });
    if !beaten {
        return None;
    }
    // the member of the pair that ranks higher alone is named first
    let rank = |n: &str| names.iter().position(|x| *x == n).unwrap_or(usize::MAX);
    let named = if rank(other[0]) <= rank(other[1]) {
        other[0]
    } else {
        other[1]
    };
    Some(PairChoice {
        named: named.to_string(),
        replaced: top.to_string(),
        pair: other.map(str::to_string),
        pair_delta_bic: other_bic,
        best_with_replaced: with.map(str::to_string),
        best_with_replaced_delta_bic: with_bic,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn contains(a: &str, b: &str) -> bool {
        a == "road_load" && matches!(b, "crr_speed" | "rolling" | "aero")
    }

    fn table<'a>(
        pairs: &'a [(&'a str, &'a str, f64)],
    ) -> impl Fn(&str, &str) -> Option<f64> + Sync + 'a {
        move |a, b| {
            pairs
                .iter()
                .find(|(x, y, _)| (*x == a && *y == b) || (*x == b && *y == a))
                .map(|p| p.2)
        }
    }

    const RANKED: [(&str, f64); 4] = [
        ("road_load", 425.0),
        ("crr_speed", 343.0),
        ("aux", 234.0),
        ("drive_efficiency", 199.0),
    ];

    /// The case of the module documentation: the pair of the nested rolling term and the
    /// load beats the road load with the load (which only generalizes it) and every other
    /// pair with the road load by more than the margin, so the rolling term is named first.
    #[test]
    fn a_pair_of_two_others_that_the_pick_only_generalizes_replaces_it() {
        let joint = table(&[
            ("road_load", "crr_speed", 426.0),
            ("road_load", "aux", 462.0),
            ("road_load", "drive_efficiency", 430.0),
            ("crr_speed", "aux", 468.0),
            ("crr_speed", "drive_efficiency", 350.0),
            ("aux", "drive_efficiency", 300.0),
        ]);
        let c = look_ahead(&RANKED, 10.0, joint, contains).expect("the pair wins");
        assert_eq!(c.named, "crr_speed");
        assert_eq!(c.replaced, "road_load");
        assert_eq!(c.pair, ["crr_speed".to_string(), "aux".to_string()]);
        assert_eq!(
            c.best_with_replaced,
            ["road_load".to_string(), "aux".to_string()]
        );
    }

    /// The general pair earns its extra parameters when it is better by more than the
    /// margin; an unrelated pair with the pick must be worse by the margin; the other pair
    /// must beat the pick alone by the margin; and the pick in the best pair, or fewer than
    /// three candidates, leaves the ranking alone.
    #[test]
    fn the_pick_stands_unless_the_other_pair_is_better_by_the_rule() {
        let general_earns = table(&[
            ("road_load", "aux", 480.0),
            ("crr_speed", "aux", 468.0),
            ("road_load", "crr_speed", 400.0),
        ]);
        assert!(look_ahead(&RANKED[..3], 10.0, general_earns, contains).is_none());
        let unrelated_close = table(&[
            ("road_load", "aux", 462.0),
            ("road_load", "drive_efficiency", 465.0),
            ("crr_speed", "aux", 468.0),
        ]);
        assert!(look_ahead(&RANKED, 10.0, unrelated_close, contains).is_none());
        let unrelated_far = table(&[
            ("road_load", "aux", 462.0),
            ("road_load", "drive_efficiency", 455.0),
            ("crr_speed", "aux", 468.0),
        ]);
        assert!(look_ahead(&RANKED, 10.0, unrelated_far, contains).is_some());
        let top_in_best = table(&[
            ("road_load", "drive_efficiency", 470.0),
            ("crr_speed", "aux", 468.0),
        ]);
        assert!(look_ahead(&RANKED, 10.0, top_in_best, contains).is_none());
        assert!(look_ahead(&RANKED[..2], 10.0, table(&[]), contains).is_none());
        // generator seed 6, case 31 (a payload alone): a drive efficiency with the road load
        // beats every pair with the payload by 10.1, but the payload alone only by 8.3
        let ranked = [
            ("payload", 91.4),
            ("drive_efficiency", 81.7),
            ("road_load", 48.7),
        ];
        let not_better_than_alone = table(&[
            ("payload", "drive_efficiency", 89.6),
            ("payload", "road_load", 88.0),
            ("drive_efficiency", "road_load", 99.7),
        ]);
        assert!(look_ahead(&ranked, 10.0, not_better_than_alone, contains).is_none());
    }
}
