//! The fixed-size, allocation-free kernel of the VNPLV network (see [`crate::network`]).
//!
//! Weights are laid out at load so that the innermost loop always runs over output channels
//! (8 or 16 contiguous `f32`, one vector register), and activations are kept channel-last, so
//! every layer is a sequence of "scalar × weight row, added to an accumulator row" that the
//! compiler vectorises without intrinsics.
//!
//! Two properties of real inputs do most of the work:
//!
//! * **A real local view is binary** (every channel is 0 or 1). For a binary view, each
//!   output's 5 × 5 × C window is 5·C rows of 5 bits, and the response of one kernel row to each
//!   of its 32 bit patterns is tabulated at load, so the first layer is look-ups and adds
//!   instead of 25·C multiply-adds an output, and outputs whose window holds no one in a
//!   channel (all of the goal channel but a few, most of the obstacles' and the motion
//!   channels') skip that channel. Any other
//!   input (the tests feed random values) takes a general path that scatters its non-zero
//!   values, and for a channel with more ones than zeros uses `conv(x) = Σw + conv(x − 1)`.
//! * **The activations are mostly zero** after each ReLU (with the shipped policy on the
//!   bench's Halifax walk, 93 % of the first layer's outputs, 89 % of the second's and a third
//!   of the third's), so the second and third layers skip every tap whose inputs along an
//!   output row are all zero, and the first dense layer skips the rows of zero inputs.
//!
//! Skipping only ever leaves out terms that are exactly zero (the weights are finite: both
//! loaders refuse others), so the result is the dense computation's bit for bit, and each path
//! is a fixed sequence of operations, so it is deterministic.

use crate::interfaces::WeightsFile;
use crate::interfaces::local_view::{MAX_CHANNELS, VIEW_AREA, VIEW_SIZE, ViewLayout};
use crate::isa::{Isa, Level};
use crate::local_view::ViewBits;
#[cfg(target_arch = "x86_64")]
use crate::mac::{Fused256, Fused512};
use crate::mac::{Mac, Plain};
use crate::network::{ACTIONS, CONV1, CONV2, CONV3, FLAT, Family, HIDDEN};
use crate::row_bits::RowBits;
use crate::static_net::{WeightsError, tensor};

const S1: usize = CONV1.out_side();
const S2: usize = CONV2.out_side();
const S3: usize = CONV3.out_side();
const K1: usize = CONV1.k;
/// Taps of one input channel of the first layer.
const TAPS1: usize = K1 * K1;
/// The first layer's taps for the largest view.
const T1: usize = MAX_CHANNELS * TAPS1;
const T2: usize = CONV2.taps();
const T3: usize = CONV3.taps();
const C1: usize = CONV1.out_c;
// The binary path sums each kernel row's five look-ups by hand.
const _: () = assert!(K1 == 5);
const C2: usize = CONV2.out_c;
const C3: usize = CONV3.out_c;

/// What the kernel is given: the spec's tensor, or the same view as bits.
#[derive(Clone, Copy)]
enum Input<'a> {
    /// The tensor of the network's layout ([`ViewLayout::len`] values).
    Tensor(&'a [f32]),
    Bits(&'a ViewBits),
}

/// The VNPLV Q-network with its weights and scratch in fixed-size arrays (about 180 KiB),
/// sized for the largest view layout and run for the layout of the weights it loaded.
#[derive(Clone)]
pub struct ConvQNet {
    isa: Isa,
    /// The view it reads.
    layout: ViewLayout,
    /// `[ci][ky][kx]` rows of `[co]` (the layout's channels; the rest zero).
    w1: [[f32; C1]; T1],
    /// Per input channel, the sum of its taps: the response to a channel of ones.
    w1_sum: [[f32; C1]; MAX_CHANNELS],
    /// Per input channel and kernel row, the response to each of the 32 binary patterns of
    /// that row's 5 taps: a binary view's first layer is 5 look-ups per channel and output.
    lut1: [[[[f32; C1]; 1 << K1]; K1]; MAX_CHANNELS],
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
            .field("layout", &self.layout)
            .finish_non_exhaustive()
    }
}

impl ConvQNet {
    /// A network of zeros, to be loaded in place: on a target without a heap it can live in a
    /// `static`.
    pub const fn zeroed() -> Self {
        Self {
            isa: Isa::portable(),
            layout: ViewLayout::SNAPSHOT,
            w1: [[0.0; C1]; T1],
            w1_sum: [[0.0; C1]; MAX_CHANNELS],
            lut1: [[[[0.0; C1]; 1 << K1]; K1]; MAX_CHANNELS],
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
        let code = crate::interfaces::weights_file::FAMILY_VNPLV_CONV;
        let Some(family @ Family::Vnplv(layout)) =
            Family::from_blob(file.family(), file.family_parameter())
        else {
            return Err(WeightsError::Family {
                expected: code,
                got: file.family(),
            });
        };
        let specs = family.tensors();
        let get = |i: usize| tensor(file, &specs[i]).map(|t| t.values());
        let (w1, b1, w2, b2, w3, b3) = (get(0)?, get(1)?, get(2)?, get(3)?, get(4)?, get(5)?);
        let (f1, f1b, f2, f2b) = (get(6)?, get(7)?, get(8)?, get(9)?);
        let mut w1 = w1;
        let taps = layout.channels() * TAPS1;
        self.layout = layout;
        self.w1 = [[0.0; C1]; T1];
        // ONNX conv weights are [co][ci][ky][kx]; the kernel wants rows of co per tap.
        for co in 0..C1 {
            for row in self.w1.iter_mut().take(taps) {
                row[co] = w1.next().unwrap_or(0.0);
            }
        }
        for (c, sum) in self.w1_sum.iter_mut().enumerate() {
            for (co, s) in sum.iter_mut().enumerate() {
                // Summed in tap order, once, so the complement path is deterministic.
                *s = (0..TAPS1).fold(0.0, |acc, t| acc + self.w1[c * TAPS1 + t][co]);
            }
        }
        for c in 0..MAX_CHANNELS {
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

    /// The view layout of the weights loaded: what [`Self::forward`] and
    /// [`Self::forward_bits`] take.
    pub fn layout(&self) -> ViewLayout {
        self.layout
    }

    /// The eight Q-values of a local view's tensor; `None` when `x` is not the layout's
    /// length.
    pub fn forward(&mut self, x: &[f32], q: &mut [f32; ACTIONS]) -> Option<()> {
        (x.len() == self.layout.len()).then(|| self.dispatch(Input::Tensor(x), q))
    }

    /// The eight Q-values of a local view given as bits: the same values as [`Self::forward`]
    /// on its tensor, bit for bit, without reading its `f32`; `None` when the view is of
    /// another layout.
    pub fn forward_bits(&mut self, view: &ViewBits, q: &mut [f32; ACTIONS]) -> Option<()> {
        (view.layout() == self.layout).then(|| self.dispatch(Input::Bits(view), q))
    }

    fn dispatch(&mut self, x: Input<'_>, q: &mut [f32; ACTIONS]) {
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
    fn forward_avx512(&mut self, x: Input<'_>, q: &mut [f32; ACTIONS]) {
        #[allow(unsafe_code)]
        // SAFETY: this function runs only where its target features are there (its caller's
        // promise).
        let m = unsafe { Fused512::new() };
        self.forward_with(m, x, q);
    }

    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn forward_avx2(&mut self, x: Input<'_>, q: &mut [f32; ACTIONS]) {
        #[allow(unsafe_code)]
        // SAFETY: as above.
        let m = unsafe { Fused256::new() };
        self.forward_with(m, x, q);
    }

    fn forward_portable(&mut self, x: Input<'_>, q: &mut [f32; ACTIONS]) {
        self.forward_with(Plain, x, q);
    }

    #[inline(always)]
    fn forward_with<M: Mac + RowBits>(&mut self, m: M, x: Input<'_>, q: &mut [f32; ACTIONS]) {
        match x {
            Input::Tensor(x) => self.conv1(m, x),
            Input::Bits(view) => self.conv1_binary(view.rows()),
        }
        conv_s2::<M, { CONV2.in_c }, C2, { CONV2.k }, S1, S2>(
            m,
            &self.a1,
            &self.w2,
            &self.b2,
            &mut self.a2,
        );
        conv_s2::<M, { CONV3.in_c }, C3, { CONV3.k }, S2, S3>(
            m,
            &self.a2,
            &self.w3,
            &self.b3,
            &mut self.a3,
        );
        // Four partial sums (pixel index mod 4) so the 400 adds are four independent chains;
        // they are added in a fixed order, so the result is still one deterministic value.
        // Four pixels at a time, so the sums stay in 16 vector registers at 512 bits.
        let mut parts = [[0.0f32; HIDDEN]; 4];
        let (quads, last) = self.fc1.as_chunks::<{ 4 * C3 }>();
        let (pixel_quads, last_pixels) = self.a3.as_chunks::<4>();
        for (rows, pixels) in quads.iter().zip(pixel_quads) {
            for ((part, rows), pixel) in parts.iter_mut().zip(rows.as_chunks::<C3>().0).zip(pixels)
            {
                add_live_rows::<M, C3>(m, part, rows, pixel);
            }
        }
        // 25 pixels: the last starts a new round, so it goes to the first sum.
        for ((part, rows), pixel) in parts.iter_mut().zip(last.chunks_exact(C3)).zip(last_pixels) {
            add_live_rows::<M, C3>(m, part, rows, pixel);
        }
        let mut h = self.fc1_b;
        for part in &parts {
            for (x, p) in h.iter_mut().zip(part) {
                *x += p;
            }
        }
        let mut out = self.fc2_b;
        for (w, &v) in self.fc2.iter().zip(&h) {
            m.axpy(&mut out, relu(v), w);
        }
        *q = out;
    }

    /// `a1 = relu(conv1(x))`: from bits for a binary view (every real one), by scattering
    /// the non-zero inputs otherwise (see the module docs).
    #[inline(always)]
    fn conv1<M: RowBits>(&mut self, m: M, x: &[f32]) {
        let mut masks = [[0u64; VIEW_SIZE]; MAX_CHANNELS];
        let masks = &mut masks[..self.layout.channels()];
        let binary = m.view_bits(x, masks);
        if binary {
            self.conv1_binary(masks);
        } else {
            self.conv1_scatter(x);
        }
    }

    #[inline(always)]
    fn conv1_binary(&mut self, masks: &[[u64; VIEW_SIZE]]) {
        for a in self.a1.iter_mut() {
            *a = self.b1;
        }
        for (c, mask) in masks.iter().enumerate() {
            self.conv1_lookup(c, mask);
        }
        for a in self.a1.iter_mut() {
            *a = a.map(relu);
        }
    }

    /// Adds channel `c`'s part of the first layer by look-ups, 5 per output, skipping the
    /// outputs whose window holds no one: their look-ups are all the zero row, so skipping
    /// them changes no bit of the result. The goal channel has one cell and the obstacles a
    /// few discs, so they cost a handful of outputs instead of 576.
    #[inline(always)]
    fn conv1_lookup(&mut self, c: usize, mask: &[u64; VIEW_SIZE]) {
        let lut = &self.lut1[c];
        for (oy, out_row) in self.a1.chunks_exact_mut(S1).enumerate() {
            let Some(rows) = mask.get(2 * oy..2 * oy + K1) else {
                return;
            };
            let window: [u64; K1] = core::array::from_fn(|ky| rows[ky]);
            let any = window.iter().fold(0, |a, &m| a | m);
            // Bit i of `reach` is set when any of input columns i..i+4 holds a one; output
            // column ox starts at input column 2·ox.
            let reach = (0..K1).fold(0, |r, k| r | any >> k);
            let mut live = even_bits(reach);
            while live != 0 {
                let ox = live.trailing_zeros() as usize;
                live &= live - 1;
                let Some(out) = out_row.get_mut(ox) else {
                    return;
                };
                let t = |ky: usize| {
                    let pattern = (window[ky] >> (2 * ox)) as usize & ((1 << K1) - 1);
                    &lut[ky][pattern]
                };
                let (r0, r1, r2, r3, r4) = (t(0), t(1), t(2), t(3), t(4));
                // Summed in a local row, as a shallow tree: one vector add chain of three.
                let mut acc = *out;
                for (i, a) in acc.iter_mut().enumerate() {
                    *a += ((r0[i] + r1[i]) + (r2[i] + r3[i])) + r4[i];
                }
                *out = acc;
            }
        }
    }

    #[inline(always)]
    fn conv1_scatter(&mut self, x: &[f32]) {
        for a in self.a1.iter_mut() {
            *a = self.b1;
        }
        for (c, plane) in x
            .chunks_exact(VIEW_AREA)
            .take(self.layout.channels())
            .enumerate()
        {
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

/// `part += Σ pixel[c] · rows[c]` over the pixel's non-zero channels, in channel order: a
/// third of the third layer's outputs are zero, and their rows need not even be loaded.
#[inline(always)]
fn add_live_rows<M: Mac, const C: usize>(
    m: M,
    part: &mut [f32; HIDDEN],
    rows: &[[f32; HIDDEN]],
    pixel: &[f32; C],
) {
    let mut live = pixel
        .iter()
        .enumerate()
        .fold(0u64, |m, (c, &v)| m | u64::from(v != 0.0) << c);
    while live != 0 {
        let c = live.trailing_zeros() as usize;
        live &= live - 1;
        if let (Some(w), Some(&v)) = (rows.get(c), pixel.get(c)) {
            m.axpy(part, v, w);
        }
    }
}

/// Bits 0, 2, 4, … of `x` packed into bits 0, 1, 2, …: which outputs of a stride-2 row are
/// live.
#[inline(always)]
fn even_bits(x: u64) -> u32 {
    let mut x = x & 0x5555_5555_5555_5555;
    x = (x | x >> 1) & 0x3333_3333_3333_3333;
    x = (x | x >> 2) & 0x0f0f_0f0f_0f0f_0f0f;
    x = (x | x >> 4) & 0x00ff_00ff_00ff_00ff;
    x = (x | x >> 8) & 0x0000_ffff_0000_ffff;
    x = (x | x >> 16) & 0x0000_0000_ffff_ffff;
    x as u32 & ((1 << S1) - 1)
}

/// A stride-2, unpadded convolution over channel-last activations, followed by ReLU.
///
/// The inputs are ReLU outputs and mostly zero (see the module docs), so a tap whose inputs
/// along the output row are all zero is skipped. Its multiply-adds would each have added an
/// exact zero, so skipping them changes no bit of the result (at most the sign of a zero sum,
/// which the ReLU erases); the weights are finite (both loaders refuse others), so `0 · w` is
/// always zero.
#[inline(always)]
fn conv_s2<
    M: Mac,
    const CI: usize,
    const CO: usize,
    const K: usize,
    const IN: usize,
    const OUT: usize,
>(
    m: M,
    input: &[[f32; CI]],
    w: &[[f32; CO]],
    b: &[f32; CO],
    out: &mut [[f32; CO]],
) {
    const { assert!(K * CI <= 64 && CI <= 32) };
    let live: [[u64; 2]; IN] = core::array::from_fn(|y| live_channels::<CI, IN>(input, y));
    for oy in 0..OUT {
        conv_row::<M, CI, CO, K, IN, OUT>(m, input, w, b, &live, out, oy);
    }
}

/// Bit `ci` of `[0]` (`[1]`) is set when channel `ci` of input row `y` is non-zero in some
/// even (odd) column: a stride-2 output row reads one parity per kernel column.
#[inline(always)]
fn live_channels<const CI: usize, const IN: usize>(input: &[[f32; CI]], y: usize) -> [u64; 2] {
    let mut any = [[0u32; CI]; 2];
    let row = input.get(y * IN..(y + 1) * IN).unwrap_or(&[]);
    for (x, pixel) in row.iter().enumerate() {
        for (a, v) in any[x % 2].iter_mut().zip(pixel) {
            // Without the sign bit: −0 is zero too.
            *a |= v.to_bits() & 0x7fff_ffff;
        }
    }
    any.map(|a| {
        a.iter()
            .enumerate()
            .fold(0, |m, (ci, &bits)| m | u64::from(bits != 0) << ci)
    })
}

/// One output row: its `OUT` outputs in independent accumulators (11 or 5), which keeps the
/// adds from waiting on each other's latency and loads every weight row once a row. In
/// channel-last layout the `K` taps of one kernel row and all their channels are `K · CI`
/// contiguous values, so each kernel row is one slice per output.
#[inline(always)]
fn conv_row<
    M: Mac,
    const CI: usize,
    const CO: usize,
    const K: usize,
    const IN: usize,
    const OUT: usize,
>(
    m: M,
    input: &[[f32; CI]],
    w: &[[f32; CO]],
    b: &[f32; CO],
    live: &[[u64; 2]; IN],
    out: &mut [[f32; CO]],
    oy: usize,
) {
    let flat = input.as_flattened();
    let span = K * CI;
    let mut acc = [*b; OUT];
    for ky in 0..K {
        let Some(wk) = w.get(ky * span..(ky + 1) * span) else {
            return;
        };
        let Some(parity) = live.get(2 * oy + ky) else {
            return;
        };
        let row = (2 * oy + ky) * IN;
        let patch: [&[f32]; OUT] = core::array::from_fn(|ox| {
            let start = (row + 2 * ox) * CI;
            flat.get(start..start + span).unwrap_or(&[])
        });
        if patch.iter().any(|s| s.len() != span) {
            return;
        }
        // Tap kx·CI + ci reads channel ci at columns of kx's parity; taps in ascending order,
        // as the dense sum would add them.
        let mut taps = (0..K).fold(0u64, |m, kx| m | parity[kx % 2] << (kx * CI));
        while taps != 0 {
            let t = taps.trailing_zeros() as usize;
            taps &= taps - 1;
            let Some(wr) = wk.get(t) else {
                return;
            };
            for (a, s) in acc.iter_mut().zip(&patch) {
                m.axpy(a, s.get(t).copied().unwrap_or(0.0), wr);
            }
        }
    }
    for (ox, a) in acc.iter().enumerate() {
        out[oy * OUT + ox] = a.map(relu);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::vec::Vec;

    /// Sparse non-negative activations as a ReLU leaves them, and weights of either sign.
    fn values(seed: u32, n: usize, zeros_in_16: u32) -> impl Iterator<Item = f32> {
        let mut s = seed.wrapping_mul(2_654_435_761) | 1;
        (0..n).map(move |_| {
            s ^= s << 13;
            s ^= s >> 17;
            s ^= s << 5;
            if s % 16 < zeros_in_16 {
                0.0
            } else {
                (s >> 8) as f32 / (1 << 24) as f32 - if zeros_in_16 > 0 { 0.0 } else { 0.5 }
            }
        })
    }

    /// The second layer with every tap taken against the same layer with the all-zero taps
    /// skipped: bit-identical, at every sparsity from dense to empty.
    #[test]
    fn skipping_zero_taps_changes_no_bit() {
        let mut w = [[0.0f32; C2]; T2];
        for (d, v) in w.as_flattened_mut().iter_mut().zip(values(1, T2 * C2, 0)) {
            *d = v;
        }
        let b: [f32; C2] = core::array::from_fn(|i| i as f32 * 0.01 - 0.08);
        for (seed, zeros) in (0..8).flat_map(|s| [0, 8, 14, 15, 16].map(|z| (s, z))) {
            let mut input = [[0.0f32; C1]; S1 * S1];
            for (d, v) in
                input
                    .as_flattened_mut()
                    .iter_mut()
                    .zip(values(seed + 2, S1 * S1 * C1, zeros))
            {
                *d = v;
            }
            let live: [[u64; 2]; S1] = core::array::from_fn(|y| live_channels::<C1, S1>(&input, y));
            let all = [[(1u64 << C1) - 1; 2]; S1];
            let (mut sparse, mut dense) = ([[0.0f32; C2]; S2 * S2], [[0.0f32; C2]; S2 * S2]);
            for oy in 0..S2 {
                conv_row::<Plain, C1, C2, 3, S1, S2>(Plain, &input, &w, &b, &live, &mut sparse, oy);
                conv_row::<Plain, C1, C2, 3, S1, S2>(Plain, &input, &w, &b, &all, &mut dense, oy);
            }
            let bits = |a: &[[f32; C2]]| {
                a.as_flattened()
                    .iter()
                    .map(|v| v.to_bits())
                    .collect::<Vec<_>>()
            };
            assert_eq!(bits(&sparse), bits(&dense), "seed {seed}, {zeros}/16 zeros");
        }
    }

    #[test]
    fn live_channels_see_each_parity_and_ignore_the_sign_of_zero() {
        let mut input = [[0.0f32; C1]; S1 * S1];
        input[3 * S1 + 4][2] = 0.5; // row 3, even column 4, channel 2
        input[3 * S1 + 7][5] = 1e-30; // odd column 7, channel 5
        input[3 * S1 + 9][1] = -0.0;
        assert_eq!(live_channels::<C1, S1>(&input, 3), [1 << 2, 1 << 5]);
        assert_eq!(live_channels::<C1, S1>(&input, 4), [0, 0]);
    }

    #[test]
    fn skipping_zero_inputs_of_the_dense_layer_changes_no_bit() {
        let rows: Vec<[f32; HIDDEN]> = values(5, C3 * HIDDEN, 0)
            .collect::<Vec<_>>()
            .chunks_exact(HIDDEN)
            .map(|c| c.try_into().unwrap())
            .collect();
        for zeros in [0, 5, 12, 16] {
            let pixel: [f32; C3] = values(6 + zeros, C3, zeros)
                .collect::<Vec<_>>()
                .try_into()
                .unwrap();
            let (mut sparse, mut dense) = ([0.25f32; HIDDEN], [0.25f32; HIDDEN]);
            add_live_rows::<Plain, C3>(Plain, &mut sparse, &rows, &pixel);
            for (w, &v) in rows.iter().zip(&pixel) {
                Plain.axpy(&mut dense, v, w);
            }
            assert_eq!(
                sparse.map(f32::to_bits),
                dense.map(f32::to_bits),
                "{zeros}/16 zeros"
            );
        }
    }

    #[test]
    fn even_bits_pack_every_other_bit() {
        assert_eq!(even_bits(0b0101), 0b11);
        assert_eq!(even_bits(0b1010), 0);
        assert_eq!(even_bits(1 << 46), 1 << 23);
        assert_eq!(even_bits(u64::MAX), (1 << S1) - 1);
    }
}
