//! Inflation by the footprint, as Nav2's inflation layer computes it
//! (`inflation_layer.hpp`, computeCost): a cell at distance `d` from the nearest lethal
//! cell costs 254 at `d = 0`, 253 within the inscribed radius, then
//! `252 * exp(-cost_scaling_factor * (d - inscribed_radius))` (truncated) out to the
//! inflation radius; the result is the maximum with the cell's own cost, and an unknown
//! cell (255) is only overwritten by 253 or 254.
//!
//! Distances are exact Euclidean distances between cell centres from a linear-time
//! distance transform: the distance to the nearest obstacle along each column (two
//! sweeps over whole rows, which vectorise), then along each row the lower envelope of
//! parabolas of Felzenszwalb and Huttenlocher (2012), the method Nav2 adopted too. Only
//! parabolas of columns with an obstacle within the inflation radius enter the envelope,
//! so open rows cost almost nothing.

use rascal_core::costmap::cost;

/// Inflation parameters in cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Inflation {
    /// Cost by squared distance in cells, for every squared distance within the radius.
    by_d2: Vec<u8>,
    /// Inflation radius in cells (squared distances beyond `by_d2.len()` cost 0).
    radius_cells: usize,
}

impl Inflation {
    /// # Panics
    /// Never for finite inputs; radii are clamped at 0.
    pub fn new(resolution_m: f64, inscribed_radius_m: f64, inflation_radius_m: f64, cost_scaling_factor: f64) -> Self {
        let radius = (inflation_radius_m.max(0.0) / resolution_m).floor() as usize;
        let max_d2 = ((inflation_radius_m.max(0.0) / resolution_m).powi(2) + 1e-6).floor() as usize;
        // Radii compared with a nanometre of slack, so that 3 cells of 0.1 m are 0.3 m.
        let slack = 1e-9;
        let by_d2 = (0..=max_d2)
            .map(|d2| {
                let d = (d2 as f64).sqrt() * resolution_m;
                if d2 == 0 {
                    cost::LETHAL
                } else if d <= inscribed_radius_m + slack {
                    cost::INSCRIBED
                } else if d <= inflation_radius_m + slack {
                    let factor = (-cost_scaling_factor * (d - inscribed_radius_m)).exp();
                    (f64::from(cost::INSCRIBED - 1) * factor) as u8
                } else {
                    cost::FREE
                }
            })
            .collect();
        Self { by_d2, radius_cells: radius }
    }

    pub fn radius_cells(&self) -> usize {
        self.radius_cells
    }

    /// Inflates rows `rows.0..rows.1` and columns `cols.0..cols.1` of `base` (a grid with
    /// `width` columns) into `out`, reading obstacles from the window grown by the radius.
    /// Outside the window `out` is untouched.
    pub fn inflate_window(
        &self,
        base: &[u8],
        width: usize,
        rows: (usize, usize),
        cols: (usize, usize),
        out: &mut [u8],
        scratch: &mut Scratch,
    ) {
        let height = base.len() / width.max(1);
        let r = self.radius_cells;
        let (r0, r1) = (rows.0.saturating_sub(r), (rows.1 + r).min(height));
        let (c0, c1) = (cols.0.saturating_sub(r), (cols.1 + r).min(width));
        let (h, w) = (r1 - r0, c1 - c0);
        if h == 0 || w == 0 {
            return;
        }
        // Column pass: vertical distance to the nearest lethal cell, capped (it only
        // matters up to the radius).
        let cap = (r + 1).min(u16::MAX as usize - 1) as u16;
        let v = &mut scratch.vertical;
        v.clear();
        v.resize(h * w, cap);
        for i in 0..h {
            let src = &base[(r0 + i) * width + c0..(r0 + i) * width + c1];
            let (above, row) = v.split_at_mut(i * w);
            let row = &mut row[..w];
            let prev = if i > 0 { Some(&above[(i - 1) * w..i * w]) } else { None };
            for j in 0..w {
                row[j] = if src[j] == cost::LETHAL { 0 } else { prev.map_or(cap, |p| p[j].saturating_add(1).min(cap)) };
            }
        }
        for i in (0..h.saturating_sub(1)).rev() {
            let (row, below) = v.split_at_mut((i + 1) * w);
            let row = &mut row[i * w..];
            for j in 0..w {
                row[j] = row[j].min(below[j].saturating_add(1));
            }
        }
        // Row pass: lower envelope of the parabolas (q - j)^2 + v_j^2 of the columns whose
        // obstacle lies within the radius.
        let max_d2 = self.by_d2.len() - 1;
        let (sites, bounds) = (&mut scratch.sites, &mut scratch.bounds);
        for i in (rows.0 - r0)..(rows.1 - r0) {
            let vrow = &v[i * w..(i + 1) * w];
            sites.clear();
            bounds.clear();
            for (j, &vj) in vrow.iter().enumerate() {
                if usize::from(vj) > r {
                    continue;
                }
                let fj = f64::from(vj) * f64::from(vj);
                let qj = j as f64;
                while let Some(&(qk, fk)) = sites.last() {
                    // Where parabola j starts to lie below parabola k.
                    let s = ((fj + qj * qj) - (fk + qk * qk)) / (2.0 * (qj - qk));
                    if s <= *bounds.last().unwrap_or(&f64::NEG_INFINITY) {
                        sites.pop();
                        bounds.pop();
                    } else {
                        bounds.push(s);
                        break;
                    }
                }
                if sites.is_empty() {
                    bounds.clear();
                }
                sites.push((qj, fj));
            }
            let row_out = &mut out[(r0 + i) * width..(r0 + i + 1) * width];
            let row_base = &base[(r0 + i) * width..(r0 + i + 1) * width];
            let mut k = 0;
            for q in (cols.0 - c0)..(cols.1 - c0) {
                let own = row_base[c0 + q];
                let mut inflated = cost::FREE;
                if !sites.is_empty() {
                    let qf = q as f64;
                    while k < bounds.len() && bounds[k] < qf {
                        k += 1;
                    }
                    let (qk, fk) = sites[k];
                    let d2 = (qf - qk) * (qf - qk) + fk;
                    if d2 <= max_d2 as f64 {
                        inflated = self.by_d2[d2 as usize];
                    }
                }
                row_out[c0 + q] = combine(own, inflated);
            }
        }
    }

    /// Inflates a whole grid.
    pub fn inflate(&self, base: &[u8], width: usize) -> Vec<u8> {
        let mut out = base.to_vec();
        let height = base.len() / width.max(1);
        self.inflate_window(base, width, (0, height), (0, width), &mut out, &mut Scratch::default());
        out
    }
}

/// Nav2's rule: the higher cost wins, and unknown yields only to the footprint's 253/254.
#[inline]
fn combine(own: u8, inflated: u8) -> u8 {
    if own == cost::UNKNOWN {
        if inflated >= cost::INSCRIBED { inflated } else { cost::UNKNOWN }
    } else {
        own.max(inflated)
    }
}

/// Buffers reused between calls.
#[derive(Debug, Default, Clone)]
pub struct Scratch {
    vertical: Vec<u16>,
    sites: Vec<(f64, f64)>,
    bounds: Vec<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Brute force over every lethal cell.
    fn reference(base: &[u8], width: usize, inflation: &Inflation) -> Vec<u8> {
        let height = base.len() / width;
        let lethal: Vec<(i64, i64)> = (0..base.len())
            .filter(|&i| base[i] == cost::LETHAL)
            .map(|i| ((i / width) as i64, (i % width) as i64))
            .collect();
        (0..base.len())
            .map(|i| {
                let (r, c) = ((i / width) as i64, (i % width) as i64);
                let d2 = lethal.iter().map(|&(a, b)| (a - r).pow(2) + (b - c).pow(2)).min();
                let inflated = d2.map_or(0, |d2| inflation.by_d2.get(d2 as usize).copied().unwrap_or(0));
                let _ = height;
                combine(base[i], inflated)
            })
            .collect()
    }

    #[test]
    fn equals_brute_force_on_random_grids_and_windows() {
        let inflation = Inflation::new(0.1, 0.3, 0.75, 10.0);
        let mut seed = 12345u64;
        let mut next = || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed
        };
        for _ in 0..20 {
            let (h, w) = (20 + (next() % 30) as usize, 20 + (next() % 40) as usize);
            let base: Vec<u8> = (0..h * w)
                .map(|_| match next() % 100 {
                    0..=2 => cost::LETHAL,
                    3..=10 => cost::UNKNOWN,
                    k => (k % 50) as u8,
                })
                .collect();
            assert_eq!(inflation.inflate(&base, w), reference(&base, w, &inflation));
            // A window: inside it equals the full inflation, outside it is untouched.
            let full = inflation.inflate(&base, w);
            let mut out = base.clone();
            let (rows, cols) = ((3, h - 5), (7, w - 2));
            inflation.inflate_window(&base, w, rows, cols, &mut out, &mut Scratch::default());
            for i in 0..h * w {
                let (r, c) = (i / w, i % w);
                let inside = (rows.0..rows.1).contains(&r) && (cols.0..cols.1).contains(&c);
                assert_eq!(out[i], if inside { full[i] } else { base[i] }, "cell ({r}, {c})");
            }
        }
    }

    #[test]
    fn nav2_values_around_one_obstacle() {
        let inflation = Inflation::new(0.1, 0.3, 0.75, 10.0);
        let w = 21;
        let mut base = vec![0u8; w * w];
        base[10 * w + 10] = cost::LETHAL;
        let out = inflation.inflate(&base, w);
        assert_eq!(out[10 * w + 10], 254);
        assert_eq!(out[10 * w + 13], 253); // 0.3 m: inscribed
        assert_eq!(out[10 * w + 14], (252.0 * (-10.0f64 * 0.1).exp()) as u8); // 0.4 m
        assert_eq!(out[10 * w + 18], 0); // 0.8 m: beyond the radius
    }
}
