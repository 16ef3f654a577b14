//! Binary encoding of pulse-and-glide throttle plans for the genetic algorithm.
//!
//! # Design variables
//!
//! A plan has a fixed maximum number of pulses `n` ([`Encoding::max_pulses`], default 12).
//! Pulse `i` is described by four integer genes at a resolution of 1 s (docs/model.md §9,
//! [`crate::strategy`]):
//!
//! | gene | symbol | bits | code range | decoded value |
//! |------|--------|------|------------|---------------|
//! | start delay | δ_i | 5 | 0–31 | time index: `code` s (0–31 s); distance index: `code × distance_step_m` m (default 0–310 m) |
//! | ramp        | r_i | 4 | 0–15 | `code` s |
//! | hold        | b_i | 4 | 0–15 | `code` s |
//! | level       | h_i | 3 | 0–7  | [`LEVEL_TABLE_PERCENT`]`[code]` % |
//!
//! so a pulse takes 16 bits and the default genome 16 × 12 = 192 bits.
//!
//! **Level code 7.** Seven levels {0, 50, 60, 70, 80, 90, 100} % fill only 7 of the 8 codes
//! of 3 bits. Code 7 also means 100 %: the table is `[0, 50, 60, 70, 80, 90, 100, 100]`.
//! This keeps the decoded level a non-decreasing function of the code, so the binary order
//! still means something (a larger code never throttles less; flipping the last bit of
//! code 6 changes nothing instead of switching a full-throttle pulse off), and every bit
//! string is a valid plan. The price is that 100 % is drawn twice as often as the other
//! levels by a uniform sample; "off" (code 0) keeps its 1-in-8 share.
//!
//! A pulse with level 0 is removed, and a pulse with δ_i = 0 (i ≥ 2) is merged with the one
//! before it; both rules live in [`crate::strategy`], so [`Encoding::decode`] returns every
//! pulse as decoded, off or not.
//!
//! # Bit layout
//!
//! Pulse-major, genes in the order δ, r, b, h inside a pulse, each gene plain binary with the
//! most significant bit first. Pulse `i` (from 0) occupies bits `16 i .. 16 i + 16`:
//!
//! ```text
//! bit   16i+0 … 16i+4 | 16i+5 … 16i+8 | 16i+9 … 16i+12 | 16i+13 … 16i+15
//! gene  δ_i (5, MSB…) | r_i (4)       | b_i (4)        | h_i (3)
//! ```
//!
//! The same order numbers the genes `0 .. 4n` ([`Encoding::gene_widths`]), which is also the
//! order of the Sobol dimensions of the initial population ([`genome_from_unit_point`]).

use std::fmt;
use std::str::FromStr;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::error::{Error, Result};
use crate::strategy::{Index, Pulse, Strategy};

/// Bits of the start delay δ_i.
pub const DELAY_BITS: u32 = 5;
/// Bits of the ramp r_i.
pub const RAMP_BITS: u32 = 4;
/// Bits of the hold b_i.
pub const HOLD_BITS: u32 = 4;
/// Bits of the level h_i.
pub const LEVEL_BITS: u32 = 3;
/// Bits of one pulse (16).
pub const PULSE_BITS: usize = (DELAY_BITS + RAMP_BITS + HOLD_BITS + LEVEL_BITS) as usize;
/// Genes of one pulse (δ, r, b, h).
pub const GENES_PER_PULSE: usize = 4;
/// Widths of the genes of one pulse, in layout order.
pub const PULSE_GENE_WIDTHS: [u32; GENES_PER_PULSE] =
    [DELAY_BITS, RAMP_BITS, HOLD_BITS, LEVEL_BITS];
/// Throttle level [%] of each 3-bit level code. Code 7 repeats 100 % (see the module docs).
pub const LEVEL_TABLE_PERCENT: [u8; 8] = [0, 50, 60, 70, 80, 90, 100, 100];

/// A binary individual: one `bool` per bit, in the layout of the module docs.
///
/// Serialised (checkpoints) as a string of `0` and `1`, first bit first.
#[derive(Debug, Clone, PartialEq, Eq, Hash, Default)]
pub struct Genome(Vec<bool>);

impl Genome {
    /// A genome of `len` zero bits.
    pub fn zeros(len: usize) -> Self {
        Genome(vec![false; len])
    }

    /// Wraps a bit vector.
    pub fn from_bits(bits: Vec<bool>) -> Self {
        Genome(bits)
    }

    /// The bits, first bit first.
    pub fn bits(&self) -> &[bool] {
        &self.0
    }

    /// Mutable access to the bits (the genetic operators).
    pub fn bits_mut(&mut self) -> &mut [bool] {
        &mut self.0
    }

    /// Number of bits.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether the genome has no bits.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }

    /// Number of bits set.
    pub fn count_ones(&self) -> usize {
        self.0.iter().filter(|&&b| b).count()
    }

    /// The unsigned integer held by bits `start .. start + width`, most significant bit
    /// first. Bits past the end read as 0.
    pub fn code(&self, start: usize, width: u32) -> u32 {
        (0..width as usize).fold(0u32, |acc, k| {
            (acc << 1) | u32::from(self.0.get(start + k).copied().unwrap_or(false))
        })
    }

    /// Writes the low `width` bits of `code` to bits `start .. start + width`, most
    /// significant bit first. Bits past the end are not written.
    pub fn set_code(&mut self, start: usize, width: u32, code: u32) {
        for k in 0..width as usize {
            if let Some(b) = self.0.get_mut(start + k) {
                *b = (code >> (width as usize - 1 - k)) & 1 == 1;
            }
        }
    }
}

impl fmt::Display for Genome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for &b in &self.0 {
            f.write_str(if b { "1" } else { "0" })?;
        }
        Ok(())
    }
}

impl FromStr for Genome {
    type Err = Error;

    /// Parses a string of `0` and `1`.
    fn from_str(s: &str) -> Result<Self> {
        s.chars()
            .enumerate()
            .map(|(i, c)| match c {
                '0' => Ok(false),
                '1' => Ok(true),
                other => Err(Error::Optimizer(format!(
                    "genome: character {i} is `{other}`, expected `0` or `1`"
                ))),
            })
            .collect::<Result<Vec<bool>>>()
            .map(Genome)
    }
}

impl Serialize for Genome {
    fn serialize<S: Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_str(&self.to_string())
    }
}

impl<'de> Deserialize<'de> for Genome {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let s = String::deserialize(d)?;
        s.parse().map_err(serde::de::Error::custom)
    }
}

/// Integer codes of one pulse's genes (not yet scaled to seconds, metres or throttle).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct PulseGenes {
    /// Start delay code, 0–31: seconds, or steps of `distance_step_m`.
    pub delay: u32,
    /// Ramp code, 0–15 [s].
    pub ramp_s: u32,
    /// Hold code, 0–15 [s].
    pub hold_s: u32,
    /// Level code, 0–7 (index of [`LEVEL_TABLE_PERCENT`]).
    pub level: u32,
}

impl PulseGenes {
    fn codes(self) -> [u32; GENES_PER_PULSE] {
        [self.delay, self.ramp_s, self.hold_s, self.level]
    }
}

/// How a plan is written as bits.
///
/// Settings in the rapier style: plain `pub` fields, defaults stated per field.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Encoding {
    /// Maximum number of pulses n (default 12). The genome has 16 n bits.
    pub max_pulses: usize,
    /// What the start delay δ_i measures: seconds after the previous pulse
    /// ([`Index::Time`], default) or metres of track ([`Index::Distance`]).
    pub index: Index,
    /// Distance of one delay code [m] in the distance-indexed variant (default 10 m, so
    /// δ_i ∈ [0, 310] m). Unused when `index` is time.
    pub distance_step_m: f64,
}

impl Default for Encoding {
    fn default() -> Self {
        Encoding {
            max_pulses: 12,
            index: Index::Time,
            distance_step_m: 10.0,
        }
    }
}

impl Encoding {
    /// Largest `max_pulses`: one Sobol dimension per gene, and the Sobol generator has
    /// [`crate::optimize::sobol::Sobol::MAX_DIMENSIONS`] of them.
    pub const MAX_PULSES: usize = crate::optimize::sobol::Sobol::MAX_DIMENSIONS / GENES_PER_PULSE;

    /// Time-indexed encoding with `max_pulses` pulses.
    pub fn time(max_pulses: usize) -> Self {
        Encoding {
            max_pulses,
            ..Encoding::default()
        }
    }

    /// Distance-indexed encoding with `max_pulses` pulses and delays in steps of
    /// `distance_step_m` metres.
    pub fn distance(max_pulses: usize, distance_step_m: f64) -> Self {
        Encoding {
            max_pulses,
            index: Index::Distance,
            distance_step_m,
        }
    }

    /// Checks the settings.
    pub fn validate(&self) -> Result<()> {
        if self.max_pulses == 0 || self.max_pulses > Self::MAX_PULSES {
            return Err(Error::Optimizer(format!(
                "encoding: `max_pulses` = {}: expected 1 to {}",
                self.max_pulses,
                Self::MAX_PULSES
            )));
        }
        if self.index == Index::Distance
            && !(self.distance_step_m.is_finite() && self.distance_step_m > 0.0)
        {
            return Err(Error::Optimizer(format!(
                "encoding: `distance_step_m` = {}: expected a finite value > 0",
                self.distance_step_m
            )));
        }
        Ok(())
    }

    /// Number of bits of a genome (16 × `max_pulses`).
    pub fn genome_bits(&self) -> usize {
        PULSE_BITS * self.max_pulses
    }

    /// Bit widths of the 4 × `max_pulses` genes, in layout order (5, 4, 4, 3, 5, 4, …).
    pub fn gene_widths(&self) -> Vec<u32> {
        PULSE_GENE_WIDTHS
            .iter()
            .copied()
            .cycle()
            .take(GENES_PER_PULSE * self.max_pulses)
            .collect()
    }

    /// Checks that `genome` has [`genome_bits`](Encoding::genome_bits) bits.
    pub fn check(&self, genome: &Genome) -> Result<()> {
        if genome.len() != self.genome_bits() {
            return Err(Error::Optimizer(format!(
                "genome has {} bits, expected {} (16 bits × {} pulses)",
                genome.len(),
                self.genome_bits(),
                self.max_pulses
            )));
        }
        Ok(())
    }

    /// The gene codes of every pulse. A genome of the wrong length reads missing bits as 0
    /// and ignores extra ones; [`check`](Encoding::check) rejects it.
    pub fn genes(&self, genome: &Genome) -> Vec<PulseGenes> {
        (0..self.max_pulses)
            .map(|i| {
                let mut at = PULSE_BITS * i;
                let mut next = |w: u32| {
                    let c = genome.code(at, w);
                    at += w as usize;
                    c
                };
                PulseGenes {
                    delay: next(DELAY_BITS),
                    ramp_s: next(RAMP_BITS),
                    hold_s: next(HOLD_BITS),
                    level: next(LEVEL_BITS),
                }
            })
            .collect()
    }

    /// Writes gene codes as a genome. Fewer than `max_pulses` pulses are padded with
    /// all-zero (switched-off) pulses; more, or a code beyond its width, is an error.
    pub fn encode(&self, genes: &[PulseGenes]) -> Result<Genome> {
        if genes.len() > self.max_pulses {
            return Err(Error::Optimizer(format!(
                "encoding: {} pulses given, at most {} fit",
                genes.len(),
                self.max_pulses
            )));
        }
        let mut g = Genome::zeros(self.genome_bits());
        let names = ["delay", "ramp_s", "hold_s", "level"];
        for (i, p) in genes.iter().enumerate() {
            let mut at = PULSE_BITS * i;
            for ((code, w), name) in p.codes().into_iter().zip(PULSE_GENE_WIDTHS).zip(names) {
                if code >= 1 << w {
                    return Err(Error::Optimizer(format!(
                        "encoding: pulse[{i}].{name} code {code} does not fit in {w} bits (0 to {})",
                        (1u32 << w) - 1
                    )));
                }
                g.set_code(at, w, code);
                at += w as usize;
            }
        }
        Ok(g)
    }

    /// The pulse that gene codes stand for: delay in seconds (time) or metres (distance).
    pub fn pulse(&self, genes: PulseGenes) -> Pulse {
        let delay = match self.index {
            Index::Time => f64::from(genes.delay),
            Index::Distance => f64::from(genes.delay) * self.distance_step_m,
        };
        let level_pct = LEVEL_TABLE_PERCENT
            .get(genes.level as usize)
            .copied()
            .unwrap_or(100);
        Pulse {
            delay,
            ramp_s: f64::from(genes.ramp_s),
            hold_s: f64::from(genes.hold_s),
            level: f64::from(level_pct) / 100.0,
        }
    }

    /// Every pulse of a genome, switched-off ones (level 0) included.
    pub fn decode(&self, genome: &Genome) -> Vec<Pulse> {
        self.genes(genome)
            .into_iter()
            .map(|g| self.pulse(g))
            .collect()
    }

    /// The genome as a pulse strategy named `name`.
    pub fn strategy(&self, genome: &Genome, name: &str) -> Strategy {
        Strategy::pulses(name, self.index, self.decode(genome))
    }
}

/// The integer code `floor(u · 2^width)` of a unit coordinate `u ∈ [0, 1)`; values outside
/// are clamped to the code range.
pub fn code_from_unit(u: f64, width: u32) -> u32 {
    let top = (1u64 << width) as f64;
    let c = (u * top).floor();
    if c.is_nan() || c <= 0.0 {
        0
    } else {
        (c as u64).min((1u64 << width) - 1) as u32
    }
}

/// A genome from a point `u` of the unit cube, one coordinate per gene: gene `j` (width
/// `widths[j]`) gets the code [`code_from_unit`]`(u[j], widths[j])`. Missing coordinates
/// read as 0.
pub fn genome_from_unit_point(widths: &[u32], u: &[f64]) -> Genome {
    let len: usize = widths.iter().map(|&w| w as usize).sum();
    let mut g = Genome::zeros(len);
    let mut at = 0;
    for (j, &w) in widths.iter().enumerate() {
        g.set_code(at, w, code_from_unit(u.get(j).copied().unwrap_or(0.0), w));
        at += w as usize;
    }
    g
}

/// The gene codes of a genome under a list of widths (the inverse of
/// [`genome_from_unit_point`]'s packing).
pub fn codes(widths: &[u32], genome: &Genome) -> Vec<u32> {
    let mut at = 0;
    widths
        .iter()
        .map(|&w| {
            let c = genome.code(at, w);
            at += w as usize;
            c
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::{any, prop_assert, prop_assert_eq, proptest, Strategy as _};

    fn genes_strategy() -> impl proptest::strategy::Strategy<Value = PulseGenes> {
        (0u32..32, 0u32..16, 0u32..16, 0u32..8).prop_map(|(delay, ramp_s, hold_s, level)| {
            PulseGenes {
                delay,
                ramp_s,
                hold_s,
                level,
            }
        })
    }

    proptest! {
        #[test]
        fn time_genes_round_trip(genes in proptest::collection::vec(genes_strategy(), 12)) {
            let enc = Encoding::default();
            let g = enc.encode(&genes).unwrap();
            prop_assert_eq!(g.len(), 192);
            prop_assert_eq!(enc.genes(&g), genes.clone());
            // and the decoded pulses carry the physical values
            for (p, q) in enc.decode(&g).iter().zip(&genes) {
                prop_assert_eq!(p.delay, f64::from(q.delay));
                prop_assert_eq!(p.ramp_s, f64::from(q.ramp_s));
                prop_assert_eq!(p.hold_s, f64::from(q.hold_s));
                let pct = f64::from(LEVEL_TABLE_PERCENT[q.level as usize]);
                prop_assert_eq!(p.level, pct / 100.0);
            }
            // string form round-trips too
            let back: Genome = g.to_string().parse().unwrap();
            prop_assert_eq!(back, g);
        }

        #[test]
        fn distance_genes_round_trip(
            genes in proptest::collection::vec(genes_strategy(), 1..=7),
            step in 1.0f64..50.0,
        ) {
            let enc = Encoding::distance(7, step);
            let g = enc.encode(&genes).unwrap();
            prop_assert_eq!(g.len(), 7 * 16);
            let back = enc.genes(&g);
            prop_assert_eq!(&back[..genes.len()], &genes[..]);
            // padding pulses are all zero (off)
            prop_assert!(back[genes.len()..].iter().all(|p| *p == PulseGenes::default()));
            let s = enc.strategy(&g, "x");
            prop_assert_eq!(s.index, Index::Distance);
            for (p, q) in enc.decode(&g).iter().zip(&genes) {
                prop_assert_eq!(p.delay, f64::from(q.delay) * step);
                prop_assert_eq!(p.ramp_s, f64::from(q.ramp_s));
            }
        }

        #[test]
        fn bits_round_trip_through_genes(bits in proptest::collection::vec(any::<bool>(), 48)) {
            let enc = Encoding::time(3);
            let g = Genome::from_bits(bits);
            prop_assert_eq!(enc.encode(&enc.genes(&g)).unwrap(), g);
        }
    }

    #[test]
    fn layout_is_msb_first_pulse_major() {
        let enc = Encoding::time(2);
        let g = enc
            .encode(&[
                PulseGenes {
                    delay: 0b10011,
                    ramp_s: 0b0001,
                    hold_s: 0b1000,
                    level: 0b110,
                },
                PulseGenes {
                    delay: 1,
                    ramp_s: 0,
                    hold_s: 15,
                    level: 7,
                },
            ])
            .unwrap();
        assert_eq!(
            g.to_string(),
            "10011_0001_1000_110_00001_0000_1111_111".replace('_', "")
        );
        let p = enc.decode(&g);
        assert_eq!(
            p[0],
            Pulse {
                delay: 19.0,
                ramp_s: 1.0,
                hold_s: 8.0,
                level: 1.0
            }
        );
        // code 7 is 100 % as well
        assert_eq!(p[1].level, 1.0);
        assert_eq!(enc.gene_widths(), vec![5, 4, 4, 3, 5, 4, 4, 3]);
        assert_eq!(
            codes(&enc.gene_widths(), &g),
            vec![19, 1, 8, 6, 1, 0, 15, 7]
        );
    }

    #[test]
    fn level_table_is_monotone_and_seven_levels() {
        assert!(LEVEL_TABLE_PERCENT.windows(2).all(|w| w[0] <= w[1]));
        let mut distinct = LEVEL_TABLE_PERCENT.to_vec();
        distinct.dedup();
        assert_eq!(distinct, vec![0, 50, 60, 70, 80, 90, 100]);
    }

    #[test]
    fn unit_codes_floor_and_clamp() {
        assert_eq!(code_from_unit(0.0, 5), 0);
        assert_eq!(code_from_unit(0.5, 5), 16);
        assert_eq!(code_from_unit(0.75, 3), 6);
        assert_eq!(code_from_unit(0.999_999, 4), 15);
        assert_eq!(code_from_unit(1.0, 4), 15);
        assert_eq!(code_from_unit(-0.1, 4), 0);
        assert_eq!(code_from_unit(f64::NAN, 4), 0);
        let g = genome_from_unit_point(&[5, 4, 4, 3], &[0.5, 0.25, 0.75, 0.999]);
        assert_eq!(codes(&[5, 4, 4, 3], &g), vec![16, 4, 12, 7]);
    }

    #[test]
    fn encode_rejects_codes_out_of_range() {
        let enc = Encoding::time(1);
        let err = enc
            .encode(&[PulseGenes {
                delay: 32,
                ..PulseGenes::default()
            }])
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "optimiser: encoding: pulse[0].delay code 32 does not fit in 5 bits (0 to 31)"
        );
        let err = enc
            .encode(&[PulseGenes {
                level: 8,
                ..PulseGenes::default()
            }])
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "optimiser: encoding: pulse[0].level code 8 does not fit in 3 bits (0 to 7)"
        );
    }

    #[test]
    fn encode_rejects_too_many_pulses() {
        let err = Encoding::time(1)
            .encode(&[PulseGenes::default(); 2])
            .unwrap_err();
        assert_eq!(
            err.to_string(),
            "optimiser: encoding: 2 pulses given, at most 1 fit"
        );
    }

    #[test]
    fn validate_rejects_bad_settings() {
        assert_eq!(
            Encoding::time(0).validate().unwrap_err().to_string(),
            "optimiser: encoding: `max_pulses` = 0: expected 1 to 256"
        );
        assert_eq!(
            Encoding::time(257).validate().unwrap_err().to_string(),
            "optimiser: encoding: `max_pulses` = 257: expected 1 to 256"
        );
        assert_eq!(
            Encoding::distance(3, 0.0)
                .validate()
                .unwrap_err()
                .to_string(),
            "optimiser: encoding: `distance_step_m` = 0: expected a finite value > 0"
        );
        assert!(Encoding::default().validate().is_ok());
        assert!(Encoding::distance(12, 10.0).validate().is_ok());
    }

    #[test]
    fn check_rejects_wrong_length() {
        let err = Encoding::time(2).check(&Genome::zeros(31)).unwrap_err();
        assert_eq!(
            err.to_string(),
            "optimiser: genome has 31 bits, expected 32 (16 bits × 2 pulses)"
        );
    }

    #[test]
    fn genome_string_rejects_other_characters() {
        let err = "0112".parse::<Genome>().unwrap_err();
        assert_eq!(
            err.to_string(),
            "optimiser: genome: character 3 is `2`, expected `0` or `1`"
        );
        let json = serde_json::to_string(&Genome::from_bits(vec![true, false, true])).unwrap();
        assert_eq!(json, "\"101\"");
        let back: Genome = serde_json::from_str(&json).unwrap();
        assert_eq!(back.bits(), &[true, false, true]);
    }
}
