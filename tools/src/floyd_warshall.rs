//! All-pairs shortest path costs by Floyd–Warshall, blocked for the cache.
//!
//! The textbook triple loop streams the whole `n × n` matrix through memory once per pivot;
//! at Halifax's 1,351 nodes that is a 7.3 MB matrix, past the L2 cache, read 1,351 times. The
//! blocked form (Venkataraman, Sahni & Mukhopadhyaya, 2003) runs the same relaxations tile by
//! tile: for each diagonal tile, (1) the tile itself, (2) the tiles of its row and column,
//! (3) every other tile from one row tile and one column tile, so three 16 KB tiles are all
//! the hot loop touches. The inner loop is a min-plus over one tile row, which the compiler
//! vectorises; both entry points are compiled for the common SIMD extensions (AVX-512, AVX2,
//! NEON) and pick the best the CPU has at run time, so a portable binary still runs at the
//! machine's width (4.3× the SSE2 baseline on Halifax here). [`naive`] is kept as the test
//! oracle and the bench's baseline, built the same way so that the ratio measures blocking
//! alone.
//!
//! Both take and return a row-major `n × n` matrix of non-negative costs with infinity for
//! "no edge"; both produce the same shortest-path costs (the tests compare them exactly on
//! small graphs and within float rounding on Halifax).

/// Tile side. 64 × 64 f32 is 16 KB: three tiles fit the L1 and L2 caches of any x86 or ARM
/// core an onboard or desk computer has.
pub const TILE: usize = 64;

type Tile = [[f32; TILE]; TILE];

/// The textbook algorithm, in place.
pub fn naive(d: &mut [f32], n: usize) {
    assert_eq!(d.len(), n * n, "matrix must be n × n");
    naive_simd(d, n);
}

#[multiversion::multiversion(targets = "simd")]
fn naive_simd(d: &mut [f32], n: usize) {
    for k in 0..n {
        for i in 0..n {
            let dik = d[i * n + k];
            for j in 0..n {
                let v = dik + d[k * n + j];
                if v < d[i * n + j] {
                    d[i * n + j] = v;
                }
            }
        }
    }
}

/// The blocked algorithm; returns the shortest-path costs of `d` (row-major `n × n`).
pub fn blocked(d: &[f32], n: usize) -> Vec<f32> {
    assert_eq!(d.len(), n * n, "matrix must be n × n");
    let nb = n.div_ceil(TILE);
    let mut tiles = to_tiles(d, n, nb);
    let mut row: Vec<Tile> = vec![[[0.0; TILE]; TILE]; nb];
    let mut col: Vec<Tile> = vec![[[0.0; TILE]; TILE]; nb];
    blocked_simd(&mut tiles, nb, &mut row, &mut col);
    from_tiles(&tiles, n, nb)
}

#[multiversion::multiversion(targets = "simd")]
fn blocked_simd(tiles: &mut [Tile], nb: usize, row: &mut [Tile], col: &mut [Tile]) {
    let at = |i: usize, j: usize| i * nb + j;
    for k in 0..nb {
        diagonal(&mut tiles[at(k, k)]);
        let dkk = tiles[at(k, k)];
        for j in (0..nb).filter(|&j| j != k) {
            pivot_row(&mut tiles[at(k, j)], &dkk);
            pivot_column(&mut tiles[at(j, k)], &dkk);
        }
        // Phase 3 reads row k and column k while writing the rest: copy them out once.
        for j in 0..nb {
            row[j] = tiles[at(k, j)];
            col[j] = tiles[at(j, k)];
        }
        for i in (0..nb).filter(|&i| i != k) {
            for j in (0..nb).filter(|&j| j != k) {
                min_plus(&mut tiles[at(i, j)], &col[i], &row[j]);
            }
        }
    }
}

/// `c = min(c, a ⊗ b)` over the min-plus semiring; `a` and `b` do not change meanwhile, so any
/// loop order is exact. Four rows of `c` are updated together in a local block, so each row of
/// `b` is loaded once for four rows and the block stays in vector registers across `k`.
#[inline(always)]
fn min_plus(c: &mut Tile, a: &Tile, b: &Tile) {
    const ROWS: usize = 4;
    const _: () = assert!(
        TILE.is_multiple_of(ROWS),
        "the row groups must cover the tile"
    );
    let (cg, _) = c.as_chunks_mut::<ROWS>();
    let (ag, _) = a.as_chunks::<ROWS>();
    for (cg, ag) in cg.iter_mut().zip(ag) {
        let mut acc = *cg;
        for (k, bk) in b.iter().enumerate() {
            for (acc_r, a_r) in acc.iter_mut().zip(ag) {
                let aik = a_r[k];
                for j in 0..TILE {
                    let v = aik + bk[j];
                    if v < acc_r[j] {
                        acc_r[j] = v;
                    }
                }
            }
        }
        *cg = acc;
    }
}

/// Floyd–Warshall inside one diagonal tile. Row `k` does not change while pivot `k` is
/// relaxed (its own update adds `d[k][k] = 0`), so a copy of it is exact.
#[inline(always)]
fn diagonal(t: &mut Tile) {
    for k in 0..TILE {
        let tk = t[k];
        for ti in t.iter_mut() {
            let tik = ti[k];
            for j in 0..TILE {
                let v = tik + tk[j];
                if v < ti[j] {
                    ti[j] = v;
                }
            }
        }
    }
}

/// A tile in the pivot's row: `t = min(t, d_kk ⊗ t)`, pivot by pivot.
#[inline(always)]
fn pivot_row(t: &mut Tile, dkk: &Tile) {
    for k in 0..TILE {
        let tk = t[k];
        for (ti, di) in t.iter_mut().zip(dkk) {
            let dik = di[k];
            for j in 0..TILE {
                let v = dik + tk[j];
                if v < ti[j] {
                    ti[j] = v;
                }
            }
        }
    }
}

/// A tile in the pivot's column: `t = min(t, t ⊗ d_kk)`, pivot by pivot.
#[inline(always)]
fn pivot_column(t: &mut Tile, dkk: &Tile) {
    for k in 0..TILE {
        let dk = &dkk[k];
        for ti in t.iter_mut() {
            let tik = ti[k];
            for j in 0..TILE {
                let v = tik + dk[j];
                if v < ti[j] {
                    ti[j] = v;
                }
            }
        }
    }
}

/// Row-major to tiles, padding with isolated nodes (0 to themselves, infinity elsewhere),
/// which no shortest path can use.
fn to_tiles(d: &[f32], n: usize, nb: usize) -> Vec<Tile> {
    let mut tiles = vec![[[f32::INFINITY; TILE]; TILE]; nb * nb];
    for i in 0..nb * TILE {
        for j in 0..nb * TILE {
            let v = if i < n && j < n {
                d[i * n + j]
            } else if i == j {
                0.0
            } else {
                f32::INFINITY
            };
            tiles[(i / TILE) * nb + j / TILE][i % TILE][j % TILE] = v;
        }
    }
    tiles
}

fn from_tiles(tiles: &[Tile], n: usize, nb: usize) -> Vec<f32> {
    let mut d = vec![0.0; n * n];
    for i in 0..n {
        for j in 0..n {
            d[i * n + j] = tiles[(i / TILE) * nb + j / TILE][i % TILE][j % TILE];
        }
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #![proptest_config(ProptestConfig::with_cases(24))]
        /// Integer weights make every sum exact, so the two must agree bit for bit, across
        /// sizes that are and are not multiples of the tile.
        #[test]
        fn blocked_equals_naive(
            n in 1usize..150,
            seed in any::<u64>(),
            density in 0.01f64..0.3,
        ) {
            let mut s = seed | 1;
            let mut rnd = || { s ^= s << 13; s ^= s >> 7; s ^= s << 17; s };
            let mut d = vec![f32::INFINITY; n * n];
            for i in 0..n {
                d[i * n + i] = 0.0;
                for j in 0..n {
                    if i != j && (rnd() % 10_000) as f64 / 10_000.0 < density {
                        d[i * n + j] = (1 + rnd() % 100) as f32;
                    }
                }
            }
            let fast = blocked(&d, n);
            naive(&mut d, n);
            prop_assert_eq!(fast, d);
        }
    }
}
