//! The world: terrain, rocks (obstacles and coloured targets) and craters, generated
//! from a scenario and a seed.

use crate::config::WorldConfig;
use crate::terrain::{Heightmap, fractal_noise, splitmix};
use rand::{Rng, SeedableRng};
use rand_pcg::Pcg64Mcg;
use rascal_core::params::ParamError;

/// Draws for a place outside the start's clear circle before world generation gives up
/// (a clear circle that leaves a tenth of the world free needs about ten).
const PLACE_ATTEMPTS: usize = 100_000;

/// Rock colours: grey obstacles and the competition's target colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum RockColour {
    Grey,
    Red,
    Orange,
    Yellow,
    Green,
    Blue,
    Purple,
}

impl RockColour {
    pub const TARGETS: [RockColour; 6] = [
        RockColour::Red,
        RockColour::Orange,
        RockColour::Yellow,
        RockColour::Green,
        RockColour::Blue,
        RockColour::Purple,
    ];

    pub fn name(self) -> &'static str {
        match self {
            RockColour::Grey => "grey",
            RockColour::Red => "red",
            RockColour::Orange => "orange",
            RockColour::Yellow => "yellow",
            RockColour::Green => "green",
            RockColour::Blue => "blue",
            RockColour::Purple => "purple",
        }
    }

    /// Albedo as linear-ish RGB in [0, 1] (painted rocks, as teams used).
    pub fn rgb(self) -> [f64; 3] {
        match self {
            RockColour::Grey => [0.42, 0.40, 0.38],
            RockColour::Red => [0.85, 0.08, 0.07],
            RockColour::Orange => [0.95, 0.45, 0.05],
            RockColour::Yellow => [0.95, 0.85, 0.10],
            RockColour::Green => [0.10, 0.70, 0.15],
            RockColour::Blue => [0.08, 0.25, 0.85],
            RockColour::Purple => [0.50, 0.12, 0.70],
        }
    }
}

/// A rock: a sphere partly buried in the ground.
#[derive(Debug, Clone, PartialEq)]
pub struct Rock {
    pub id: usize,
    /// Sphere centre [m].
    pub centre: [f64; 3],
    pub radius_m: f64,
    /// Height of its top above the ground under it [m].
    pub height_m: f64,
    pub colour: RockColour,
    /// Points for collecting it (0 for obstacles).
    pub points: u32,
    /// Still in the world (targets are removed when collected).
    pub present: bool,
}

impl Rock {
    pub fn is_target(&self) -> bool {
        self.colour != RockColour::Grey
    }
}

/// A crater: a bowl with a raised rim.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crater {
    pub centre: (f64, f64),
    pub radius_m: f64,
    pub depth_m: f64,
    pub rim_m: f64,
}

impl Crater {
    /// Height change at distance `r` from the centre [m].
    pub fn profile(&self, r: f64) -> f64 {
        let big_r = self.radius_m;
        if r < big_r {
            self.depth_m * ((r / big_r).powi(2) - 1.0) + self.rim_m
        } else {
            self.rim_m * (-((r - big_r) / (0.35 * big_r)).powi(2)).exp()
        }
    }
}

/// How much of a rock's radius sits above its centre's ground height.
const ROCK_EXPOSED: f64 = 0.3;
/// Cell size of the rock lookup grid [m].
const ROCK_CELL_M: f64 = 2.0;

/// The simulated world.
#[derive(Debug, Clone)]
pub struct World {
    pub terrain: Heightmap,
    pub rocks: Vec<Rock>,
    pub craters: Vec<Crater>,
    /// Rock lookup: for each ROCK_CELL_M cell, the rocks overlapping it.
    grid: Vec<Vec<u32>>,
    grid_cols: usize,
    grid_rows: usize,
    /// Largest rock radius [m].
    pub max_rock_radius: f64,
    /// Highest rock top [m]: a climbing ray above it can hit no rock.
    pub max_rock_top: f64,
}

impl World {
    /// Builds the world for a scenario and seed (the same inputs give the same world).
    ///
    /// # Errors
    /// [`ParamError::Invalid`] naming `world.start_clear_m` when a rock or crater finds no
    /// place outside the start's clear circle in `PLACE_ATTEMPTS` draws (a clear circle
    /// as large as the world).
    pub fn generate(config: &WorldConfig, seed: u64) -> Result<Self, ParamError> {
        let mut rng = Pcg64Mcg::seed_from_u64(splitmix(seed ^ 0x57_4F52_4C44)); // "WORLD"
        let half = config.size_m / 2.0;
        let start = (config.start_x_m, config.start_y_m);
        let clear = config.start_clear_m;
        let place = |rng: &mut Pcg64Mcg, margin: f64| -> Result<(f64, f64), ParamError> {
            for _ in 0..PLACE_ATTEMPTS {
                let p = (rng.random_range(-half..half), rng.random_range(-half..half));
                if (p.0 - start.0).hypot(p.1 - start.1) > clear + margin {
                    return Ok(p);
                }
            }
            Err(ParamError::Invalid {
                key: "world.start_clear_m".into(),
                reason: format!(
                    "{clear} m kept clear round the start leaves no room, {margin:.2} m past it, \
                     for a rock or crater in a {} m world ({PLACE_ATTEMPTS} draws)",
                    config.size_m
                ),
            })
        };
        let moon = config.kind == "moon";
        let craters: Vec<Crater> = (0..config.craters)
            .map(|_| -> Result<Crater, ParamError> {
                // The moon's craters follow a steep size distribution: many small, few large.
                let u: f64 = rng.random();
                let d = if moon {
                    config.crater_min_m * (config.crater_max_m / config.crater_min_m).powf(u * u)
                } else {
                    config.crater_min_m + u * (config.crater_max_m - config.crater_min_m)
                };
                let radius_m = d / 2.0;
                let depth_m = config.crater_depth_ratio * d;
                let centre = place(&mut rng, radius_m * 1.4)?;
                Ok(Crater { centre, radius_m, depth_m, rim_m: if moon { 0.3 * depth_m } else { 0.15 * depth_m } })
            })
            .collect::<Result<_, _>>()?;
        let terrain_seed = rng.random::<u64>();
        let dune_angle: f64 = rng.random_range(0.0..std::f64::consts::PI);
        let ramps: Vec<(f64, f64, f64)> = if config.kind == "mars" {
            (0..3)
                .map(|_| {
                    let (x, y) = place(&mut rng, 4.0)?;
                    Ok((x, y, rng.random_range(0.0..std::f64::consts::TAU)))
                })
                .collect::<Result<_, ParamError>>()?
        } else {
            vec![]
        };
        let relief = config.relief_m;
        let kind = config.kind.clone();
        let height = |x: f64, y: f64| {
            let mut z = match kind.as_str() {
                // Dunes across the wind, ridges, and a few ramps.
                "mars" => {
                    let along = x * dune_angle.cos() + y * dune_angle.sin();
                    let warp = 3.0 * fractal_noise(terrain_seed, x, y, 25.0, 2);
                    let dunes = 0.5 * relief * (std::f64::consts::TAU * (along + warp) / 9.0).sin();
                    let ridges = relief * (1.0 - fractal_noise(terrain_seed ^ 1, x, y, 30.0, 3).abs() * 2.0).max(0.0);
                    let mut ramp_z = 0.0f64;
                    for &(rx, ry, a) in &ramps {
                        let (u, v) =
                            ((x - rx) * a.cos() + (y - ry) * a.sin(), -(x - rx) * a.sin() + (y - ry) * a.cos());
                        if (0.0..4.0).contains(&u) && v.abs() < 1.5 {
                            ramp_z = ramp_z.max(0.15 * u); // 8.5 degrees up to 0.6 m
                        }
                    }
                    dunes + ridges + ramp_z
                }
                "moon" => 0.5 * relief * fractal_noise(terrain_seed, x, y, 30.0, 4),
                _ => relief * fractal_noise(terrain_seed, x, y, 20.0, 4),
            };
            for c in &craters {
                let r = (x - c.centre.0).hypot(y - c.centre.1);
                if r < 2.5 * c.radius_m {
                    z += c.profile(r);
                }
            }
            z
        };
        let cells = (config.size_m / config.resolution_m).round() as usize;
        let terrain = Heightmap::from_fn((-half, -half), config.resolution_m, cells, cells, height);

        let mut rocks = Vec::with_capacity(config.rocks + config.targets);
        let log_span = (config.rock_max_m / config.rock_min_m).ln();
        for _ in 0..config.rocks {
            // Log-uniform diameters: many pebbles, a few boulders.
            let d = config.rock_min_m * (log_span * rng.random::<f64>()).exp();
            let (x, y) = place(&mut rng, d)?;
            rocks.push(make_rock(&terrain, rocks.len(), x, y, d / 2.0, RockColour::Grey, 0));
        }
        for _ in 0..config.targets {
            let d = rng.random_range(config.target_min_m..=config.target_max_m);
            let colour = RockColour::TARGETS[rng.random_range(0..6)];
            let points = match colour {
                RockColour::Red => config.points_red,
                RockColour::Orange => config.points_orange,
                RockColour::Yellow => config.points_yellow,
                RockColour::Green => config.points_green,
                RockColour::Blue => config.points_blue,
                _ => config.points_purple,
            };
            let (x, y) = place(&mut rng, 0.5)?;
            rocks.push(make_rock(&terrain, rocks.len(), x, y, d / 2.0, colour, points));
        }
        Ok(Self::assemble(terrain, rocks, craters))
    }

    /// A world from given parts (analytic test scenes use this).
    pub fn assemble(terrain: Heightmap, rocks: Vec<Rock>, craters: Vec<Crater>) -> Self {
        let grid_cols = ((terrain.cols as f64 * terrain.resolution_m) / ROCK_CELL_M).ceil() as usize + 1;
        let grid_rows = ((terrain.rows as f64 * terrain.resolution_m) / ROCK_CELL_M).ceil() as usize + 1;
        let mut world = Self {
            terrain,
            max_rock_radius: rocks.iter().map(|r| r.radius_m).fold(0.0, f64::max),
            max_rock_top: rocks.iter().map(|r| r.centre[2] + r.radius_m).fold(f64::NEG_INFINITY, f64::max),
            rocks,
            craters,
            grid: vec![Vec::new(); grid_cols * grid_rows],
            grid_cols,
            grid_rows,
        };
        for (i, rock) in world.rocks.iter().enumerate() {
            let (c0, r0) = world.grid_cell(rock.centre[0] - rock.radius_m, rock.centre[1] - rock.radius_m);
            let (c1, r1) = world.grid_cell(rock.centre[0] + rock.radius_m, rock.centre[1] + rock.radius_m);
            for r in r0..=r1 {
                for c in c0..=c1 {
                    world.grid[r * grid_cols + c].push(i as u32);
                }
            }
        }
        world
    }

    fn grid_cell(&self, x: f64, y: f64) -> (usize, usize) {
        let c = ((x - self.terrain.origin.0) / ROCK_CELL_M).floor().clamp(0.0, (self.grid_cols - 1) as f64) as usize;
        let r = ((y - self.terrain.origin.1) / ROCK_CELL_M).floor().clamp(0.0, (self.grid_rows - 1) as f64) as usize;
        (c, r)
    }

    /// Rocks (present ones) whose spheres may reach within `radius` of (x, y).
    pub fn rocks_near(&self, x: f64, y: f64, radius: f64) -> impl Iterator<Item = &Rock> {
        let (c0, r0) = self.grid_cell(x - radius, y - radius);
        let (c1, r1) = self.grid_cell(x + radius, y + radius);
        let mut seen = Vec::new();
        for r in r0..=r1 {
            for c in c0..=c1 {
                for &i in &self.grid[r * self.grid_cols + c] {
                    if !seen.contains(&i) {
                        seen.push(i);
                    }
                }
            }
        }
        seen.into_iter().map(move |i| &self.rocks[i as usize]).filter(|r| r.present)
    }

    /// Indices of the rocks listed in the lookup cell holding (x, y).
    #[inline]
    pub fn rocks_in_cell(&self, col: usize, row: usize) -> &[u32] {
        &self.grid[row * self.grid_cols + col]
    }

    pub fn rock_grid(&self) -> (f64, usize, usize) {
        (ROCK_CELL_M, self.grid_cols, self.grid_rows)
    }

    /// Removes a target rock (collected); returns its points.
    pub fn collect(&mut self, id: usize) -> Option<u32> {
        let rock = self.rocks.get_mut(id)?;
        if !rock.present || !rock.is_target() {
            return None;
        }
        rock.present = false;
        Some(rock.points)
    }
}

/// A rock of radius `r` resting at (x, y).
pub fn make_rock(terrain: &Heightmap, id: usize, x: f64, y: f64, r: f64, colour: RockColour, points: u32) -> Rock {
    // The centre sits ROCK_EXPOSED * r above the ground: the top stands (1 + ROCK_EXPOSED) r up.
    let ground = terrain.height(x, y);
    Rock {
        id,
        centre: [x, y, ground + ROCK_EXPOSED * r],
        radius_m: r,
        height_m: r * (1.0 + ROCK_EXPOSED),
        colour,
        points,
        present: true,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_world_other_seed_other_world() {
        let config = WorldConfig { size_m: 30.0, ..Default::default() };
        let a = World::generate(&config, 5).unwrap();
        let b = World::generate(&config, 5).unwrap();
        let c = World::generate(&config, 6).unwrap();
        assert_eq!(a.terrain, b.terrain);
        assert_eq!(a.rocks, b.rocks);
        assert_ne!(a.rocks, c.rocks);
        assert_eq!(a.rocks.len(), config.rocks + config.targets);
        // The start is clear.
        assert!(a.rocks.iter().all(|r| r.centre[0].hypot(r.centre[1]) > config.start_clear_m));
    }

    #[test]
    fn craters_are_holes_with_rims() {
        let c = Crater { centre: (0.0, 0.0), radius_m: 5.0, depth_m: 1.5, rim_m: 0.3 };
        assert!((c.profile(0.0) + 1.2).abs() < 1e-12);
        assert!((c.profile(5.0) - 0.3).abs() < 1e-12);
        assert!(c.profile(20.0).abs() < 1e-3);
    }

    #[test]
    fn every_kind_builds() {
        for kind in ["rockyard", "mars", "moon"] {
            let config =
                WorldConfig { kind: kind.into(), size_m: 20.0, craters: 10, crater_min_m: 1.0, ..Default::default() };
            let w = World::generate(&config, 1).unwrap();
            assert!(w.terrain.z.iter().all(|z| z.is_finite()));
            assert!(w.terrain.max_slope.is_finite());
        }
    }
}
