//! Plain decimals read eight bytes at a time (SWAR), for the CSV reader ([`super::csv`]): a
//! cell such as `13.18768` is one or two 64-bit words, its digits found and combined with a
//! few integer operations, and the value is the correctly rounded one (Clinger's fast path:
//! an exact integer mantissa of at most 15 digits over an exact power of ten). Anything else
//! (exponents, `inf`, long digit strings) goes to the standard library's parser.

/// Powers of ten that are exact in f64.
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// Eight bytes of `bytes` from `j`, the first in the lowest byte (SWAR: eight bytes per step).
#[inline]
pub(super) fn word_at(bytes: &[u8], j: usize) -> Option<u64> {
    let w: &[u8; 8] = bytes.get(j..j + 8)?.try_into().ok()?;
    Some(u64::from_le_bytes(*w))
}

/// 1 in every byte of a word.
pub(super) const ONES: u64 = 0x0101_0101_0101_0101;
/// The high bit of every byte of a word.
pub(super) const HIGHS: u64 = 0x8080_8080_8080_8080;

/// The plain decimal at the start of `bytes` — an optional sign, digits and at most one `.` —
/// as (its value when it has 1 to 15 digits, its length in bytes). With at most 15 digits
/// the mantissa is an exact integer and the power of ten is exact, so their quotient is the
/// correctly rounded value (Clinger's fast path); longer digit strings give `None`. The
/// common case — up to seven digits before and after the point, with eight bytes to read
/// at each — takes the digits eight bytes at a time ([`digit_run`]); the rest is read byte
/// by byte ([`plain_decimal_bytewise`]), with the same result.
#[inline(always)]
pub(super) fn plain_decimal_prefix(bytes: &[u8]) -> (Option<f64>, usize) {
    let (neg, sign_len) = match bytes.first() {
        Some(b'-') => (true, 1),
        Some(b'+') => (false, 1),
        _ => (false, 0),
    };
    let Some(w) = word_at(bytes, sign_len) else {
        return plain_decimal_bytewise(bytes, neg, sign_len);
    };
    let n_int = digit_count(w);
    if n_int == 8 {
        return plain_decimal_bytewise(bytes, neg, sign_len);
    }
    // fewer than eight digits: the byte after them is in the word just read
    let point = sign_len + n_int;
    let (mantissa, n_digits, frac_digits, j) = if bytes[point] != b'.' {
        (digits_value(w, n_int), n_int, 0, point)
    } else {
        // the point taken out of the word: the digits on both of its sides as one run
        let below = (1u64 << (8 * n_int)) - 1;
        let merged = (w & below) | ((w >> 8) & !below);
        let n_all = digit_count(merged);
        let n_frac = n_all - n_int;
        // the merged word ends in a zero byte: at 7 digits the fraction may go on past it
        if n_all < 7 || !bytes.get(sign_len + 8).is_some_and(u8::is_ascii_digit) {
            (
                digits_value(merged, n_all),
                n_all,
                n_frac,
                point + 1 + n_frac,
            )
        } else {
            match word_at(bytes, point + 1).map(digit_run) {
                Some((n_frac, frac)) if n_frac < 8 => (
                    digits_value(w, n_int) * POW10_U64[n_frac] + frac,
                    n_int + n_frac,
                    n_frac,
                    point + 1 + n_frac,
                ),
                _ => return plain_decimal_bytewise(bytes, neg, sign_len),
            }
        }
    };
    if n_digits == 0 {
        return (None, j);
    }
    // below 10¹⁴: exact as an i64 and as an f64 (one instruction to convert, not six)
    let v = mantissa as i64 as f64 / POW10[frac_digits];
    (Some(if neg { -v } else { v }), j)
}

/// [`plain_decimal_prefix`] one byte at a time, after a sign of `sign_len` bytes.
#[inline(never)]
fn plain_decimal_bytewise(bytes: &[u8], neg: bool, sign_len: usize) -> (Option<f64>, usize) {
    let mut mantissa: u64 = 0;
    let mut point = None;
    let mut j = sign_len;
    while let Some(&b) = bytes.get(j) {
        let digit = b.wrapping_sub(b'0');
        if digit < 10 {
            // wraps only past 19 digits, which are refused below
            mantissa = mantissa.wrapping_mul(10).wrapping_add(u64::from(digit));
        } else if b == b'.' && point.is_none() {
            point = Some(j);
        } else {
            break;
        }
        j += 1;
    }
    let n_digits = j - sign_len - usize::from(point.is_some());
    if !(1..=15).contains(&n_digits) {
        return (None, j);
    }
    let frac_digits = point.map_or(0, |p| j - 1 - p);
    let v = mantissa as f64 / POW10[frac_digits];
    (Some(if neg { -v } else { v }), j)
}

/// Powers of ten below 10⁸ as integers.
const POW10_U64: [u64; 8] = [1, 10, 100, 1000, 10_000, 100_000, 1_000_000, 10_000_000];

/// The ASCII digits at the start of the word `w` (its first byte the lowest, as
/// [`word_at`] reads it): (how many, 0 to 8; their value as a decimal integer). SWAR: a byte
/// is a digit when its high nibble is 3 and its low nibble plus 6 stays below 16; the digits
/// are then combined in pairs, fours and eights by three multiplications (the method of
/// Lemire's fast_float, `parse_eight_digits_unrolled`).
#[inline]
fn digit_run(w: u64) -> (usize, u64) {
    let n = digit_count(w);
    (n, digits_value(w, n))
}

/// How many ASCII digits the word `w` starts with (0 to 8): [`digit_run`].
#[inline(always)]
fn digit_count(w: u64) -> usize {
    const HIGH_NIBBLES: u64 = 0xF0F0_F0F0_F0F0_F0F0;
    const LOW_NIBBLES: u64 = 0x0F0F_0F0F_0F0F_0F0F;
    const ZEROS: u64 = 0x3030_3030_3030_3030;
    const SEVENS: u64 = 0x7070_7070_7070_7070;
    // each byte of `z` is 0 for a digit and has a bit of 0xF0 set otherwise
    let z =
        ((w & HIGH_NIBBLES) ^ ZEROS) | (((w & LOW_NIBBLES) + 0x0606_0606_0606_0606) & HIGH_NIBBLES);
    let non_digit = (z | ((z & SEVENS) + SEVENS)) & HIGHS;
    (non_digit.trailing_zeros() / 8) as usize
}

/// The value of the first `n` bytes of `w`, ASCII digits: [`digit_run`].
#[inline(always)]
fn digits_value(w: u64, n: usize) -> u64 {
    if n == 0 {
        return 0;
    }
    // the digits' values in the top n bytes, zeros (leading zeros) below them; a borrow of
    // the subtraction only runs upwards, from the bytes shifted out
    let mut v = w.wrapping_sub(0x3030_3030_3030_3030) << (8 * (8 - n));
    v = v.wrapping_mul(10).wrapping_add(v >> 8);
    const MASK: u64 = 0x0000_00FF_0000_00FF;
    const MUL1: u64 = 100 + (1_000_000 << 32);
    const MUL2: u64 = 1 + (10_000 << 32);
    let v1 = (v & MASK).wrapping_mul(MUL1);
    let v2 = ((v >> 16) & MASK).wrapping_mul(MUL2);
    u64::from((v1.wrapping_add(v2) >> 32) as u32)
}

/// Parses a number cell. Plain decimals of up to 15 digits (`-12.375`, `0`, `1369`) take
/// Clinger's fast path ([`plain_decimal_prefix`]) and everything else (exponents, `inf`,
/// long digit strings) goes to the standard library's parser, so the result is always the
/// correctly rounded value.
#[inline]
pub fn parse_f64(cell: &[u8]) -> Option<f64> {
    match plain_decimal_prefix(cell) {
        (Some(v), used) if used == cell.len() => Some(v),
        _ => std::str::from_utf8(cell).ok()?.parse().ok(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fast_number_path_agrees_with_the_standard_parser() {
        let cases = [
            "0",
            "-0",
            "1369",
            "12.375",
            "-0.1",
            "0.30000000000000004",
            "123456789012345",
            "1234567890123456",
            "9007199254740993",
            ".5",
            "5.",
            "1e3",
            "-2.5E-3",
            "inf",
            "NaN",
            "+7",
            "0000001.25",
            "3.14159265358979",
            "1.7976931348623157e308",
            "123456789012345.",
            ".123456789012345",
            "1234567.89012345",
            "12345678.901234567",
            "-.5",
            "+.",
            "00",
            "9.99999999999999",
        ];
        for c in cases {
            let std: Option<f64> = c.parse().ok();
            let fast = parse_f64(c.as_bytes());
            assert_eq!(
                fast.map(f64::to_bits),
                std.map(f64::to_bits),
                "{c}: {fast:?} vs {std:?}"
            );
        }
        // random plain decimals of 1-20 characters, around the fast path's 15-digit edge
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = |m: u64| {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (state >> 33) % m
        };
        for _ in 0..20_000 {
            let len = 1 + next(20) as usize;
            let mut c: String = (0..len)
                .map(|_| char::from(b'0' + next(10) as u8))
                .collect();
            if next(3) > 0 {
                c.insert(next(len as u64 + 1) as usize, '.');
            }
            if next(4) == 0 {
                c.insert(0, '-');
            }
            let std: Option<f64> = c.parse().ok();
            let fast = parse_f64(c.as_bytes());
            assert_eq!(fast.map(f64::to_bits), std.map(f64::to_bits), "{c}");
            // inside a longer text (eight bytes at a time), the prefix ends where the cell does
            let end = [",", "\n", ".5", "x", "\r\n"][next(5) as usize];
            let in_text = format!("{c}{end}0123456789,0123456789");
            let (v, used) = plain_decimal_prefix(in_text.as_bytes());
            let plain = std.filter(|_| {
                c.trim_start_matches('-')
                    .chars()
                    .filter(char::is_ascii_digit)
                    .count()
                    <= 15
            });
            if end != ".5" || c.contains('.') {
                assert_eq!(used, c.len(), "{in_text:?}");
                assert_eq!(v.map(f64::to_bits), plain.map(f64::to_bits), "{in_text:?}");
            }
        }
        for bad in ["", "-", ".", "1.2.3", "1,5", "abc", "--1"] {
            assert_eq!(parse_f64(bad.as_bytes()), bad.parse().ok(), "{bad}");
        }
    }

    #[test]
    fn a_digit_run_is_read_eight_bytes_at_a_time() {
        // digits next to the bytes just outside '0'..'9' (a nibble test that is off by one
        // would take them), high bytes, zeros; the run and its value against a byte loop
        let alphabet = [
            b'0',
            b'9',
            b'5',
            b'/',
            b':',
            b'.',
            b',',
            0,
            0x80,
            0xB9,
            0x39 + 0x80,
        ];
        let mut state: u64 = 0x5851_F42D_4C95_7F2D;
        for _ in 0..50_000 {
            state = state
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            let digits_first = (state >> 61) as usize + (state >> 60 & 1) as usize * 4;
            let word: [u8; 8] = std::array::from_fn(|k| {
                let pick = (state >> (3 * k + 8)) as usize;
                if k < digits_first {
                    b'0' + (pick % 10) as u8
                } else {
                    alphabet[pick % alphabet.len()]
                }
            });
            let n = word.iter().take_while(|b| b.is_ascii_digit()).count();
            let value = word[..n]
                .iter()
                .fold(0u64, |v, b| v * 10 + u64::from(b - b'0'));
            assert_eq!(digit_run(u64::from_le_bytes(word)), (n, value), "{word:?}");
        }
    }
}
