//! How the kernel's multiply-adds are done at each instruction level.
//!
//! The dense layers are `acc += v · w` over rows of 8, 16 or 64 lanes. Rust never fuses a
//! multiply and an add by itself (fusing changes rounding), and `core` has no `mul_add`, so the
//! fused levels call the FMA instructions explicitly: one instruction and one rounding per lane
//! instead of two, which halves the dense layers' cost. Each level is a fixed sequence of
//! operations, so each is deterministic; the fused levels round differently from the portable
//! one in the last bits.

#![allow(
    unsafe_code,
    reason = "the FMA intrinsics are unsafe to call; each call says why it is sound"
)]

/// One lane-wise multiply-add over a row.
pub(crate) trait Mac {
    /// `acc += v · w`.
    fn axpy<const N: usize>(acc: &mut [f32; N], v: f32, w: &[f32; N]);
}

/// Separate multiply and add: any CPU.
pub(crate) struct Plain;

impl Mac for Plain {
    #[inline(always)]
    fn axpy<const N: usize>(acc: &mut [f32; N], v: f32, w: &[f32; N]) {
        for (a, &wi) in acc.iter_mut().zip(w) {
            *a += v * wi;
        }
    }
}

/// 512-bit FMA. Only instantiated inside a function compiled with AVX-512F and FMA enabled,
/// which is only called once `Isa::detect` found both.
#[cfg(target_arch = "x86_64")]
pub(crate) struct Fused512;

#[cfg(target_arch = "x86_64")]
impl Mac for Fused512 {
    #[inline(always)]
    fn axpy<const N: usize>(acc: &mut [f32; N], v: f32, w: &[f32; N]) {
        use core::arch::x86_64::{
            _mm512_fmadd_ps, _mm512_loadu_ps, _mm512_set1_ps, _mm512_storeu_ps,
        };
        let (a16, a_rest) = acc.as_chunks_mut::<16>();
        let (w16, w_rest) = w.as_chunks::<16>();
        for (a, w) in a16.iter_mut().zip(w16) {
            // SAFETY: `a` and `w` are valid for 16 f32 each and the unaligned forms are used;
            // the CPU supports AVX-512F and FMA (see the type's docs).
            unsafe {
                let r = _mm512_fmadd_ps(
                    _mm512_set1_ps(v),
                    _mm512_loadu_ps(w.as_ptr()),
                    _mm512_loadu_ps(a.as_ptr()),
                );
                _mm512_storeu_ps(a.as_mut_ptr(), r);
            }
        }
        Fused256::axpy_slice(a_rest, v, w_rest);
    }
}

/// 256-bit FMA. Only instantiated inside functions compiled with AVX2 and FMA enabled, which
/// are only called once `Isa::detect` found both.
#[cfg(target_arch = "x86_64")]
pub(crate) struct Fused256;

#[cfg(target_arch = "x86_64")]
impl Fused256 {
    #[inline(always)]
    fn axpy_slice(acc: &mut [f32], v: f32, w: &[f32]) {
        use core::arch::x86_64::{
            _mm256_fmadd_ps, _mm256_loadu_ps, _mm256_set1_ps, _mm256_storeu_ps,
        };
        let (a8, a_rest) = acc.as_chunks_mut::<8>();
        let (w8, w_rest) = w.as_chunks::<8>();
        for (a, w) in a8.iter_mut().zip(w8) {
            // SAFETY: `a` and `w` are valid for 8 f32 each and the unaligned forms are used;
            // the CPU supports AVX2 and FMA (see the type's docs).
            unsafe {
                let r = _mm256_fmadd_ps(
                    _mm256_set1_ps(v),
                    _mm256_loadu_ps(w.as_ptr()),
                    _mm256_loadu_ps(a.as_ptr()),
                );
                _mm256_storeu_ps(a.as_mut_ptr(), r);
            }
        }
        for (a, &wi) in a_rest.iter_mut().zip(w_rest) {
            *a += v * wi;
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl Mac for Fused256 {
    #[inline(always)]
    fn axpy<const N: usize>(acc: &mut [f32; N], v: f32, w: &[f32; N]) {
        Self::axpy_slice(acc, v, w);
    }
}
