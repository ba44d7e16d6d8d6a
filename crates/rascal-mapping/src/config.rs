//! Mapping parameters, declared once with unit, meaning and range.

use rascal_core::params;

params! {
    /// How sweeps become costmaps.
    pub struct MappingConfig {
        /// Cell size.
        resolution_m: f64 = 0.1, "m", 0.01, 5.0;
        /// Returns farther than this (horizontally) from the sensor are not mapped.
        max_range_m: f64 = 12.0, "m", 0.5, 200.0;
        /// Tallest step the rover drives over (its ground clearance): higher is lethal.
        /// (In a mission the navigator sets it from the robot model's clearance.)
        clearance_m: f64 = 0.15, "m", 0.01, 5.0;
        /// A step measured this close under the clearance is lethal too: a small rock's
        /// top is rarely hit and the plane under it rises over its foot, so its step
        /// reads low (a 0.18 m rock measured 0.13-0.14 m on mars, and the rover touched it).
        step_margin_m: f64 = 0.03, "m", 0.0, 1.0;
        /// Height of the robot's body origin (its pose) above the ground it stands on.
        /// (In a mission the navigator sets it from the robot's wheel radius.)
        base_height_m: f64 = 0.15, "m", -5.0, 5.0;
        /// Steepest slope it drives (tip-over is at 34 deg): steeper is lethal.
        max_slope_deg: f64 = 20.0, "deg", 1.0, 80.0;
        /// Plane-fit residual (RMS) at which roughness alone makes a cell cost 252.
        roughness_crit_m: f64 = 0.05, "m", 0.001, 1.0;
        /// A drop deeper than this over the gap where returns are missing is lethal.
        negative_depth_m: f64 = 0.15, "m", 0.01, 10.0;
        /// A stretch without ground returns at least this long, followed by lower ground, is a drop-off.
        dropoff_gap_m: f64 = 0.3, "m", 0.05, 10.0;
        /// Widest obstacle the ground filter removes (its largest opening window).
        ground_window_m: f64 = 1.7, "m", 0.1, 20.0;
        /// Height tolerance of the ground filter at its smallest window.
        ground_tolerance_m: f64 = 0.05, "m", 0.0, 1.0;
        /// Side of the window of the local plane fits (slope, roughness, ground height).
        plane_window_m: f64 = 0.5, "m", 0.1, 10.0;
        /// Trace every n-th ray of a scan to clear space it passed through.
        clear_ray_stride: u32 = 4, "rays", 1, 1000;
        /// Robot footprint: the inscribed radius (half the rover's width).
        inscribed_radius_m: f64 = 0.3, "m", 0.0, 10.0;
        /// Inflation reaches this far from a lethal cell (past the footprint's circumscribed radius).
        inflation_radius_m: f64 = 0.75, "m", 0.0, 50.0;
        /// Nav2's exponential decay of the inflated cost.
        cost_scaling_factor: f64 = 10.0, "1/m", 0.0, 1000.0;
        /// Global map: log-odds added by a sweep that saw an obstacle in a cell.
        hit_log_odds: f64 = 0.85, "-", 0.0, 10.0;
        /// ... and by a sweep that saw ground there or cleared it.
        miss_log_odds: f64 = -0.4, "-", -10.0, 0.0;
        /// Log-odds above which a global cell is lethal.
        lethal_log_odds: f64 = 0.6, "-", -10.0, 10.0;
        /// Global map: a ground cell whose fused height stands this much over a neighbour's,
        /// the ground running on from each no steeper than the slope limit, is a ledge's
        /// top (lethal). A ledge seen from its top and from its foot by different sweeps is
        /// ground to each of them. About the drop that tips the default rover sideways
        /// (its track by the tan of its tip roll); lower steps show as obstacles to a
        /// sweep from below, and two sweeps' heights on a crater's wall, each seen
        /// obliquely, disagree by nearly as much.
        ledge_step_m: f64 = 0.35, "m", 0.01, 10.0;
        /// ... looked for this near each sweep's sensor: there the heights carry little of
        /// the attitude's error, and there the rover drives next.
        ledge_reach_m: f64 = 4.0, "m", 0.0, 100.0;
        /// Log-odds bounds (so that evidence can be overturned).
        log_odds_limit: f64 = 3.5, "-", 0.1, 100.0;
    }
}
