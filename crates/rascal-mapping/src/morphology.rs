//! Grey-scale erosion and dilation with square windows, in O(1) per cell whatever the
//! window (van Herk 1992, Gil and Werman 1993), for the progressive morphological ground
//! filter. NaN cells (never observed) are ignored: they neither lower an erosion nor
//! raise a dilation, and stay NaN where the whole window is NaN.

/// 1-D min (or max) over a centred window of `2 * half + 1` along `line`, into `out`.
fn line_filter(line: &[f32], half: usize, out: &mut [f32], prefix: &mut Vec<f32>, suffix: &mut Vec<f32>, max: bool) {
    let n = line.len();
    let w = 2 * half + 1;
    let neutral = if max { f32::NEG_INFINITY } else { f32::INFINITY };
    let pick = |a: f32, b: f32| if max { a.max(b) } else { a.min(b) };
    // Padded by `half` neutral values on both sides, in blocks of w.
    let padded = n + 2 * half;
    let at = |i: usize| if i < half || i >= half + n { neutral } else { clean(line[i - half], neutral) };
    prefix.clear();
    suffix.clear();
    prefix.resize(padded, neutral);
    suffix.resize(padded, neutral);
    for i in 0..padded {
        prefix[i] = if i % w == 0 { at(i) } else { pick(prefix[i - 1], at(i)) };
    }
    for i in (0..padded).rev() {
        suffix[i] = if i % w == w - 1 || i == padded - 1 { at(i) } else { pick(suffix[i + 1], at(i)) };
    }
    for (j, o) in out.iter_mut().enumerate() {
        // Window [j, j + w - 1] in padded coordinates.
        let v = pick(suffix[j], prefix[j + w - 1]);
        *o = if v == neutral { f32::NAN } else { v };
    }
}

#[inline]
fn clean(v: f32, neutral: f32) -> f32 {
    if v.is_nan() { neutral } else { v }
}

/// Erodes (`max = false`) or dilates a `rows x cols` grid with a `(2 half + 1)^2` window.
pub fn filter(grid: &[f32], rows: usize, cols: usize, half: usize, max: bool) -> Vec<f32> {
    let mut tmp = vec![f32::NAN; grid.len()];
    let (mut prefix, mut suffix) = (Vec::new(), Vec::new());
    for r in 0..rows {
        line_filter(
            &grid[r * cols..(r + 1) * cols],
            half,
            &mut tmp[r * cols..(r + 1) * cols],
            &mut prefix,
            &mut suffix,
            max,
        );
    }
    let mut out = vec![f32::NAN; grid.len()];
    let (mut column, mut result) = (vec![0f32; rows], vec![0f32; rows]);
    for c in 0..cols {
        for r in 0..rows {
            column[r] = tmp[r * cols + c];
        }
        line_filter(&column, half, &mut result, &mut prefix, &mut suffix, max);
        for r in 0..rows {
            out[r * cols + c] = result[r];
        }
    }
    out
}

/// Opening: erosion then dilation.
pub fn open(grid: &[f32], rows: usize, cols: usize, half: usize) -> Vec<f32> {
    let eroded = filter(grid, rows, cols, half, false);
    filter(&eroded, rows, cols, half, true)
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
        let (rows, cols) = (17, 23);
        let grid: Vec<f32> =
            (0..rows * cols).map(|i| if i % 7 == 3 { f32::NAN } else { ((i * 7919) % 101) as f32 }).collect();
        for half in [0, 1, 2, 4, 8, 12] {
            for max in [false, true] {
                let a = filter(&grid, rows, cols, half, max);
                let b = brute(&grid, rows, cols, half, max);
                for (x, y) in a.iter().zip(&b) {
                    assert!(x == y || (x.is_nan() && y.is_nan()), "half {half} max {max}: {x} vs {y}");
                }
            }
        }
    }
}
