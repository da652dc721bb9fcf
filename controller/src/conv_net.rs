//! The fixed-size, allocation-free kernel of the VNPLV network (see [`crate::network`]).
//!
//! Weights are laid out at load so that the innermost loop always runs over output channels
//! (8 or 16 contiguous `f32`, one vector register), and activations are kept channel-last, so
//! every layer is a sequence of "scalar × weight row, added to an accumulator row" that the
//! compiler vectorises without intrinsics.
//!
//! The first convolution is ~60 % of a dense pass's arithmetic, and its input is special: a
//! real local view is binary (every channel is 0 or 1). For a binary view, each output's
//! 5 × 5 × 3 window is 15 rows of 5 bits, and the response of one kernel row to each of its
//! 32 bit patterns is tabulated at load, so the layer is 15 look-ups and adds per output
//! instead of 75 multiply-adds. Any other input (the tests feed random values) takes a general
//! path that scatters its non-zero values, and for a channel with more ones than zeros uses
//! `conv(x) = Σw + conv(x − 1)`. Both give the dense convolution's values up to rounding, and
//! each is a fixed sequence of operations, so the result is deterministic.

use crate::interfaces::WeightsFile;
use crate::interfaces::local_view::{VIEW_AREA, VIEW_LEN, VIEW_SIZE};
use crate::isa::{Isa, Level};
#[cfg(target_arch = "x86_64")]
use crate::mac::{Fused256, Fused512};
use crate::mac::{Mac, Plain};
use crate::network::{ACTIONS, CONV1, CONV2, CONV3, FLAT, Family, HIDDEN, VNPLV_TENSORS};
use crate::static_net::{WeightsError, tensor};

const S1: usize = CONV1.out_side();
const S2: usize = CONV2.out_side();
const S3: usize = CONV3.out_side();
const K1: usize = CONV1.k;
const T1: usize = CONV1.taps();
const T2: usize = CONV2.taps();
const T3: usize = CONV3.taps();
const C1: usize = CONV1.out_c;
// The binary path sums each kernel row's five look-ups by hand.
const _: () = assert!(K1 == 5 && CONV1.in_c == 3);
const C2: usize = CONV2.out_c;
const C3: usize = CONV3.out_c;

/// The VNPLV Q-network with its weights and scratch in fixed-size arrays (about 140 KiB).
#[derive(Clone)]
pub struct ConvQNet {
    isa: Isa,
    /// `[ci][ky][kx]` rows of `[co]`.
    w1: [[f32; C1]; T1],
    /// Per input channel, the sum of its taps: the response to a channel of ones.
    w1_sum: [[f32; C1]; 3],
    /// Per input channel and kernel row, the response to each of the 32 binary patterns of
    /// that row's 5 taps: a binary view's first layer is 15 look-ups per output.
    lut1: [[[[f32; C1]; 1 << K1]; K1]; 3],
    b1: [f32; C1],
    /// `[ky][kx][ci]` rows of `[co]`.
    w2: [[f32; C2]; T2],
    b2: [f32; C2],
    w3: [[f32; C3]; T3],
    b3: [f32; C3],
    /// `[pixel][channel]` (channel-last flatten) rows of `[out]`.
    fc1: [[f32; HIDDEN]; FLAT],
    fc1_b: [f32; HIDDEN],
    fc2: [[f32; ACTIONS]; HIDDEN],
    fc2_b: [f32; ACTIONS],
    a1: [[f32; C1]; S1 * S1],
    a2: [[f32; C2]; S2 * S2],
    a3: [[f32; C3]; S3 * S3],
}

impl core::fmt::Debug for ConvQNet {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("ConvQNet")
            .field("isa", &self.isa)
            .finish_non_exhaustive()
    }
}

impl ConvQNet {
    /// A network of zeros, to be loaded in place: on a target without a heap it can live in a
    /// `static`.
    pub const fn zeroed() -> Self {
        Self {
            isa: Isa::portable(),
            w1: [[0.0; C1]; T1],
            w1_sum: [[0.0; C1]; 3],
            lut1: [[[[0.0; C1]; 1 << K1]; K1]; 3],
            b1: [0.0; C1],
            w2: [[0.0; C2]; T2],
            b2: [0.0; C2],
            w3: [[0.0; C3]; T3],
            b3: [0.0; C3],
            fc1: [[0.0; HIDDEN]; FLAT],
            fc1_b: [0.0; HIDDEN],
            fc2: [[0.0; ACTIONS]; HIDDEN],
            fc2_b: [0.0; ACTIONS],
            a1: [[0.0; C1]; S1 * S1],
            a2: [[0.0; C2]; S2 * S2],
            a3: [[0.0; C3]; S3 * S3],
        }
    }

    /// Loads the tensors of a VNPLV weights blob and detects the instruction level. On error
    /// the network is left unchanged.
    pub fn load(&mut self, file: &WeightsFile<'_>) -> Result<(), WeightsError> {
        if file.family() != Family::Vnplv.blob_code() {
            return Err(WeightsError::Family {
                expected: Family::Vnplv.blob_code(),
                got: file.family(),
            });
        }
        let get = |i: usize| tensor(file, &VNPLV_TENSORS[i]).map(|t| t.values());
        let (w1, b1, w2, b2, w3, b3) = (get(0)?, get(1)?, get(2)?, get(3)?, get(4)?, get(5)?);
        let (f1, f1b, f2, f2b) = (get(6)?, get(7)?, get(8)?, get(9)?);
        let mut w1 = w1;
        // ONNX conv weights are [co][ci][ky][kx]; the kernel wants rows of co per tap.
        for co in 0..C1 {
            for tap in 0..T1 {
                self.w1[tap][co] = w1.next().unwrap_or(0.0);
            }
        }
        for (c, sum) in self.w1_sum.iter_mut().enumerate() {
            for (co, s) in sum.iter_mut().enumerate() {
                // Summed in tap order, once, so the complement path is deterministic.
                *s = (0..K1 * K1).fold(0.0, |acc, t| acc + self.w1[c * K1 * K1 + t][co]);
            }
        }
        for c in 0..CONV1.in_c {
            for ky in 0..K1 {
                for (pattern, out) in self.lut1[c][ky].iter_mut().enumerate() {
                    let mut acc = [0.0f32; C1];
                    for kx in (0..K1).filter(|kx| pattern & (1 << kx) != 0) {
                        axpy(&mut acc, 1.0, &self.w1[(c * K1 + ky) * K1 + kx]);
                    }
                    *out = acc;
                }
            }
        }
        fill(&mut self.b1, b1);
        fill_taps(&mut self.w2, CONV2.in_c, w2);
        fill(&mut self.b2, b2);
        fill_taps(&mut self.w3, CONV3.in_c, w3);
        fill(&mut self.b3, b3);
        let mut f1 = f1;
        for o in 0..HIDDEN {
            for onnx_in in 0..FLAT {
                // ONNX flattens NCHW: index c·25 + p; the kernel's activations are [p][c].
                let (c, p) = (onnx_in / (S3 * S3), onnx_in % (S3 * S3));
                self.fc1[p * C3 + c][o] = f1.next().unwrap_or(0.0);
            }
        }
        fill(&mut self.fc1_b, f1b);
        let mut f2 = f2;
        for o in 0..ACTIONS {
            for i in 0..HIDDEN {
                self.fc2[i][o] = f2.next().unwrap_or(0.0);
            }
        }
        fill(&mut self.fc2_b, f2b);
        self.isa = Isa::detect();
        Ok(())
    }

    /// Forces an instruction level (benchmarks and tests compare them); `Isa::detect()` is
    /// what [`ConvQNet::load`] picks.
    pub fn set_isa(&mut self, isa: Isa) {
        self.isa = isa;
    }

    /// The instruction level in use.
    pub fn isa(&self) -> Isa {
        self.isa
    }

    /// The eight Q-values of a local view.
    pub fn forward(&mut self, x: &[f32; VIEW_LEN], q: &mut [f32; ACTIONS]) {
        match self.isa.0 {
            #[cfg(target_arch = "x86_64")]
            Level::Avx512 => {
                #[allow(unsafe_code)]
                // SAFETY: an Isa at this level is only made by Isa::detect after the CPU (or the
                // compile-time target) was found to support AVX-512F, AVX2 and FMA.
                unsafe {
                    self.forward_avx512(x, q)
                }
            }
            #[cfg(target_arch = "x86_64")]
            Level::Avx2 => {
                #[allow(unsafe_code)]
                // SAFETY: as above, for AVX2 and FMA.
                unsafe {
                    self.forward_avx2(x, q)
                }
            }
            Level::Portable => self.forward_portable(x, q),
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f,fma")]
    fn forward_avx512(&mut self, x: &[f32; VIEW_LEN], q: &mut [f32; ACTIONS]) {
        self.forward_with::<Fused512>(x, q);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn forward_avx2(&mut self, x: &[f32; VIEW_LEN], q: &mut [f32; ACTIONS]) {
        self.forward_with::<Fused256>(x, q);
    }

    fn forward_portable(&mut self, x: &[f32; VIEW_LEN], q: &mut [f32; ACTIONS]) {
        self.forward_with::<Plain>(x, q);
    }

    #[inline(always)]
    fn forward_with<M: Mac>(&mut self, x: &[f32; VIEW_LEN], q: &mut [f32; ACTIONS]) {
        self.conv1(x);
        conv_s2::<M, { CONV2.in_c }, C2, { CONV2.k }, S1, S2>(
            &self.a1,
            &self.w2,
            &self.b2,
            &mut self.a2,
        );
        conv_s2::<M, { CONV3.in_c }, C3, { CONV3.k }, S2, S3>(
            &self.a2,
            &self.w3,
            &self.b3,
            &mut self.a3,
        );
        // Four partial sums (pixel index mod 4) so the 400 adds are four independent chains;
        // they are added in a fixed order, so the result is still one deterministic value.
        let mut parts = [[0.0f32; HIDDEN]; 4];
        for (k, (rows, a)) in self.fc1.chunks_exact(C3).zip(self.a3.iter()).enumerate() {
            let part = &mut parts[k % 4];
            for (w, &v) in rows.iter().zip(a) {
                M::axpy(part, v, w);
            }
        }
        let mut h = self.fc1_b;
        for part in &parts {
            for (x, p) in h.iter_mut().zip(part) {
                *x += p;
            }
        }
        let mut out = self.fc2_b;
        for (w, &v) in self.fc2.iter().zip(&h) {
            M::axpy(&mut out, relu(v), w);
        }
        *q = out;
    }

    /// `a1 = relu(conv1(x))`: by look-ups for a binary view (every real one), by scattering
    /// the non-zero inputs otherwise (see the module docs).
    #[inline(always)]
    fn conv1(&mut self, x: &[f32; VIEW_LEN]) {
        // One branch-free pass: the rows' bit masks, and whether every value is 0 or 1.
        let mut masks = [[0u64; VIEW_SIZE]; 3];
        let mut binary = true;
        for (m, row) in masks
            .as_flattened_mut()
            .iter_mut()
            .zip(x.chunks_exact(VIEW_SIZE))
        {
            let (bits, ok) = row
                .iter()
                .enumerate()
                .fold((0u64, true), |(m, ok), (j, &v)| {
                    (
                        m | (u64::from(v != 0.0) << j),
                        ok & ((v == 0.0) | (v == 1.0)),
                    )
                });
            *m = bits;
            binary &= ok;
        }
        if binary {
            self.conv1_binary(&masks);
        } else {
            self.conv1_scatter(x);
        }
    }

    #[inline(always)]
    fn conv1_binary(&mut self, masks: &[[u64; VIEW_SIZE]; 3]) {
        // Every input row's 5-bit window at each output column, once: a row serves up to
        // three output rows.
        let mut patterns = [[[0u8; S1]; VIEW_SIZE]; 3];
        for (pc, mc) in patterns.iter_mut().zip(masks) {
            for (p, &m) in pc.iter_mut().zip(mc) {
                for (ox, v) in p.iter_mut().enumerate() {
                    *v = ((m >> (2 * ox)) & ((1 << K1) - 1)) as u8;
                }
            }
        }
        let (lut, b1) = (&self.lut1, self.b1);
        for (oy, out_row) in self.a1.chunks_exact_mut(S1).enumerate() {
            for (ox, out) in out_row.iter_mut().enumerate() {
                let t =
                    |c: usize, ky: usize| &lut[c][ky][usize::from(patterns[c][2 * oy + ky][ox])];
                let mut acc = b1;
                // Each channel's five rows summed as a shallow tree: short dependency chains.
                for c in 0..CONV1.in_c {
                    let (r0, r1, r2, r3, r4) = (t(c, 0), t(c, 1), t(c, 2), t(c, 3), t(c, 4));
                    for (i, a) in acc.iter_mut().enumerate() {
                        *a += ((r0[i] + r1[i]) + (r2[i] + r3[i])) + r4[i];
                    }
                }
                *out = acc.map(relu);
            }
        }
    }

    #[inline(always)]
    fn conv1_scatter(&mut self, x: &[f32; VIEW_LEN]) {
        for a in self.a1.iter_mut() {
            *a = self.b1;
        }
        for c in 0..CONV1.in_c {
            let plane = &x[c * VIEW_AREA..(c + 1) * VIEW_AREA];
            // 32-bit counts keep the lanes as wide as the values'.
            let non_zero: u32 = plane.iter().map(|&v| u32::from(v != 0.0)).sum();
            let non_one: u32 = plane.iter().map(|&v| u32::from(v != 1.0)).sum();
            let offset = if non_one < non_zero {
                for a in self.a1.iter_mut() {
                    for (v, s) in a.iter_mut().zip(&self.w1_sum[c]) {
                        *v += s;
                    }
                }
                1.0
            } else {
                0.0
            };
            const CHUNK: usize = 16;
            for (k, chunk) in plane.chunks(CHUNK).enumerate() {
                // Branch-free test of the whole chunk, so empty stretches cost one compare.
                if !chunk.iter().fold(false, |any, &v| any | (v != offset)) {
                    continue;
                }
                for (t, &v) in chunk.iter().enumerate() {
                    if v != offset {
                        let i = k * CHUNK + t;
                        self.scatter1(c, i / VIEW_SIZE, i % VIEW_SIZE, v - offset);
                    }
                }
            }
        }
        for a in self.a1.iter_mut() {
            for v in a.iter_mut() {
                *v = relu(*v);
            }
        }
    }

    /// Adds input `(c, y, j) = v` to every first-layer output whose window covers it.
    #[inline(always)]
    fn scatter1(&mut self, c: usize, y: usize, j: usize, v: f32) {
        let span = |p: usize| {
            let lo = if p >= K1 - 1 {
                (p - (K1 - 1)).div_ceil(2)
            } else {
                0
            };
            let hi = (p / 2).min(S1 - 1);
            (lo, hi)
        };
        let (oy_lo, oy_hi) = span(y);
        let (ox_lo, ox_hi) = span(j);
        for oy in oy_lo..=oy_hi {
            let ky = y - 2 * oy;
            for ox in ox_lo..=ox_hi {
                let kx = j - 2 * ox;
                let w = &self.w1[(c * K1 + ky) * K1 + kx];
                axpy(&mut self.a1[oy * S1 + ox], v, w);
            }
        }
    }
}

impl Default for ConvQNet {
    fn default() -> Self {
        Self::zeroed()
    }
}

/// Convolution weights from ONNX order `[co][ci][ky·kx]` into the kernel's rows `[ky·kx][ci]`
/// of `[co]`.
fn fill_taps<const CO: usize, const T: usize>(
    dst: &mut [[f32; CO]; T],
    in_c: usize,
    src: impl Iterator<Item = f32>,
) {
    let taps = T / in_c.max(1);
    // Taps the source does not reach stay zero, as with `fill`.
    *dst = [[0.0; CO]; T];
    for (i, v) in src.take(CO * T).enumerate() {
        let (co, rest) = (i / T, i % T);
        let (ci, kk) = (rest / taps, rest % taps);
        dst[kk * in_c + ci][co] = v;
    }
}

fn fill<const N: usize>(dst: &mut [f32; N], mut src: impl Iterator<Item = f32>) {
    for d in dst {
        *d = src.next().unwrap_or(0.0);
    }
}

#[inline(always)]
fn relu(v: f32) -> f32 {
    if v > 0.0 { v } else { 0.0 }
}

/// `acc += v · w`, lane by lane, without fusing (load-time and scatter paths).
#[inline(always)]
fn axpy<const N: usize>(acc: &mut [f32; N], v: f32, w: &[f32; N]) {
    for (a, &wi) in acc.iter_mut().zip(w) {
        *a += v * wi;
    }
}

/// A stride-2, unpadded convolution over channel-last activations, followed by ReLU.
#[inline(always)]
fn conv_s2<
    M: Mac,
    const CI: usize,
    const CO: usize,
    const K: usize,
    const IN: usize,
    const OUT: usize,
>(
    input: &[[f32; CI]],
    w: &[[f32; CO]],
    b: &[f32; CO],
    out: &mut [[f32; CO]],
) {
    // A whole output row at once: 11 or 5 independent accumulators are enough to keep the
    // adds from waiting on each other's latency, and every weight row is loaded once a row.
    for oy in 0..OUT {
        conv_block::<M, CI, CO, K, IN, OUT, OUT>(input, w, b, out, oy, 0);
    }
}

/// `P` neighbouring outputs of one row at once: independent accumulators keep the adds from
/// waiting on each other. In channel-last layout the `K` taps of one kernel row and all their
/// channels are `K · CI` contiguous values, so each kernel row is one slice per output.
#[inline(always)]
fn conv_block<
    M: Mac,
    const CI: usize,
    const CO: usize,
    const K: usize,
    const IN: usize,
    const OUT: usize,
    const P: usize,
>(
    input: &[[f32; CI]],
    w: &[[f32; CO]],
    b: &[f32; CO],
    out: &mut [[f32; CO]],
    oy: usize,
    ox: usize,
) {
    let flat = input.as_flattened();
    let span = K * CI;
    let mut acc = [*b; P];
    for ky in 0..K {
        let Some(wk) = w.get(ky * span..(ky + 1) * span) else {
            return;
        };
        let row = (2 * oy + ky) * IN;
        let patch: [&[f32]; P] = core::array::from_fn(|p| {
            let start = (row + 2 * (ox + p)) * CI;
            flat.get(start..start + span).unwrap_or(&[])
        });
        if patch.iter().any(|s| s.len() != span) {
            return;
        }
        for (t, wr) in wk.iter().enumerate() {
            for (a, s) in acc.iter_mut().zip(&patch) {
                M::axpy(a, s[t], wr);
            }
        }
    }
    for (p, a) in acc.iter().enumerate() {
        out[oy * OUT + ox + p] = a.map(relu);
    }
}
