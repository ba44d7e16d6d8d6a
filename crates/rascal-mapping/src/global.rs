//! The global map: sweeps fused into one persistent grid in the world frame as the robot
//! moves (the paper's "pose information may be integrated with the map to create a global
//! map"). Each cell keeps the log-odds that it is lethal: a sweep that saw an obstacle
//! there adds `hit_log_odds`, one that saw ground or cleared it adds `miss_log_odds`,
//! within `+-log_odds_limit`. A cell is lethal when the latest sweep that saw it found it
//! lethal, or when its log-odds exceed `lethal_log_odds`. So one spurious return lasts
//! until the next sweep that sees ground there, a rock seen many times survives one sweep
//! that misreads it, and an obstacle passed earlier stays until something shows it gone. The
//! terrain cost and ground height of the latest sweep that saw ground are kept; sweeps
//! are registered vertically on the ground they share with the map (the pose has no z).
//! Each sweep sees ground on either side of a ledge only from one side of it (from the
//! top the face is hidden, from the foot the top), so the ledge shows in the fused
//! heights alone: a ground cell near the sweep's sensor (`ledge_reach_m`) that stands
//! more than `ledge_step_m` over a neighbour, the ground running on from each of the
//! two no steeper than the slope limit, is the ledge's top, and lethal.
//! After each sweep only the window it touched is re-inflated.

use crate::MappingError;
use crate::config::MappingConfig;
use crate::inflate::{Inflation, Scratch};
use crate::sweep::Sweep;
use crate::terrain::{self, CellClass, Terrain};
use rascal_core::costmap::cost;
use rascal_core::{Cell, Costmap, GridGeometry};

/// Shared ground cells needed to register a sweep vertically.
const MIN_SHARED_GROUND: usize = 30;

/// What one sweep changed.
#[derive(Clone)]
pub struct Update {
    /// The sweep's terrain over its window.
    pub terrain: Terrain,
    /// The window's first row and column in the global grid.
    pub row0: usize,
    pub col0: usize,
    /// Height added to the sweep to register it on the map [m].
    pub z_offset_m: f64,
    /// Ground cells the registration used.
    pub shared_ground: usize,
}

pub struct GlobalMap {
    pub geometry: GridGeometry,
    pub config: MappingConfig,
    inflation: Inflation,
    log_odds: Vec<f32>,
    /// The latest sweep that saw the cell found it lethal.
    last_lethal: Vec<bool>,
    /// The class of the latest lethal observation (what kind of hazard it is).
    lethal_class: Vec<CellClass>,
    terrain_cost: Vec<u8>,
    ground_z: Vec<f32>,
    /// Sweeps whose returns landed in the cell.
    observations: Vec<u16>,
    /// The cell is a ledge's top in the fused heights (`mark_ledges`).
    ledge: Vec<bool>,
    base: Vec<u8>,
    inflated: Vec<u8>,
    scratch: Scratch,
    pub sweeps: u64,
}

impl GlobalMap {
    /// # Errors
    /// [`MappingError::Invalid`] when the geometry's resolution differs from the config's.
    pub fn new(geometry: GridGeometry, config: MappingConfig) -> Result<Self, MappingError> {
        if (geometry.resolution_m - config.resolution_m).abs() > 1e-12 {
            return Err(MappingError::Invalid {
                what: "resolution_m",
                problem: format!("grid has {} m cells, config {}", geometry.resolution_m, config.resolution_m),
            });
        }
        let len = geometry.len();
        let inflation = Inflation::new(
            config.resolution_m,
            config.inscribed_radius_m,
            config.inflation_radius_m,
            config.cost_scaling_factor,
        );
        Ok(Self {
            geometry,
            config,
            inflation,
            log_odds: vec![0.0; len],
            last_lethal: vec![false; len],
            lethal_class: vec![CellClass::Obstacle; len],
            terrain_cost: vec![cost::UNKNOWN; len],
            ground_z: vec![f32::NAN; len],
            observations: vec![0; len],
            ledge: vec![false; len],
            base: vec![cost::UNKNOWN; len],
            inflated: vec![cost::UNKNOWN; len],
            scratch: Scratch::default(),
            sweeps: 0,
        })
    }

    /// The inflated costmap (what the planner uses).
    pub fn costmap(&self) -> &[u8] {
        &self.inflated
    }

    /// The costmap before inflation.
    pub fn base(&self) -> &[u8] {
        &self.base
    }

    pub fn ground_z(&self) -> &[f32] {
        &self.ground_z
    }

    pub fn log_odds(&self) -> &[f32] {
        &self.log_odds
    }

    /// Each cell's class as the map holds it: its hazard's class where lethal, ground
    /// where it has a terrain cost, unknown otherwise.
    pub fn classes(&self) -> Vec<CellClass> {
        (0..self.base.len())
            .map(|i| match self.base[i] {
                cost::LETHAL => self.lethal_class[i],
                cost::UNKNOWN => CellClass::Unknown,
                _ => CellClass::Ground,
            })
            .collect()
    }

    pub fn observations(&self) -> &[u16] {
        &self.observations
    }

    /// Cells found to be a ledge's top in the fused heights (see `mark_ledges`).
    pub fn ledges(&self) -> &[bool] {
        &self.ledge
    }

    /// The window of the grid a sweep covers: its points and sensor positions plus a cell.
    fn window(&self, sweep: &Sweep) -> Option<(usize, usize, usize, usize)> {
        let g = &self.geometry;
        let (mut x0, mut y0, mut x1, mut y1) = (f64::INFINITY, f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
        let xy = sweep.points.iter().map(|p| (f64::from(p[0]), f64::from(p[1])));
        for (x, y) in xy.chain(sweep.origins.iter().map(|o| (o[0], o[1]))) {
            (x0, y0, x1, y1) = (x0.min(x), y0.min(y), x1.max(x), y1.max(y));
        }
        if !x0.is_finite() {
            return None;
        }
        let to_col = |x: f64| ((x - g.origin.0) / g.resolution_m).floor();
        let to_row = |y: f64| ((y - g.origin.1) / g.resolution_m).floor();
        let c0 = (to_col(x0) - 1.0).max(0.0) as usize;
        let r0 = (to_row(y0) - 1.0).max(0.0) as usize;
        let c1 = ((to_col(x1) + 2.0).max(0.0) as usize).min(g.cols);
        let r1 = ((to_row(y1) + 2.0).max(0.0) as usize).min(g.rows);
        (c1 > c0 && r1 > r0).then_some((r0, r1, c0, c1))
    }

    /// Fuses one sweep and re-inflates what it changed. `None` when the sweep lies
    /// entirely outside the grid.
    pub fn integrate(&mut self, sweep: &Sweep) -> Option<Update> {
        let (r0, r1, c0, c1) = self.window(sweep)?;
        let g = self.geometry;
        let res = g.resolution_m;
        let local = GridGeometry {
            rows: r1 - r0,
            cols: c1 - c0,
            resolution_m: res,
            origin: (g.origin.0 + c0 as f64 * res, g.origin.1 + r0 as f64 * res),
        };
        let t = terrain::build(sweep, local, &self.config);
        // Vertical registration on shared ground.
        let mut diffs: Vec<f32> = Vec::new();
        for lr in 0..local.rows {
            for lc in 0..local.cols {
                let (li, gi) = (lr * local.cols + lc, (r0 + lr) * g.cols + c0 + lc);
                if t.class[li] == CellClass::Ground && t.ground_z[li].is_finite() && self.ground_z[gi].is_finite() {
                    diffs.push(self.ground_z[gi] - t.ground_z[li]);
                }
            }
        }
        let offset = if diffs.len() >= MIN_SHARED_GROUND {
            let mid = diffs.len() / 2;
            *diffs.select_nth_unstable_by(mid, f32::total_cmp).1
        } else {
            0.0
        };
        let c = &self.config;
        let (hit, miss, limit, lethal) =
            (c.hit_log_odds as f32, c.miss_log_odds as f32, c.log_odds_limit as f32, c.lethal_log_odds as f32);
        for lr in 0..local.rows {
            for lc in 0..local.cols {
                let (li, gi) = (lr * local.cols + lc, (r0 + lr) * g.cols + c0 + lc);
                let class = t.class[li];
                let seen = class != CellClass::Unknown;
                if t.hits[li] > 0 {
                    self.observations[gi] = self.observations[gi].saturating_add(1);
                }
                if seen {
                    self.last_lethal[gi] = class.is_lethal();
                    if class.is_lethal() {
                        self.lethal_class[gi] = class;
                    }
                    self.log_odds[gi] =
                        (self.log_odds[gi] + if class.is_lethal() { hit } else { miss }).clamp(-limit, limit);
                    if !class.is_lethal() {
                        self.terrain_cost[gi] = t.cost[li];
                        if t.ground_z[li].is_finite() {
                            self.ground_z[gi] = t.ground_z[li] + offset;
                        }
                    }
                } else if t.cleared[li] {
                    self.last_lethal[gi] = false;
                    self.log_odds[gi] = (self.log_odds[gi] + miss).clamp(-limit, limit);
                }
                if !seen && t.assumed[li] != cost::UNKNOWN && self.terrain_cost[gi] == cost::UNKNOWN {
                    // The blind zone, where nothing was ever seen: assumed, not observed.
                    self.terrain_cost[gi] = t.assumed[li];
                }
                self.base[gi] = self.base_of(gi, lethal);
            }
        }
        self.mark_ledges(sweep, (r0, r1, c0, c1), lethal);
        let r = self.inflation.radius_cells();
        let rows = (r0.saturating_sub(r), (r1 + r).min(g.rows));
        let cols = (c0.saturating_sub(r), (c1 + r).min(g.cols));
        self.inflation.inflate_window(&self.base, g.cols, rows, cols, &mut self.inflated, &mut self.scratch);
        self.sweeps += 1;
        Some(Update { terrain: t, row0: r0, col0: c0, z_offset_m: f64::from(offset), shared_ground: diffs.len() })
    }

    /// A cell's cost before inflation: lethal when the latest sweep says so (safety
    /// first), when the evidence says so (one sweep seeing ground does not erase a rock
    /// seen many times) or at a ledge; its terrain's cost otherwise.
    fn base_of(&self, gi: usize, lethal_log_odds: f32) -> u8 {
        if self.last_lethal[gi] || self.log_odds[gi] > lethal_log_odds || self.ledge[gi] {
            cost::LETHAL
        } else {
            self.terrain_cost[gi]
        }
    }

    /// Ledges in the fused heights within `ledge_reach_m` of the sweep's sensor (inside
    /// the sweep's window, and a cell round it): found anew there, kept elsewhere.
    fn mark_ledges(&mut self, sweep: &Sweep, (r0, r1, c0, c1): (usize, usize, usize, usize), lethal: f32) {
        let g = self.geometry;
        let reach = self.config.ledge_reach_m;
        if sweep.origins.is_empty() || reach <= 0.0 {
            return;
        }
        let n = sweep.origins.len() as f64;
        let sx = sweep.origins.iter().map(|o| o[0]).sum::<f64>() / n;
        let sy = sweep.origins.iter().map(|o| o[1]).sum::<f64>() / n;
        let step = self.config.ledge_step_m as f32;
        // Either side of the step, ground no steeper than the slope limit: a step between
        // two traversable runs of ground, not two sweeps' heights disagreeing on a steep
        // slope (a crater's wall seen obliquely). (The heights are planes fitted over
        // plane_window_m: smooth from cell to cell.)
        let rise_per_cell = (self.config.max_slope_deg.to_radians().tan() * g.resolution_m) as f32;
        let (straight, diagonal) = (rise_per_cell, rise_per_cell * std::f32::consts::SQRT_2);
        // The window and a cell round it, cut to the reach's square (cells beyond it are
        // skipped below anyway).
        let reach_cells = (reach / g.resolution_m).ceil() as usize + 1;
        let row_of = |y: f64| ((y - g.origin.1) / g.resolution_m).floor().max(0.0) as usize;
        let col_of = |x: f64| ((x - g.origin.0) / g.resolution_m).floor().max(0.0) as usize;
        let (sr, sc) = (row_of(sy), col_of(sx));
        let (r0, r1) =
            (r0.saturating_sub(1).max(sr.saturating_sub(reach_cells)), (r1 + 1).min(g.rows).min(sr + reach_cells + 1));
        let (c0, c1) =
            (c0.saturating_sub(1).max(sc.saturating_sub(reach_cells)), (c1 + 1).min(g.cols).min(sc + reach_cells + 1));
        for r in r0..r1 {
            let y = g.origin.1 + (r as f64 + 0.5) * g.resolution_m;
            for c in c0..c1 {
                let x = g.origin.0 + (c as f64 + 0.5) * g.resolution_m;
                if (x - sx).hypot(y - sy) > reach {
                    continue;
                }
                let gi = r * g.cols + c;
                let z = self.ground_z[gi];
                let mut ledge = false;
                if z.is_finite() {
                    'neighbours: for dr in -1i64..=1 {
                        for dc in -1i64..=1 {
                            let (nr, nc) = (r as i64 + dr, c as i64 + dc);
                            if (dr, dc) == (0, 0) || !g.contains(nr, nc) {
                                continue;
                            }
                            // A step down to the neighbour, the ground running on from both
                            // (the cell beyond the neighbour, the one opposite it) within
                            // the slope limit: the edge of higher ground, not a lone raised
                            // cell. (NaN compares false: a cell never seen as ground makes
                            // no ledge.)
                            let (or, oc) = (r as i64 - dr, c as i64 - dc);
                            let (fr, fc) = (nr + dr, nc + dc);
                            let at = |r: i64, c: i64| self.ground_z[r as usize * g.cols + c as usize];
                            let rise = if dr != 0 && dc != 0 { diagonal } else { straight };
                            if z - at(nr, nc) > step
                                && g.contains(or, oc)
                                && g.contains(fr, fc)
                                && (at(or, oc) - z).abs() <= rise
                                && (at(fr, fc) - at(nr, nc)).abs() <= rise
                            {
                                ledge = true;
                                break 'neighbours;
                            }
                        }
                    }
                }
                if ledge != self.ledge[gi] {
                    self.ledge[gi] = ledge;
                    if ledge && !self.last_lethal[gi] {
                        self.lethal_class[gi] = CellClass::Negative;
                    }
                    self.base[gi] = self.base_of(gi, lethal);
                }
            }
        }
    }

    /// A square window of the inflated map centred on (x, y), `size_m` across: the
    /// planner's local costmap. Cells outside the global grid are unknown.
    pub fn local_costmap(&self, x: f64, y: f64, size_m: f64) -> Costmap {
        let g = &self.geometry;
        let n = (size_m / g.resolution_m).round().max(1.0) as usize;
        let col0 = ((x - g.origin.0) / g.resolution_m).floor() as i64 - n as i64 / 2;
        let row0 = ((y - g.origin.1) / g.resolution_m).floor() as i64 - n as i64 / 2;
        let geometry = GridGeometry {
            rows: n,
            cols: n,
            resolution_m: g.resolution_m,
            origin: (g.origin.0 + col0 as f64 * g.resolution_m, g.origin.1 + row0 as f64 * g.resolution_m),
        };
        let mut out = Costmap::filled(geometry, cost::UNKNOWN);
        for r in 0..n {
            for c in 0..n {
                let (gr, gc) = (row0 + r as i64, col0 + c as i64);
                if g.contains(gr, gc) {
                    out.set(Cell::new(r, c), self.inflated[gr as usize * g.cols + gc as usize]);
                }
            }
        }
        out
    }

    /// Inflates a single sweep's terrain on its own (the paper's local map, figure 7).
    pub fn inflate_terrain(&self, terrain: &Terrain) -> Vec<u8> {
        self.inflation.inflate(&terrain.cost, terrain.geometry.cols)
    }
}
