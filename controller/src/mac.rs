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

/// One lane-wise multiply-add over a row, by a value that stands for its instruction level:
/// a fused level's value can only be made where the CPU has its instructions, so holding one
/// is the proof its methods need, and they are safe to call.
pub(crate) trait Mac: Copy {
    /// `acc += v · w`.
    fn axpy<const N: usize>(self, acc: &mut [f32; N], v: f32, w: &[f32; N]);
}

/// Separate multiply and add: any CPU.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Plain;

impl Mac for Plain {
    #[inline(always)]
    fn axpy<const N: usize>(self, acc: &mut [f32; N], v: f32, w: &[f32; N]) {
        for (a, &wi) in acc.iter_mut().zip(w) {
            *a += v * wi;
        }
    }
}

/// 512-bit FMA: a value exists only where the CPU has AVX-512F, AVX2 and FMA. Its methods
/// are fast when inlined into a function compiled with those features.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fused512(Fused256);

#[cfg(target_arch = "x86_64")]
impl Fused512 {
    /// # Safety
    ///
    /// The CPU running the program must support AVX-512F, AVX2 and FMA.
    #[inline(always)]
    pub(crate) const unsafe fn new() -> Self {
        // SAFETY: AVX2 and FMA are among the caller's promise.
        Self(unsafe { Fused256::new() })
    }
}

#[cfg(target_arch = "x86_64")]
impl Mac for Fused512 {
    #[inline(always)]
    fn axpy<const N: usize>(self, acc: &mut [f32; N], v: f32, w: &[f32; N]) {
        use core::arch::x86_64::{
            _mm512_fmadd_ps, _mm512_loadu_ps, _mm512_set1_ps, _mm512_storeu_ps,
        };
        let (a16, a_rest) = acc.as_chunks_mut::<16>();
        let (w16, w_rest) = w.as_chunks::<16>();
        for (a, w) in a16.iter_mut().zip(w16) {
            // SAFETY: `a` and `w` are valid for 16 f32 each and the unaligned forms are used;
            // the CPU supports AVX-512F and FMA, or `self` could not have been made.
            unsafe {
                let r = _mm512_fmadd_ps(
                    _mm512_set1_ps(v),
                    _mm512_loadu_ps(w.as_ptr()),
                    _mm512_loadu_ps(a.as_ptr()),
                );
                _mm512_storeu_ps(a.as_mut_ptr(), r);
            }
        }
        self.0.axpy_slice(a_rest, v, w_rest);
    }
}

/// 256-bit FMA: a value exists only where the CPU has AVX2 and FMA. Its methods are fast
/// when inlined into a function compiled with those features.
#[cfg(target_arch = "x86_64")]
#[derive(Debug, Clone, Copy)]
pub(crate) struct Fused256(());

#[cfg(target_arch = "x86_64")]
impl Fused256 {
    /// # Safety
    ///
    /// The CPU running the program must support AVX2 and FMA.
    #[inline(always)]
    pub(crate) const unsafe fn new() -> Self {
        Self(())
    }

    #[inline(always)]
    fn axpy_slice(self, acc: &mut [f32], v: f32, w: &[f32]) {
        use core::arch::x86_64::{
            _mm256_fmadd_ps, _mm256_loadu_ps, _mm256_set1_ps, _mm256_storeu_ps,
        };
        let (a8, a_rest) = acc.as_chunks_mut::<8>();
        let (w8, w_rest) = w.as_chunks::<8>();
        for (a, w) in a8.iter_mut().zip(w8) {
            // SAFETY: `a` and `w` are valid for 8 f32 each and the unaligned forms are used;
            // the CPU supports AVX2 and FMA, or `self` could not have been made.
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
    fn axpy<const N: usize>(self, acc: &mut [f32; N], v: f32, w: &[f32; N]) {
        self.axpy_slice(acc, v, w);
    }
}
