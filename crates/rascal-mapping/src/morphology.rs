//! Grey-scale erosion and dilation with square windows, in O(1) per cell whatever the
//! window (van Herk 1992, Gil and Werman 1993), for the progressive morphological ground
//! filter. NaN cells (never observed) are ignored: they neither lower an erosion nor
//! raise a dilation, and stay NaN where the whole window is NaN.
//!
//! Both passes run down the rows with whole rows as vectors (the horizontal pass on the
//! transposed grid), so that the inner loops are contiguous min/max that vectorise.

/// Filters along the rows' direction (each column independently), in place in `grid`
/// (`rows x cols`, NaN already replaced by the neutral value).
fn vertical<const MAX: bool>(grid: &mut [f32], rows: usize, cols: usize, half: usize, scratch: &mut Scratch) {
    let w = 2 * half + 1;
    let padded = rows + 2 * half;
    let neutral = if MAX { f32::NEG_INFINITY } else { f32::INFINITY };
    let pick = |a: f32, b: f32| if MAX { a.max(b) } else { a.min(b) };
    let (prefix, suffix) = (&mut scratch.prefix, &mut scratch.suffix);
    prefix.clear();
    prefix.resize(padded * cols, neutral);
    suffix.clear();
    suffix.resize(padded * cols, neutral);
    let source = |i: usize| (i >= half && i < half + rows).then(|| &grid[(i - half) * cols..(i - half + 1) * cols]);
    for i in 0..padded {
        let (done, row) = prefix.split_at_mut(i * cols);
        let row = &mut row[..cols];
        match (source(i), i % w == 0) {
            (Some(src), true) => row.copy_from_slice(src),
            (Some(src), false) => {
                let prev = &done[(i - 1) * cols..];
                for j in 0..cols {
                    row[j] = pick(prev[j], src[j]);
                }
            }
            (None, true) => {}
            (None, false) => row.copy_from_slice(&done[(i - 1) * cols..i * cols]),
        }
    }
    for i in (0..padded).rev() {
        let (row, later) = suffix.split_at_mut((i + 1) * cols);
        let row = &mut row[i * cols..];
        let block_end = i % w == w - 1 || i == padded - 1;
        match (source(i), block_end) {
            (Some(src), true) => row.copy_from_slice(src),
            (Some(src), false) => {
                for j in 0..cols {
                    row[j] = pick(later[j], src[j]);
                }
            }
            (None, true) => {}
            (None, false) => row.copy_from_slice(&later[..cols]),
        }
    }
    for r in 0..rows {
        let (a, b) = (&suffix[r * cols..(r + 1) * cols], &prefix[(r + w - 1) * cols..(r + w) * cols]);
        let out = &mut grid[r * cols..(r + 1) * cols];
        for j in 0..cols {
            out[j] = pick(a[j], b[j]);
        }
    }
}

fn transpose(src: &[f32], rows: usize, cols: usize, dst: &mut Vec<f32>) {
    dst.clear();
    dst.resize(src.len(), 0.0);
    const B: usize = 32;
    for r0 in (0..rows).step_by(B) {
        for c0 in (0..cols).step_by(B) {
            for r in r0..(r0 + B).min(rows) {
                for c in c0..(c0 + B).min(cols) {
                    dst[c * rows + r] = src[r * cols + c];
                }
            }
        }
    }
}

/// Buffers reused between filters.
#[derive(Default)]
pub struct Scratch {
    prefix: Vec<f32>,
    suffix: Vec<f32>,
    transposed: Vec<f32>,
}

/// Erodes (`max = false`) or dilates a `rows x cols` grid with a `(2 half + 1)^2` window.
pub fn filter(grid: &[f32], rows: usize, cols: usize, half: usize, max: bool) -> Vec<f32> {
    filter_with(grid, rows, cols, half, max, &mut Scratch::default())
}

pub fn filter_with(grid: &[f32], rows: usize, cols: usize, half: usize, max: bool, scratch: &mut Scratch) -> Vec<f32> {
    let neutral = if max { f32::NEG_INFINITY } else { f32::INFINITY };
    let mut work: Vec<f32> = grid.iter().map(|&v| if v.is_nan() { neutral } else { v }).collect();
    let pass = if max { vertical::<true> } else { vertical::<false> };
    pass(&mut work, rows, cols, half, scratch);
    let mut t = std::mem::take(&mut scratch.transposed);
    transpose(&work, rows, cols, &mut t);
    pass(&mut t, cols, rows, half, scratch);
    transpose(&t, cols, rows, &mut work);
    scratch.transposed = t;
    for v in &mut work {
        if *v == neutral {
            *v = f32::NAN;
        }
    }
    work
}

/// Opening: erosion then dilation.
pub fn open(grid: &[f32], rows: usize, cols: usize, half: usize) -> Vec<f32> {
    let mut scratch = Scratch::default();
    let eroded = filter_with(grid, rows, cols, half, false, &mut scratch);
    filter_with(&eroded, rows, cols, half, true, &mut scratch)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brute(grid: &[f32], rows: usize, cols: usize, half: usize, max: bool) -> Vec<f32> {
        (0..rows * cols)
            .map(|i| {
                let (r, c) = ((i / cols) as i64, (i % cols) as i64);
                let mut best: Option<f32> = None;
                for dr in -(half as i64)..=half as i64 {
                    for dc in -(half as i64)..=half as i64 {
                        let (rr, cc) = (r + dr, c + dc);
                        if rr < 0 || cc < 0 || rr >= rows as i64 || cc >= cols as i64 {
                            continue;
                        }
                        let v = grid[rr as usize * cols + cc as usize];
                        if !v.is_nan() {
                            best = Some(best.map_or(v, |b| if max { b.max(v) } else { b.min(v) }));
                        }
                    }
                }
                best.unwrap_or(f32::NAN)
            })
            .collect()
    }

    #[test]
    fn equals_brute_force_with_holes() {
        for (rows, cols) in [(17, 23), (5, 40), (31, 3)] {
            let grid: Vec<f32> =
                (0..rows * cols).map(|i| if i % 7 == 3 { f32::NAN } else { ((i * 7919) % 101) as f32 }).collect();
            for half in [0, 1, 2, 4, 8, 12] {
                for max in [false, true] {
                    let a = filter(&grid, rows, cols, half, max);
                    let b = brute(&grid, rows, cols, half, max);
                    for (x, y) in a.iter().zip(&b) {
                        assert!(
                            x == y || (x.is_nan() && y.is_nan()),
                            "{rows}x{cols} half {half} max {max}: {x} vs {y}"
                        );
                    }
                }
            }
        }
    }
}
