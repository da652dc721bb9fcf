//! How the local view becomes bit masks at each instruction level.
//!
//! The first convolution works on bits (see [`crate::conv_net`]), so every step turns the
//! view's 153 rows of 51 values into 153 masks and checks that every value is 0 or 1. Written
//! as a plain fold the compiler widens it into a slow shuffle of 64-bit lanes (about a tenth of
//! the kernel); a vector compare yields the mask bits directly, 16 or 8 values an instruction,
//! and `v · v − v`, fused so that it is rounded once, is exactly zero only for 0 and 1, so the
//! check is one fused multiply-add and one OR a vector, tested once at the end. Every level
//! gives the same bits and the same answer, NaN included (`NaN != 0` is true and NaN is
//! neither 0 nor 1).

#![allow(
    unsafe_code,
    reason = "the vector intrinsics are unsafe to call; each call says why it is sound"
)]

use crate::interfaces::local_view::VIEW_SIZE;
use crate::mac::Plain;
#[cfg(target_arch = "x86_64")]
use crate::mac::{Fused256, Fused512};

// A row's bits fit one u64.
const _: () = assert!(VIEW_SIZE <= 64);

/// One bit mask per row of each channel: bit `j` of `masks[c][i]` is view value `(c, i, j)`.
pub(crate) type ViewMasks = [[u64; VIEW_SIZE]];

/// The view's masks at one instruction level.
/// (By a value of the level, as [`Mac`](crate::mac::Mac): holding one proves the CPU has
/// its instructions.)
pub(crate) trait RowBits: Copy {
    /// Sets bit `j` of each row's mask where the value is not 0, and says whether every
    /// value is exactly 0 or 1: as many rows of `x` as there are masks (`x` holds
    /// `masks.len()` rows of [`VIEW_SIZE`] values).
    fn view_bits(self, x: &[f32], masks: &mut ViewMasks) -> bool;
}

impl RowBits for Plain {
    #[inline(always)]
    fn view_bits(self, x: &[f32], masks: &mut ViewMasks) -> bool {
        let mut binary = true;
        for (m, row) in masks
            .as_flattened_mut()
            .iter_mut()
            .zip(x.as_chunks::<VIEW_SIZE>().0)
        {
            let (bits, ok) = row_bits(row);
            *m = bits;
            binary &= ok;
        }
        binary
    }
}

/// The portable fold over up to 64 values (also the AVX2 level's tail).
#[inline(always)]
fn row_bits(row: &[f32]) -> (u64, bool) {
    row.iter()
        .enumerate()
        .fold((0u64, true), |(m, ok), (j, &v)| {
            (
                m | (u64::from(v != 0.0) << j),
                ok & ((v == 0.0) | (v == 1.0)),
            )
        })
}

#[cfg(target_arch = "x86_64")]
impl RowBits for Fused512 {
    #[inline(always)]
    fn view_bits(self, x: &[f32], masks: &mut ViewMasks) -> bool {
        use core::arch::x86_64::{
            _CMP_NEQ_UQ, _mm512_castps_si512, _mm512_cmp_ps_mask, _mm512_fmsub_ps,
            _mm512_maskz_loadu_ps, _mm512_or_si512, _mm512_setzero_ps, _mm512_setzero_si512,
            _mm512_test_epi32_mask,
        };
        // SAFETY: the CPU supports AVX-512F and FMA, or `self` could not have been made; these only touch
        // registers.
        let mut off = unsafe { _mm512_setzero_si512() };
        for (m, row) in masks
            .as_flattened_mut()
            .iter_mut()
            .zip(x.as_chunks::<VIEW_SIZE>().0)
        {
            let mut bits = 0u64;
            for (k, start) in (0..VIEW_SIZE).step_by(16).enumerate() {
                let lanes = (VIEW_SIZE - start).min(16);
                let live = if lanes == 16 {
                    u16::MAX
                } else {
                    (1u16 << lanes) - 1
                };
                // SAFETY: the masked load reads only the `lanes` values from `start`, all
                // inside `row` (the other lanes are zero and fault-suppressed); the CPU
                // supports AVX-512F and FMA.
                let non_zero = unsafe {
                    let v = _mm512_maskz_loadu_ps(live, row.as_ptr().add(start));
                    off = _mm512_or_si512(off, _mm512_castps_si512(_mm512_fmsub_ps(v, v, v)));
                    _mm512_cmp_ps_mask::<_CMP_NEQ_UQ>(v, _mm512_setzero_ps())
                };
                bits |= u64::from(non_zero) << (16 * k);
            }
            *m = bits;
        }
        // SAFETY: as above.
        unsafe { _mm512_test_epi32_mask(off, off) == 0 }
    }
}

#[cfg(target_arch = "x86_64")]
impl RowBits for Fused256 {
    #[inline(always)]
    fn view_bits(self, x: &[f32], masks: &mut ViewMasks) -> bool {
        use core::arch::x86_64::{
            _CMP_NEQ_UQ, _mm256_castps_si256, _mm256_cmp_ps, _mm256_fmsub_ps, _mm256_loadu_ps,
            _mm256_movemask_ps, _mm256_or_si256, _mm256_setzero_ps, _mm256_setzero_si256,
            _mm256_testz_si256,
        };
        // SAFETY: the CPU supports AVX2 and FMA, or `self` could not have been made; this only
        // touches registers.
        let mut off = unsafe { _mm256_setzero_si256() };
        let mut binary = true;
        for (m, row) in masks
            .as_flattened_mut()
            .iter_mut()
            .zip(x.as_chunks::<VIEW_SIZE>().0)
        {
            let (chunks, rest) = row.as_chunks::<8>();
            let mut bits = 0u64;
            for (k, c) in chunks.iter().enumerate() {
                // SAFETY: `c` is valid for 8 f32 and the unaligned load is used; the CPU
                // supports AVX2 and FMA.
                let non_zero = unsafe {
                    let v = _mm256_loadu_ps(c.as_ptr());
                    off = _mm256_or_si256(off, _mm256_castps_si256(_mm256_fmsub_ps(v, v, v)));
                    _mm256_movemask_ps(_mm256_cmp_ps::<_CMP_NEQ_UQ>(v, _mm256_setzero_ps()))
                };
                // movemask yields the 8 sign bits in the low byte, never negative.
                bits |= u64::from(non_zero as u8) << (8 * k);
            }
            let (tail, tail_ok) = row_bits(rest);
            *m = bits | tail << (8 * chunks.len());
            binary &= tail_ok;
        }
        // SAFETY: as above.
        binary & unsafe { _mm256_testz_si256(off, off) == 1 }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::interfaces::local_view::{MAX_CHANNELS, MAX_VIEW_LEN as VIEW_LEN};

    const CHANNELS: usize = MAX_CHANNELS;

    fn views() -> impl Iterator<Item = [f32; VIEW_LEN]> {
        let specials = [
            0.0,
            1.0,
            -0.0,
            0.5,
            -1.0,
            f32::NAN,
            f32::INFINITY,
            f32::NEG_INFINITY,
            1e-30,
            f32::from_bits(1),
            1.0 + f32::EPSILON,
            1.0 - f32::EPSILON / 2.0,
        ];
        (0..200u32).map(move |seed| {
            let mut s = seed.wrapping_mul(2_654_435_761).wrapping_add(1);
            // A few values off {0, 1} in some views, none in others, so both answers of the
            // check are exercised; the special values land in every lane position over the
            // views, the tails included.
            let rare = 1 + seed % 3;
            core::array::from_fn(|_| {
                s ^= s << 13;
                s ^= s >> 17;
                s ^= s << 5;
                if s % 4096 < rare && seed % 2 == 1 {
                    specials[(s as usize / 4096) % specials.len()]
                } else {
                    f32::from(u8::from(s % 2 == 0))
                }
            })
        })
    }

    #[test]
    fn every_level_gives_the_portable_bits() {
        let mut answers = [0usize; 2];
        for x in views() {
            let mut plain = [[0u64; VIEW_SIZE]; CHANNELS];
            let binary = Plain.view_bits(&x, &mut plain);
            answers[usize::from(binary)] += 1;
            #[cfg(target_arch = "x86_64")]
            {
                let mut wide = [[0u64; VIEW_SIZE]; CHANNELS];
                if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                    assert_eq!(unsafe { Fused256::new() }.view_bits(&x, &mut wide), binary);
                    assert_eq!(wide, plain);
                }
                if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("fma")
                {
                    assert_eq!(unsafe { Fused512::new() }.view_bits(&x, &mut wide), binary);
                    assert_eq!(wide, plain);
                }
            }
        }
        assert!(answers[0] > 20 && answers[1] > 20, "{answers:?}");
    }

    #[test]
    fn each_special_value_alone_decides_the_check() {
        for (v, binary) in [
            (0.0, true),
            (-0.0, true),
            (1.0, true),
            (f32::NAN, false),
            (f32::INFINITY, false),
            (f32::from_bits(1), false),
            (1.0 + f32::EPSILON, false),
            (1.0 - f32::EPSILON / 2.0, false),
            (2.0, false),
        ] {
            for at in [0, 15, 16, 48, 50, VIEW_LEN - 1] {
                let mut x = [0.0f32; VIEW_LEN];
                x[at] = v;
                let mut plain = [[0u64; VIEW_SIZE]; CHANNELS];
                assert_eq!(Plain.view_bits(&x, &mut plain), binary, "{v} at {at}");
                let set = plain
                    .as_flattened()
                    .iter()
                    .map(|m| m.count_ones())
                    .sum::<u32>();
                assert_eq!(set, u32::from(v != 0.0), "{v} at {at}");
                #[cfg(target_arch = "x86_64")]
                {
                    let mut wide = [[0u64; VIEW_SIZE]; CHANNELS];
                    if std::is_x86_feature_detected!("avx512f")
                        && std::is_x86_feature_detected!("fma")
                    {
                        assert_eq!(
                            unsafe { Fused512::new() }.view_bits(&x, &mut wide),
                            binary,
                            "{v} at {at}"
                        );
                        assert_eq!(wide, plain);
                    }
                    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
                    {
                        assert_eq!(
                            unsafe { Fused256::new() }.view_bits(&x, &mut wide),
                            binary,
                            "{v} at {at}"
                        );
                        assert_eq!(wide, plain);
                    }
                }
            }
        }
    }
}
