//! Holding the object along its planned motion (issue 19).
//!
//! Before a grasp is planned its holding is checked against an acceleration
//! envelope ([`grasp_gen::hold::HoldOptions::acceleration`], 0.3 g along any
//! world axis): no motion exists yet. Once the motion is timed its own loads are
//! known: at every sample of the lift, the transport and the lowering, the
//! contacts must supply `m·(a + g·ẑ)`, `a` the acceleration of the object's
//! centre of mass (`J·q̈ + q̇ᵀ·H·q̇` of the arm, the centripetal part
//! included), both rotated into the object's frame as the arm turns it on the
//! way. [`hold_along`] solves the holding SOCP at a few loads whose convex hull
//! contains them all ([`grasp_gen::hold::extreme_loads`]): the margin it finds
//! is at most the least over the samples.
//!
//! Where the margin falls below the scene's `min_holding_margin` (joint
//! acceleration limits well above the default, so that the arm swings the
//! object harder than the envelope), the carrying phases are timed again with
//! their velocity limits divided by `k` and their acceleration limits by `k²`:
//! the time-optimal timing of the same path under these limits is the first
//! one run `k` times slower, every acceleration of the object's centre divided
//! by `k²`. `k` is the least (to a few per cent, by bisection) that restores the
//! margin; it is reported as [`CarriedHolding::slowed_by`]. A grasp that cannot
//! hold the object even at rest in some orientation the path turns it to, or
//! that would need the carrying slowed more than [`MAX_SLOWDOWN`] times, fails
//! with [`MotionError::CannotCarry`], and the next grasp in rank order is tried.

use crate::grasp_gen::hold::{
    extreme_loads, grip_limit, object_contacts, Contact, HoldOptions, HoldSolver, Holding, GRAVITY,
};
use crate::grasp_gen::{Candidate, Hand, RankedGrasp};
use crate::sq_fit::Superquadric;
use nalgebra::{Isometry3, Point3, Vector3};

use super::timing::{self, Phase, PhaseInput, TimedMotion, TimingSpec};
use super::MotionError;
use crate::kinematics::{Data, Model};

/// The phases in which the hand carries the object.
pub const CARRIED: [Phase; 3] = [Phase::Lift, Phase::Transport, Phase::Lower];

/// Joint step of the finite differences that give the centre of mass's
/// acceleration (rad along `q̇` or `q̈` scaled to this largest component):
/// rounding and truncation both stay below 1e-6 of the accelerations.
const FD_STEP: f64 = 1e-4;

/// Bisection steps on the pace where the full pace holds nothing or a chord's
/// pace did not hold: the pace is found to within 2⁻⁸ of what is left.
const PACE_STEPS: usize = 8;

/// What the holding check of a planned motion needs of the grasp and the object.
#[derive(Clone, Debug)]
pub struct CarryHold {
    /// The object's superquadric in its own frame: its centre, the origin, is
    /// the centre of mass.
    pub object: Superquadric,
    /// The grasp's TCP pose in the object frame.
    pub object_to_tcp: Isometry3<f64>,
    /// The grasp's contacts in the object frame, one per finger.
    pub contacts: Vec<Contact>,
    /// The hand's grip-force limit per finger (N).
    pub max_grip_force: f64,
    /// Friction, mass and the smallest margin kept; its `acceleration` is not
    /// used (the motion's own accelerations are).
    pub options: HoldOptions,
}

/// The contacts of the candidate ranked grasp `g` came from, in the object
/// frame, one per finger.
///
/// # Errors
/// [`MotionError::Holding`] if no candidate of `g`'s index closes.
pub fn grasp_contacts(
    candidates: &[Candidate],
    g: &RankedGrasp,
) -> Result<Vec<Contact>, MotionError> {
    let closure = candidates
        .get(g.index)
        .filter(|c| c.index == g.index)
        .or_else(|| candidates.iter().find(|c| c.index == g.index))
        .and_then(|c| c.closure.as_ref().ok())
        .ok_or_else(|| {
            MotionError::Holding(format!("grasp {} has no closing contacts", g.index))
        })?;
    let contacts = object_contacts(closure, &g.object_to_tcp);
    Ok(contacts[..closure.fingers.min(contacts.len())].to_vec())
}

impl CarryHold {
    /// The check of grasp `g` (ranked from `candidates`) of the object `sq`
    /// (its shape: the pose is not used) held by `hand`.
    ///
    /// # Errors
    /// [`MotionError::Holding`] for a grasp without contacts or a hand
    /// without a grip-force limit (a degenerate shape is refused when the
    /// check's problem is set up).
    pub fn of(
        candidates: &[Candidate],
        sq: &Superquadric,
        g: &RankedGrasp,
        hand: &Hand,
        options: &HoldOptions,
    ) -> Result<Self, MotionError> {
        Ok(Self {
            object: super::local(sq),
            object_to_tcp: g.object_to_tcp,
            contacts: grasp_contacts(candidates, g)?,
            max_grip_force: grip_limit(hand).map_err(|e| MotionError::Holding(e.to_string()))?,
            options: options.clone(),
        })
    }
}

/// The holding of a grasp along its timed motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CarriedHolding {
    /// The holding margin against the load of every carried sample, as timed
    /// (after any slow-down): a lower bound on the least over them, found at
    /// the few loads that bound them ([`grasp_gen::hold::extreme_loads`]).
    pub margin: f64,
    /// Normal force per finger the most demanding sample needs (N); `None` if
    /// none holds it.
    pub grip_force: Option<f64>,
    /// The largest acceleration of the object's centre of mass while carried,
    /// as timed (m/s²).
    pub peak_acceleration: f64,
    /// How many times longer than the timing limits allow the carrying phases
    /// take (1: not slowed; 2: twice the time, a quarter of the accelerations).
    pub slowed_by: f64,
    /// How many loads the SOCP solved (they bound the samples' loads).
    pub loads: usize,
}

/// The carried samples' loads, object frame (N): the weight's part and the
/// inertial part, and the largest acceleration of the centre of mass.
struct Loads {
    weight: Vec<Vector3<f64>>,
    inertia: Vec<Vector3<f64>>,
    peak: f64,
}

impl Loads {
    /// The loads at `pace` (1: as timed; `c`: the accelerations scaled by `c`).
    fn at(&self, pace: f64) -> Vec<Vector3<f64>> {
        self.weight
            .iter()
            .zip(&self.inertia)
            .map(|(w, a)| w + a * pace)
            .collect()
    }
}

fn carried_loads(
    model: &Model,
    motion: &TimedMotion,
    hold: &CarryHold,
) -> Result<Loads, MotionError> {
    let failed = |what: &str| MotionError::Holding(format!("carried loads: {what}"));
    let mass = hold.options.mass_of(&hold.object);
    let com = hold
        .object_to_tcp
        .inverse_transform_point(&Point3::origin());
    let tcp_to_object = hold.object_to_tcp.rotation.inverse();
    let mut kd = model.data();
    let dof = model.joints.len();
    let mut probe = vec![0.0; dof];
    let centre = |kd: &mut Data, q: &[f64]| -> Result<Point3<f64>, MotionError> {
        Ok(model.fk(kd, q).map_err(|e| failed(&e.to_string()))? * com)
    };
    let mut out = Loads {
        weight: Vec::new(),
        inertia: Vec::new(),
        peak: 0.0,
    };
    for phase in motion.phases.iter().filter(|p| CARRIED.contains(&p.phase)) {
        let tr = &phase.trajectory;
        for k in 0..tr.len() {
            let (q, qd, qdd) = (tr.q_row(k), tr.qd_row(k), tr.qdd_row(k));
            let tcp = model.fk(&mut kd, q).map_err(|e| failed(&e.to_string()))?;
            let c = tcp * com;
            let mut a = Vector3::zeros();
            let along = |probe: &mut [f64], d: &[f64], s: f64| {
                for ((p, q), d) in probe.iter_mut().zip(q).zip(d) {
                    *p = q + s * d;
                }
            };
            // the centre a step `h` either way along `d` (the step scaled to d's
            // largest component), or None for d = 0
            let mut either_way = |kd: &mut Data, d: &[f64]| -> Result<_, MotionError> {
                let big = d.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
                if big <= 0.0 {
                    return Ok(None);
                }
                let h = FD_STEP / big;
                along(&mut probe, d, h);
                let plus = centre(kd, &probe)?;
                along(&mut probe, d, -h);
                Ok(Some((plus, centre(kd, &probe)?, h)))
            };
            // J·q̈: the central difference along q̈
            if let Some((plus, minus, h)) = either_way(&mut kd, qdd)? {
                a += (plus - minus) / (2.0 * h);
            }
            // q̇ᵀ·H·q̇: the second difference along q̇
            if let Some((plus, minus, h)) = either_way(&mut kd, qd)? {
                a += (plus.coords + minus.coords - 2.0 * c.coords) / (h * h);
            }
            if !a.iter().all(|v| v.is_finite()) {
                return Err(failed("a non-finite acceleration"));
            }
            out.peak = out.peak.max(a.norm());
            let to_object = (tcp.rotation * tcp_to_object).inverse();
            out.weight
                .push(to_object * Vector3::new(0.0, 0.0, mass * GRAVITY));
            out.inertia.push(to_object * (a * mass));
        }
    }
    if out.weight.is_empty() {
        return Err(failed("the motion has no carrying phase"));
    }
    Ok(out)
}

/// The holding of `hold` against `loads`: the SOCP at their extreme ones.
fn margin_of(hold: &CarryHold, loads: &[Vector3<f64>]) -> Result<(Holding, usize), MotionError> {
    let failed = |e: crate::grasp_gen::Error| MotionError::Holding(e.to_string());
    let extreme = extreme_loads(loads);
    let mut solver = HoldSolver::for_loads(
        hold.contacts.len(),
        &hold.object,
        &extreme,
        hold.max_grip_force,
        &hold.options,
    )
    .map_err(failed)?;
    Ok((solver.solve(&hold.contacts).map_err(failed)?, extreme.len()))
}

/// Checks that the grasp holds the object along `motion`'s carrying phases
/// (module doc), timing them again more slowly where it does not; `inputs` are
/// the phases `motion` was timed from, with `spec` and `resolution`.
///
/// # Errors
/// [`MotionError::CannotCarry`] if the grasp cannot hold the object at rest in
/// some orientation the motion carries it in; [`MotionError::Holding`] if the
/// problem cannot be set up; [`MotionError::Timing`] if the slower timing fails.
pub(crate) fn hold_along(
    model: &Model,
    motion: &mut TimedMotion,
    inputs: &[PhaseInput<'_>],
    spec: &TimingSpec,
    resolution: f64,
    hold: &CarryHold,
) -> Result<CarriedHolding, MotionError> {
    let min = hold.options.min_margin;
    let loads = carried_loads(model, motion, hold)?;
    let (held, n) = margin_of(hold, &loads.at(1.0))?;
    let done = |held: Holding, n: usize, peak: f64, slowed_by: f64| CarriedHolding {
        margin: held.margin,
        grip_force: held.grip_force,
        peak_acceleration: peak,
        slowed_by,
        loads: n,
    };
    if held.margin >= min {
        return Ok(done(held, n, loads.peak, 1.0));
    }
    let (at_rest, _) = margin_of(hold, &loads.at(0.0))?;
    if at_rest.margin < min {
        return Err(MotionError::CannotCarry {
            margin: at_rest.margin,
            min,
            slowdown: None,
        });
    }
    let mut pace = pace_that_holds(hold, &loads, held.margin, at_rest.margin)?;
    if pace * MAX_SLOWDOWN * MAX_SLOWDOWN < 1.0 {
        return Err(MotionError::CannotCarry {
            margin: held.margin,
            min,
            slowdown: Some(1.0 / pace.sqrt()),
        });
    }
    // the slower timing samples the path at other points: step down until the
    // retimed motion itself holds
    let mut last = held;
    for _ in 0..RETIME_TRIES {
        let slowed_by = 1.0 / pace.sqrt();
        let retimed = retime(model, motion, inputs, spec, resolution, slowed_by)?;
        let loads = carried_loads(model, &retimed, hold)?;
        let (held, n) = margin_of(hold, &loads.at(1.0))?;
        if held.margin >= min {
            *motion = retimed;
            return Ok(done(held, n, loads.peak, slowed_by));
        }
        last = held;
        pace *= RETIME_STEP;
    }
    Err(MotionError::CannotCarry {
        margin: last.margin,
        min,
        slowdown: Some(1.0 / pace.sqrt()),
    })
}

/// The most a carrying phase is slowed to hold the object (its duration × 3,
/// its accelerations ÷ 9): a grasp that needs more holds barely at rest, and
/// the next grasp in rank order is tried instead.
pub const MAX_SLOWDOWN: f64 = 3.0;

/// Chords of [`pace_that_holds`] at most (then, or after a chord that does
/// not hold, up to [`PACE_STEPS`] bisections).
const CHORDS: usize = 4;

/// A pace whose margin is within this factor of the least is slow enough.
const CLOSE_ENOUGH: f64 = 1.03;

/// Retimings tried after the first, each [`RETIME_STEP`] slower in
/// acceleration than the one before.
const RETIME_TRIES: usize = 5;

/// The acceleration scale of each further retiming, relative to the one before.
const RETIME_STEP: f64 = 0.95;

/// The largest acceleration scale (pace) at which the loads hold with the
/// least margin, from the margins at full pace and at rest. `ρ(c)`, the
/// inverse margin at pace `c`, is a maximum of convex functions of `c` (the
/// required force is convex in the load, the load affine in `c`), so it lies
/// under its chords: the pace where the chord reaches `1/min_margin` holds,
/// and the chord from there to the full pace comes closer (regula falsi from
/// below, [`CHORDS`] at most). Where the full pace holds nothing (`ρ`
/// infinite), or a chord's pace does not hold (the margins are lower bounds,
/// each from its own few loads), bisection goes on from the pace that held.
fn pace_that_holds(
    hold: &CarryHold,
    loads: &Loads,
    at_pace: f64,
    at_rest: f64,
) -> Result<f64, MotionError> {
    let min = hold.options.min_margin;
    let target = 1.0 / min;
    // [lo, hi]: lo holds (at rest, ρ(lo) = r_lo), hi does not (the full pace)
    let (mut lo, mut hi, mut r_lo) = (0.0, 1.0, 1.0 / at_rest);
    // regula falsi from below while the chords hold: each chord's pace holds,
    // and the chord from it to the full pace is closer to `ρ`
    let mut chords = at_pace > 0.0;
    let mut chorded = 0;
    for _ in 0..CHORDS + PACE_STEPS {
        let c = if chords {
            chorded += 1;
            lo + (hi - lo) * ((target - r_lo) / (1.0 / at_pace - r_lo)).clamp(0.0, 1.0)
        } else {
            0.5 * (lo + hi)
        };
        let m = margin_of(hold, &loads.at(c))?.0.margin;
        if m >= min && m > 0.0 {
            (lo, r_lo) = (c, 1.0 / m);
            if m <= CLOSE_ENOUGH * min {
                break;
            }
        } else {
            // the bounds of the margin, each from its own few loads, are not
            // exactly one convex function: bisect what is left
            hi = c;
            chords = false;
        }
        if chords && chorded >= CHORDS {
            break;
        }
    }
    Ok(lo)
}

/// `motion` with its carrying phases timed again `slowed_by` times slower (the
/// velocity limits divided by it, the accelerations by its square), the phases
/// after them moved later.
fn retime(
    model: &Model,
    motion: &TimedMotion,
    inputs: &[PhaseInput<'_>],
    spec: &TimingSpec,
    resolution: f64,
    slowed_by: f64,
) -> Result<TimedMotion, MotionError> {
    let mut slow = spec.clone();
    slow.options.velocity_scale /= slowed_by;
    slow.options.acceleration_scale /= slowed_by * slowed_by;
    let carried: Vec<PhaseInput<'_>> = inputs
        .iter()
        .filter(|p| CARRIED.contains(&p.phase))
        .copied()
        .collect();
    let timed = timing::time_phases(model, &carried, &slow, resolution)?;
    let mut out = motion.clone();
    let mut start = 0.0;
    for p in &mut out.phases {
        if let Some(t) = timed.phases.iter().find(|t| t.phase == p.phase) {
            *p = t.clone();
        }
        p.start = start;
        start = p.end();
    }
    Ok(out)
}
