//! The multistart: input checks, subsampling, initial frames and states, the
//! screening of every start on a subsample and the refinement of the best.

use nalgebra::{Matrix3, Point3, Rotation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use rayon::prelude::*;

use super::lm::{Lin, LmOut, Problem};
use super::model::State;
use super::terms::{SCREEN_PROBES, SILHOUETTE_PROBES};
use super::{Fit, FitOptions, FitRequest, FitStats, Fits};
use crate::error::{invalid, Error, Result};
use crate::points::principal_axes;
use crate::superquadric::Superquadric;

fn check_points(points: &[Point3<f64>]) -> Result<()> {
    if points.is_empty() {
        return Err(Error::EmptyCloud);
    }
    if points.len() < 11 {
        return Err(Error::TooFewPoints {
            got: points.len(),
            needed: 11,
        });
    }
    if let Some(p) = points
        .iter()
        .find(|p| !p.coords.iter().all(|v| v.is_finite()))
    {
        return Err(invalid(
            "points",
            format!("non-finite point {p:?} (drop them first, e.g. with cloud::segment)"),
        ));
    }
    Ok(())
}

/// The initial frame: columns are candidate axes (first = preferred z).
fn initial_frames(points: &[Point3<f64>], opts: &FitOptions) -> Result<Vec<Matrix3<f64>>> {
    let (_, axes, _) = principal_axes(points)?;
    // base: (x, y, z) right-handed with z the preferred "up"/thin axis
    let base = if let Some(pl) = &opts.table {
        let up = pl.normal.into_inner();
        // horizontal principal direction
        let helper = if up.x.abs() < 0.9 {
            Vector3::x()
        } else {
            Vector3::y()
        };
        let u = up.cross(&helper).normalize();
        let v = up.cross(&u);
        let n = points.len() as f64;
        let m = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
        let (mut suu, mut suv, mut svv) = (0.0, 0.0, 0.0);
        for p in points {
            let d = p.coords - m;
            let (a, b) = (d.dot(&u), d.dot(&v));
            suu += a * a;
            suv += a * b;
            svv += b * b;
        }
        let ang = 0.5 * (2.0 * suv).atan2(suu - svv);
        let x = u * ang.cos() + v * ang.sin();
        let y = up.cross(&x);
        Matrix3::from_columns(&[x, y, up])
    } else {
        // largest spread as x, then y, smallest as z
        axes
    };
    // A near-equal pair of spreads leaves the rotation within that pair's plane
    // undetermined (a square seen at 45° looks like a diamond to LM): add bases
    // rotated by 45° within each such pair.
    let n = points.len() as f64;
    let mean = points.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / n;
    // Which diagonal `x + y` is depends on the axes' signs, which the eigen
    // decomposition (or the table's helper axis) leaves to the input's frame: sign
    // them by the points' third moment, so that a rigid motion of the input moves
    // the starts with it.
    let skewed = |v: Vector3<f64>| {
        let m3: f64 = points
            .iter()
            .map(|p| (p.coords - mean).dot(&v).powi(3))
            .sum();
        if m3 < 0.0 {
            -v
        } else {
            v
        }
    };
    let x = skewed(base.column(0).into_owned());
    let y = skewed(base.column(1).into_owned());
    let base = if opts.table.is_some() {
        // z is the table's normal: keep it, and the frame right-handed
        let z = base.column(2).into_owned();
        Matrix3::from_columns(&[x, z.cross(&x), z])
    } else {
        Matrix3::from_columns(&[x, y, x.cross(&y)])
    };
    let spread = |v: &Vector3<f64>| {
        points
            .iter()
            .map(|p| (p.coords - mean).dot(v).powi(2))
            .sum::<f64>()
    };
    let cols = [
        base.column(0).into_owned(),
        base.column(1).into_owned(),
        base.column(2).into_owned(),
    ];
    let sp = cols.map(|c| spread(&c));
    let mut bases = vec![base];
    let h = std::f64::consts::FRAC_1_SQRT_2;
    for (i, j) in [(0usize, 1usize), (1, 2), (2, 0)] {
        if sp[i].max(sp[j]) < 1.5 * sp[i].min(sp[j]) {
            let mut c = cols;
            c[i] = (cols[i] + cols[j]) * h;
            c[j] = (cols[j] - cols[i]) * h;
            bases.push(Matrix3::from_columns(&c));
        }
    }
    let mut frames = Vec::new();
    for b in bases {
        let (x, y, z) = (
            b.column(0).into_owned(),
            b.column(1).into_owned(),
            b.column(2).into_owned(),
        );
        frames.push(b);
        if opts.starts.axis_orders {
            // z ← x and z ← y (cyclic permutations keep right-handedness)
            frames.push(Matrix3::from_columns(&[y, z, x]));
            frames.push(Matrix3::from_columns(&[z, x, y]));
        }
    }
    Ok(frames)
}

fn initial_state(
    points: &[Point3<f64>],
    frame: &Matrix3<f64>,
    eps: [f64; 2],
    opts: &FitOptions,
) -> State {
    let mut lo = Vector3::repeat(f64::MAX);
    let mut hi = Vector3::repeat(f64::MIN);
    for p in points {
        let l = frame.transpose() * p.coords;
        lo = lo.inf(&l);
        hi = hi.sup(&l);
    }
    if let Some(pl) = &opts.table {
        // extend down to the table along the frame axis most aligned with up
        let up_local = frame.transpose() * pl.normal.into_inner();
        let k = up_local.iamax();
        // table height in local coordinate k: points p with n·p = offset
        let table_k = pl.offset * up_local[k].signum();
        if up_local[k] > 0.0 {
            lo[k] = lo[k].min(table_k);
        } else {
            hi[k] = hi[k].max(table_k);
        }
    }
    let center_local = (lo + hi) * 0.5;
    let half = ((hi - lo) * 0.5).map(|v| v.max(opts.min_size));
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(*frame));
    State {
        rot,
        t: frame * center_local,
        ln_s: half.map(f64::ln),
        e: eps,
    }
}

fn subsample(points: &[Point3<f64>], n: usize, seed: u64) -> Vec<Point3<f64>> {
    if n == 0 || points.len() <= n {
        return points.to_vec();
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut idx: Vec<u32> = (0..points.len() as u32).collect();
    for i in 0..n {
        let j = rng.random_range(i..idx.len());
        idx.swap(i, j);
    }
    idx[..n].iter().map(|&i| points[i as usize]).collect()
}

/// A point set prepared for refinement: its fitted subsample and the size bounds.
struct Prepared {
    used: Vec<Point3<f64>>,
    ln_min: f64,
    ln_max: f64,
}

fn prepare(points: &[Point3<f64>], opts: &FitOptions) -> Result<Prepared> {
    check_points(points)?;
    let used = subsample(points, opts.max_points, opts.seed);
    // twice the farthest point from the centroid bounds the diameter, and unlike
    // the box of the input's axes it does not change with the input's frame
    let c = crate::points::centroid(&used);
    let radius = used.iter().map(|p| (p - c).norm()).fold(0.0, f64::max);
    let diameter = (2.0 * radius).max(opts.min_size);
    Ok(Prepared {
        used,
        ln_min: opts.min_size.ln(),
        ln_max: (2.0 * diameter).ln(),
    })
}

/// Screens the starts of `points`, refines the best on `points` (and on the
/// request's second set).
pub(super) fn fit_sets(points: &[Point3<f64>], request: &FitRequest<'_>) -> Result<Fits> {
    let opts = request.options;
    let view = request.view;
    if !(opts.min_size > 0.0 && opts.min_size.is_finite()) {
        return Err(invalid("min_size", "must be finite and > 0"));
    }
    if opts.starts.epsilon.is_empty() {
        return Err(invalid("starts.epsilon", "needs at least one start"));
    }
    let main = prepare(points, opts)?;
    let second = request.second.map(|o| prepare(o, opts)).transpose()?;
    let frames = initial_frames(&main.used, opts)?;
    let screen_pts = subsample(&main.used, opts.starts.screen_points, opts.seed ^ 0x5eed);
    let screen = Problem {
        points: &screen_pts,
        probes: &SCREEN_PROBES,
        opts,
        view,
        ln_min: main.ln_min,
        ln_max: main.ln_max,
        support: false,
    };
    let mut starts = Vec::new();
    for f in &frames {
        for &e in &opts.starts.epsilon {
            starts.push(initial_state(&main.used, f, e, opts));
        }
    }
    let n_starts = starts.len();
    let tau2 = opts.inlier_distance.powi(2).max(1e-300);
    let pen = |st: &State| view.map_or(0.0, |v| v.violation(&st.sq()));
    let run_screen = |s: &State| {
        let n = screen.points.len();
        let mut bufs = [Lin::with_capacity(n), Lin::with_capacity(n)];
        let out = screen.lm(*s, opts.starts.screen_iters, &mut bufs);
        (screen.score(&out.state) / tau2, out)
    };
    let screened: Vec<(f64, LmOut)> = if opts.parallel {
        starts.par_iter().map(run_screen).collect()
    } else {
        starts.iter().map(run_screen).collect()
    };
    let screen_iters: usize = screened.iter().map(|s| s.1.iters).sum();
    let n_ref = opts.starts.refine.clamp(1, screened.len());
    let screened = lowest_ranks(screened, n_ref, |o| pen(&o.state));
    let refine = |set: &Prepared, iterations: usize| -> Result<Fit> {
        let full = Problem {
            points: &set.used,
            probes: &SILHOUETTE_PROBES,
            opts,
            view,
            ln_min: set.ln_min,
            ln_max: set.ln_max,
            support: true,
        };
        let run_full = |s: &(f64, LmOut)| {
            let n = full.points.len();
            let mut bufs = [Lin::with_capacity(n), Lin::with_capacity(n)];
            let out = full.lm(s.1.state, opts.max_iters, &mut bufs);
            (full.score(&out.state) / tau2, out)
        };
        let refined: Vec<(f64, LmOut)> = if opts.parallel {
            screened.par_iter().map(run_full).collect()
        } else {
            screened.iter().map(run_full).collect()
        };
        let iterations = iterations + refined.iter().map(|s| s.1.iters).sum::<usize>();
        let finite: Vec<(f64, LmOut)> = refined.into_iter().filter(|s| s.0.is_finite()).collect();
        let best = lowest_ranks(finite, 1, |o| pen(&o.state))
            .into_iter()
            .find(|s| s.0.is_finite())
            .ok_or_else(|| Error::FitFailed("no start converged to a finite solution".into()))?;
        let sq = best.1.state.sq();
        let stats = stats_of(&sq, &set.used, opts, iterations, n_starts);
        Ok(Fit {
            superquadric: sq,
            stats,
        })
    };
    let fit = refine(&main, screen_iters)?;
    let second = second.map(|set| refine(&set, screen_iters)).transpose()?;
    Ok(Fits { fit, second })
}

/// The `n` items of lowest rank, `score + penalty(item)`, ascending, each with its
/// rank. The penalty (the view's violation, a share: never negative) costs more
/// than the score, so it is only evaluated while an item's score alone could
/// still beat the `n`-th best rank so far: the result is the same.
fn lowest_ranks<T>(
    mut items: Vec<(f64, T)>,
    n: usize,
    penalty: impl Fn(&T) -> f64,
) -> Vec<(f64, T)> {
    items.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut ranked: Vec<(f64, T)> = Vec::with_capacity(items.len());
    for (score, item) in items {
        if ranked.len() >= n {
            // ranked is sorted: its n-th rank is the bar
            if score > ranked[n - 1].0 {
                break;
            }
        }
        let r = score + penalty(&item);
        let at = ranked.partition_point(|x| x.0.total_cmp(&r).is_le());
        ranked.insert(at, (r, item));
    }
    ranked.truncate(n);
    ranked
}

fn stats_of(
    sq: &Superquadric,
    pts: &[Point3<f64>],
    opts: &FitOptions,
    iterations: usize,
    starts: usize,
) -> FitStats {
    let mut ss = 0.0;
    let mut sa = 0.0;
    let mut inl = 0usize;
    for p in pts {
        let d = sq.radial_distance(p);
        ss += d * d;
        sa += d.abs();
        if d.abs() <= opts.inlier_distance {
            inl += 1;
        }
    }
    let n = pts.len() as f64;
    let table_gap = opts
        .table
        .as_ref()
        .map_or(0.0, |pl| -sq.support(&-pl.normal) - pl.offset);
    FitStats {
        residual: (ss / n).sqrt(),
        mean_abs_distance: sa / n,
        inlier_share: inl as f64 / n,
        iterations,
        starts,
        points_used: pts.len(),
        table_gap,
    }
}
