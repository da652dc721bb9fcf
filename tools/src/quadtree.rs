//! Blocks of the planner lattice: square blocks of cells, each one node of the navigation
//! graph, as large as open water allows (`vnplv plan --coarsen`).
//!
//! A harbour's plan needs a node every lattice cell only where the shore is near: out at sea
//! a node every 0.002° multiplies Floyd–Warshall's cubic work and the table's quadratic size
//! for routes that are straight lines anyway. So the lattice is cut into aligned square blocks
//! whose side is a power of two, as large as `max_side`, and a block stays whole only where a
//! caller's test says its water is open (no land in or near it); elsewhere it is split down to
//! single cells. Neighbouring blocks then differ at most by a factor of two in side (the usual
//! 2:1 balance of a quadtree): a block has at most two neighbours along a side and one at each
//! corner, twelve in all, which keeps every node's neighbour list within the table's 4-bit
//! codes, and the sizes change gradually between the shore and the open sea.

/// A square block of lattice cells: columns `col .. col + side`, rows `row .. row + side`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Block {
    /// First column.
    pub col: usize,
    /// First row.
    pub row: usize,
    /// Cells a side, a power of two.
    pub side: usize,
}

impl Block {
    fn children(self) -> [Block; 4] {
        let h = self.side / 2;
        [(0, 0), (h, 0), (0, h), (h, h)].map(|(dc, dr)| Block {
            col: self.col + dc,
            row: self.row + dr,
            side: h,
        })
    }

    fn cells(self) -> impl Iterator<Item = (usize, usize)> {
        (self.row..self.row + self.side)
            .flat_map(move |r| (self.col..self.col + self.side).map(move |c| (c, r)))
    }

    /// The cells just outside the block, corners included, that lie in a `w × h` lattice.
    pub fn ring(self, w: usize, h: usize) -> impl Iterator<Item = (usize, usize)> {
        let (c0, r0) = (self.col as isize - 1, self.row as isize - 1);
        let (c1, r1) = (
            (self.col + self.side) as isize,
            (self.row + self.side) as isize,
        );
        (r0..=r1)
            .flat_map(move |r| (c0..=c1).map(move |c| (c, r)))
            .filter(move |&(c, r)| c == c0 || c == c1 || r == r0 || r == r1)
            .filter(move |&(c, r)| c >= 0 && r >= 0 && (c as usize) < w && (r as usize) < h)
            .map(|(c, r)| (c as usize, r as usize))
    }
}

/// The blocks of a `w × h` lattice, no side above `max_side` (rounded down to a power of
/// two), where `open(block)` says whether a block of more than one cell may stay whole; every
/// cell lies in exactly one block, and neighbouring blocks (touching at a side or a corner)
/// differ in side by at most a factor of two.
///
/// `open` must be monotone: a block that is open has open sub-blocks (a test over the block
/// and the cells around it is). With `max_side` 1 every cell is its own block.
///
/// ```
/// use vnplv_tools::quadtree::blocks;
/// // An 8 × 8 lattice, open everywhere but near its south-west corner.
/// let b = blocks(8, 8, 4, |blk| blk.col >= 2 || blk.row >= 2);
/// assert_eq!(b.iter().map(|b| b.side * b.side).sum::<usize>(), 64);
/// assert!(b.iter().any(|b| b.side == 4) && b.iter().any(|b| b.side == 1));
/// assert_eq!(blocks(5, 3, 1, |_| true).len(), 15);
/// ```
pub fn blocks(w: usize, h: usize, max_side: usize, open: impl Fn(Block) -> bool) -> Vec<Block> {
    let top = if max_side <= 1 {
        1
    } else {
        1 << max_side.ilog2()
    };
    let fits = |b: Block| b.col + b.side <= w && b.row + b.side <= h;
    let mut out = Vec::new();
    let mut stack: Vec<Block> = (0..h.div_ceil(top))
        .flat_map(|br| {
            (0..w.div_ceil(top)).map(move |bc| Block {
                col: bc * top,
                row: br * top,
                side: top,
            })
        })
        .rev()
        .collect();
    while let Some(b) = stack.pop() {
        if b.col >= w || b.row >= h {
            continue;
        }
        if b.side == 1 || (fits(b) && open(b)) {
            out.push(b);
        } else {
            stack.extend(b.children().into_iter().rev());
        }
    }
    balance(out, w, h)
}

/// Splits blocks until no two neighbours differ in side by more than a factor of two.
fn balance(mut blocks: Vec<Block>, w: usize, h: usize) -> Vec<Block> {
    let mut owner = vec![u32::MAX; w * h];
    let mut alive = vec![true; blocks.len()];
    for (i, b) in blocks.iter().enumerate() {
        for (c, r) in b.cells() {
            owner[r * w + c] = i as u32;
        }
    }
    let mut work: Vec<usize> = (0..blocks.len()).collect();
    while let Some(i) = work.pop() {
        if !alive[i] || blocks[i].side == 1 {
            continue;
        }
        let b = blocks[i];
        let ring: Vec<usize> = b
            .ring(w, h)
            .map(|(c, r)| owner[r * w + c] as usize)
            .collect();
        if !ring.iter().any(|&j| 2 * blocks[j].side < b.side) {
            continue;
        }
        alive[i] = false;
        for child in b.children() {
            let k = blocks.len();
            blocks.push(child);
            alive.push(true);
            for (c, r) in child.cells() {
                owner[r * w + c] = k as u32;
            }
            work.push(k);
        }
        // A neighbour twice this block's side now borders blocks a quarter of its own.
        work.extend(ring);
    }
    let mut out: Vec<Block> = blocks
        .into_iter()
        .zip(alive)
        .filter_map(|(b, a)| a.then_some(b))
        .collect();
    out.sort_by_key(|b| (b.row, b.col));
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Whether every cell of the lattice lies in exactly one block.
    fn tiles(b: &[Block], w: usize, h: usize) -> bool {
        let mut seen = vec![0u8; w * h];
        for blk in b {
            for (c, r) in blk.cells() {
                if c >= w || r >= h {
                    return false;
                }
                seen[r * w + c] += 1;
            }
        }
        seen.iter().all(|&k| k == 1)
    }

    #[test]
    fn blocks_tile_the_lattice_and_neighbours_stay_within_a_factor_of_two() {
        // A lattice with one land cell in an otherwise open sea, and an odd size: large
        // enough that the 2:1 balance (sides 1, 2, 4, 8 out from the land cell) leaves room
        // for blocks of 16 far from it.
        let (w, h) = (101, 83);
        let land = (20usize, 17usize);
        let open = |b: Block| {
            let near = |v: usize, lo: usize, side: usize| v + 2 >= lo && v < lo + side + 2;
            !(near(land.0, b.col, b.side) && near(land.1, b.row, b.side))
        };
        let b = blocks(w, h, 16, open);
        assert!(tiles(&b, w, h));
        let mut owner = vec![0usize; w * h];
        for (i, blk) in b.iter().enumerate() {
            for (c, r) in blk.cells() {
                owner[r * w + c] = i;
            }
        }
        for blk in &b {
            for (c, r) in blk.ring(w, h) {
                let other = b[owner[r * w + c]];
                assert!(other.side * 2 >= blk.side && blk.side * 2 >= other.side);
            }
            let degree = {
                let mut n: Vec<usize> = blk.ring(w, h).map(|(c, r)| owner[r * w + c]).collect();
                n.sort_unstable();
                n.dedup();
                n.len()
            };
            assert!(degree <= 12, "{blk:?} has {degree} neighbours");
        }
        assert!(b.iter().any(|blk| blk.side == 16));
        assert!(b.len() < w * h / 4, "{} blocks", b.len());
        // The land cell's block is a single cell.
        assert!(b.contains(&Block {
            col: land.0,
            row: land.1,
            side: 1
        }));
    }

    #[test]
    fn a_side_of_one_is_the_uniform_lattice() {
        let b = blocks(7, 4, 1, |_| true);
        assert_eq!(b.len(), 28);
        assert_eq!((b[0].col, b[0].row, b[1].col), (0, 0, 1));
        assert!(tiles(&b, 7, 4));
    }
}
