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

/// Points whose normals give [`normal_frame`] without a table (a seeded subsample:
/// the neighbour search is quadratic in them).
const NORMAL_POINTS: usize = 150;

/// Neighbours of each point whose plane gives its normal.
const NORMAL_NEIGHBOURS: usize = 10;

/// Without a table, screening uses at most this many points
/// ([`super::Starts::screen_points`]): it screens the normals' frames too (12
/// starts more), and with 100 points a fit took 1.8× the time. On the study's
/// views without a table 40 points against 100 moved the p90 from 2.90 to
/// 2.91 % (seed 11) and from 2.40 to 2.58 % (seed 7).
pub(super) const SCREEN_POINTS_WITHOUT_TABLE: usize = 40;

/// The initial frames: columns are candidate axes (first = preferred z), each
/// with whether it comes from the normals ([`normal_frame`]; such frames are
/// screened with the first exponent start only).
fn initial_frames(points: &[Point3<f64>], opts: &FitOptions) -> Result<Vec<(Matrix3<f64>, bool)>> {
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
    let mut bases = vec![(base, false)];
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let turned = |cols: [Vector3<f64>; 3], i: usize, j: usize| {
        let mut c = cols;
        c[i] = (cols[i] + cols[j]) * h;
        c[j] = (cols[j] - cols[i]) * h;
        Matrix3::from_columns(&c)
    };
    if opts.table.is_none() {
        // The spread of a one-sided view leans toward the camera: on the study's
        // views without a table its axes lay 30–65° off a pinched shape's (ε1 >
        // 1.3), and no exponent start reached it. The normals' axes and their
        // turns by 45° in each plane (which also stand for the spread's 45°
        // bases) took the p90 from 2.91–3.44 % to 2.62–2.91 % on seeds 2026, 7,
        // 11 and 2027.
        let sub = subsample(points, NORMAL_POINTS, opts.seed ^ 0x4e0);
        if let Some(nb) = normal_frame(&sub, &skewed) {
            let c = [0, 1, 2].map(|k| nb.column(k).into_owned());
            bases.push((nb, true));
            for (i, j) in [(0usize, 1usize), (1, 2), (2, 0)] {
                bases.push((turned(c, i, j), true));
            }
        }
    } else {
        for (i, j) in [(0usize, 1usize), (1, 2), (2, 0)] {
            if sp[i].max(sp[j]) < 1.5 * sp[i].min(sp[j]) {
                bases.push((turned(cols, i, j), false));
            }
        }
    }
    let mut frames = Vec::new();
    for (b, normal) in bases {
        let (x, y, z) = (
            b.column(0).into_owned(),
            b.column(1).into_owned(),
            b.column(2).into_owned(),
        );
        frames.push((b, normal));
        if opts.starts.axis_orders {
            // z ← x and z ← y (cyclic permutations keep right-handedness)
            frames.push((Matrix3::from_columns(&[y, z, x]), normal));
            frames.push((Matrix3::from_columns(&[z, x, y]), normal));
        }
    }
    Ok(frames)
}

/// The principal axes of the points' normals (each from the plane of its
/// nearest neighbours), signed by `sign`, as a right-handed frame: a shape's
/// faces and profile turn its normals about its own axes, where the points'
/// spread, on a view of one side, leans toward the camera.
fn normal_frame(
    points: &[Point3<f64>],
    sign: &impl Fn(Vector3<f64>) -> Vector3<f64>,
) -> Option<Matrix3<f64>> {
    let n = points.len();
    if n <= NORMAL_NEIGHBOURS {
        return None;
    }
    let mut scatter = Matrix3::zeros();
    let mut d2: Vec<(f64, u32)> = Vec::with_capacity(n);
    for p in points {
        d2.clear();
        d2.extend(
            points
                .iter()
                .enumerate()
                .map(|(j, q)| ((q - p).norm_squared(), j as u32)),
        );
        d2.select_nth_unstable_by(NORMAL_NEIGHBOURS, |a, b| a.0.total_cmp(&b.0));
        let nb = &d2[..=NORMAL_NEIGHBOURS];
        let m = nb
            .iter()
            .fold(Vector3::zeros(), |a, &(_, j)| a + points[j as usize].coords)
            / nb.len() as f64;
        let mut c = Matrix3::zeros();
        for &(_, j) in nb {
            let d = points[j as usize].coords - m;
            c += d * d.transpose();
        }
        let e = c.symmetric_eigen();
        let k = e.eigenvalues.imin();
        let nv = e.eigenvectors.column(k).into_owned();
        scatter += nv * nv.transpose();
    }
    let e = scatter.symmetric_eigen();
    let mut idx = [0usize, 1, 2];
    idx.sort_by(|&a, &b| e.eigenvalues[b].total_cmp(&e.eigenvalues[a]));
    let x = sign(e.eigenvectors.column(idx[0]).into_owned());
    let y = sign(e.eigenvectors.column(idx[1]).into_owned());
    Some(Matrix3::from_columns(&[x, y, x.cross(&y)]))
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
    let screen_n = match opts.table {
        None if opts.starts.screen_points > 0 => {
            opts.starts.screen_points.min(SCREEN_POINTS_WITHOUT_TABLE)
        }
        _ => opts.starts.screen_points,
    };
    let screen_pts = subsample(&main.used, screen_n, opts.seed ^ 0x5eed);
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
    for (f, normal) in &frames {
        let eps = if *normal {
            &opts.starts.epsilon[..1]
        } else {
            &opts.starts.epsilon[..]
        };
        for &e in eps {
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
    let screened = if opts.table.is_none() {
        lowest_distinct_ranks(
            screened,
            n_ref,
            |o| pen(&o.state),
            |a, b| same_basin(&a.state, &b.state),
        )
    } else {
        lowest_ranks(screened, n_ref, |o| pen(&o.state))
    };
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

/// Whether two screened states have found the same shape: the same exponents,
/// sizes and axes within the screening's tolerance (x and y may swap, the
/// cross-section is symmetric in them), centres close.
fn same_basin(a: &State, b: &State) -> bool {
    if (a.e[0] - b.e[0]).abs() > 0.1 || (a.e[1] - b.e[1]).abs() > 0.1 {
        return false;
    }
    let (sa, sb) = (a.ln_s.map(f64::exp), b.ln_s.map(f64::exp));
    let size = sa.max().max(sb.max());
    if (a.t - b.t).norm() > 0.1 * size {
        return false;
    }
    let (ra, rb) = (a.rot.to_rotation_matrix(), b.rot.to_rotation_matrix());
    let axis = |r: &nalgebra::Rotation3<f64>, k: usize| r.matrix().column(k).into_owned();
    let close = |x: f64, y: f64| (x - y).abs() <= 0.1 * x.max(y);
    if axis(&ra, 2).dot(&axis(&rb, 2)).abs() < 0.97 || !close(sa.z, sb.z) {
        return false;
    }
    let xx = axis(&ra, 0).dot(&axis(&rb, 0)).abs();
    if xx >= 0.97 {
        close(sa.x, sb.x) && close(sa.y, sb.y)
    } else if xx <= 0.25 {
        close(sa.x, sb.y) && close(sa.y, sb.x)
    } else {
        false
    }
}

/// As [`lowest_ranks`], but no item of the result is `same` as one ranked
/// before it: refining two starts that screening has brought to one shape
/// spends the second refinement on nothing.
fn lowest_distinct_ranks<T>(
    mut items: Vec<(f64, T)>,
    n: usize,
    penalty: impl Fn(&T) -> f64,
    same: impl Fn(&T, &T) -> bool,
) -> Vec<(f64, T)> {
    items.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut ranked: Vec<(f64, T)> = Vec::with_capacity(items.len());
    let distinct = |ranked: &[(f64, T)]| -> Vec<usize> {
        let mut keep: Vec<usize> = Vec::new();
        for (i, r) in ranked.iter().enumerate() {
            if keep.len() >= n {
                break;
            }
            if !keep.iter().any(|&k| same(&ranked[k].1, &r.1)) {
                keep.push(i);
            }
        }
        keep
    };
    for (score, item) in items {
        let keep = distinct(&ranked);
        if keep.len() >= n && score > ranked[keep[n - 1]].0 {
            break;
        }
        let r = score + penalty(&item);
        let at = ranked.partition_point(|x| x.0.total_cmp(&r).is_le());
        ranked.insert(at, (r, item));
    }
    let keep = distinct(&ranked);
    let mut out = Vec::with_capacity(keep.len());
    for (i, item) in ranked.into_iter().enumerate() {
        if keep.contains(&i) {
            out.push(item);
        }
    }
    out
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
