//! The driver: TOPP-RA on the grid, resample, verify every sample against the limits, and
//! refine the grid (then shrink the limits) until the samples respect them.

use crate::error::{Error, Result};
use crate::grid::Grid;
use crate::options::{JointLimits, TimingOptions};
use crate::sample::{flag_midpoints, sample};
use crate::spline::Spline;
use crate::toppra::{solve, Scratch};
use crate::trajectory::Trajectory;

/// Relative tolerance on the limits at the output samples: every returned sample has
/// `|qd_j| ≤ (1 + LIMIT_TOLERANCE) v_j` and `|qdd_j| ≤ (1 + LIMIT_TOLERANCE) a_j` for the
/// scaled limits `v_j`, `a_j`. A trajectory that cannot be brought within it is an
/// [`Error::LimitsNotMet`], never returned.
pub const LIMIT_TOLERANCE: f64 = 0.01;

/// Samples over `1 + REFINE_ABOVE` make the driver refine (or shrink) and try again; a
/// result between that and `1 + LIMIT_TOLERANCE` is kept only if no later round does better.
const REFINE_ABOVE: f64 = 0.5 * LIMIT_TOLERANCE;

/// Rounds that split the grid intervals holding an offending sample in two.
const REFINE_ROUNDS: usize = 4;

/// Further rounds that scale down the offending joints' limits.
const SHRINK_ROUNDS: usize = 4;

/// Times `spline` under `lim`; `waypoint_times` has one entry per waypoint the spline was
/// built from.
pub(crate) fn time_spline(
    spline: Spline,
    lim: &JointLimits,
    opts: &TimingOptions,
) -> Result<Trajectory> {
    let inputs = spline.input_knot().len();
    if spline.segments() == 0 {
        return Ok(Trajectory::at_rest(spline.point(0), inputs));
    }
    let mut grid = Grid::new(
        &spline,
        opts.gridpoints_per_segment,
        opts.min_gridpoints,
        opts.max_grid_step,
    );
    let mut vel = lim.vel.clone();
    let mut acc = lim.acc.clone();
    let mut scratch = Scratch::default();
    let mut fallback = None;
    let mut last = None;
    for round in 0..REFINE_ROUNDS + SHRINK_ROUNDS {
        let profile = solve(&spline, &grid, &vel, &acc, &mut scratch)?;
        let (samples, mut check) = sample(
            &spline,
            &grid,
            &profile,
            &lim.vel,
            &lim.acc,
            opts.sample_period,
            REFINE_ABOVE,
        )?;
        if check.worst <= 1.0 + REFINE_ABOVE {
            return Ok(finish(spline, grid, profile, samples));
        }
        if !check.worst.is_finite() {
            // A NaN or infinite sample: nothing to refine towards.
            last = Some(check);
            break;
        }
        let keep = check.worst <= 1.0 + LIMIT_TOLERANCE && fallback.is_none();
        let kept_grid = if keep { Some(grid.clone()) } else { None };
        if round < REFINE_ROUNDS {
            flag_midpoints(
                &spline,
                &grid,
                &profile,
                &lim.vel,
                &lim.acc,
                REFINE_ABOVE,
                &mut check.bad,
            );
            grid.refine(&check.bad, 2);
        } else {
            let target = 1.0 - 0.5 * REFINE_ABOVE;
            for j in 0..spline.dof() {
                if check.vel_ratio[j] > 1.0 + REFINE_ABOVE {
                    vel[j] *= target / check.vel_ratio[j];
                }
                if check.acc_ratio[j] > 1.0 + REFINE_ABOVE {
                    acc[j] *= target / check.acc_ratio[j];
                }
            }
        }
        if let Some(g) = kept_grid {
            fallback = Some((g, profile, samples));
        }
        last = Some(check);
    }
    if let Some((grid, profile, samples)) = fallback {
        return Ok(finish(spline, grid, profile, samples));
    }
    let check = last.expect("at least one round ran");
    Err(Error::LimitsNotMet {
        kind: check.kind,
        joint: check.joint,
        ratio: check.worst,
    })
}

fn finish(
    spline: Spline,
    grid: Grid,
    profile: crate::toppra::Profile,
    mut samples: crate::sample::Samples,
) -> Trajectory {
    // The spline meets its end knots only to rounding; put the end samples on them
    // exactly, so that consecutive trajectories of one motion join exactly.
    let (dof, n) = (spline.dof(), samples.t.len());
    if n > 0 {
        let last = spline.input_knot().last().copied().unwrap_or(0);
        samples.q[..dof].copy_from_slice(spline.point(0));
        samples.q[(n - 1) * dof..].copy_from_slice(spline.point(last));
    }
    let times = spline
        .input_knot()
        .iter()
        .map(|&k| profile.t[grid.knot_index[k]])
        .collect();
    Trajectory::new(spline, grid, profile, samples, times)
}
