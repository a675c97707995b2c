//! Holding: can the fingers' contact forces carry the object, and by how much?
//!
//! A closed grasp ([`Closure`]) touches the superquadric at one patch per finger.
//! Each contact becomes a **soft finger** (Murray, Li & Sastry, *A Mathematical
//! Introduction to Robotic Manipulation*, §5.2): a normal force `N ≥ 0` along
//! the inward surface normal (the superquadric's analytic gradient), a
//! tangential force `T` inside the Coulomb cone `‖T‖ ≤ μ·N` (a second-order
//! cone), and a torque `τ` about the normal with `|τ| ≤ γ·N` (`γ`, the
//! torsional friction, in metres: the friction of the contact patch). No finger
//! presses harder than the hand's grip-force limit `N ≤ F_max`
//! ([`crate::Hand::max_grip_force`]).
//!
//! The object (mass `m` from [`HoldOptions::mass`] or its volume ×
//! [`HoldOptions::density`], centre of mass at the superquadric's centre) must be
//! held against its weight and its inertia while the arm carries it. Grasps are
//! checked and ranked before any motion exists, so there the inertia is a
//! documented **acceleration envelope**: an acceleration of up to
//! [`HoldOptions::acceleration`] ([`ACCELERATION_ENVELOPE`], 0.3 g) along any
//! world axis. Once a grasp's motion is planned and timed, its own loads are
//! checked ([`HoldSolver::for_loads`] at the [`extreme_loads`] of every carried
//! sample, the planner's `motion::carry`), and the carrying is slowed where the
//! envelope fell short. The contacts must supply the force `m·(a + g·ẑ)` through
//! the centre of mass (the object's rotational inertia is neglected: objects a
//! hand holds are small).
//!
//! **Disturbance set and margin.** The loads are the weight alone and the weight
//! with each of the six envelope vertices `a = ±A·x̂, ±A·ŷ, ±A·ẑ`, at every
//! orientation the object is held in (start and goal: the same load in the
//! object frame when they differ by a turn about the vertical). For each load
//! `w_k` the problem "largest `s_k` such that `s_k·w_k` is held with forces in
//! the cones and under the limit" is a second-order cone program; the **holding
//! margin** is `min_k s_k` (1: the grasp holds exactly its load; 0: it cannot
//! hold any part of it). The minimum normal force per finger that holds the
//! weight, the **grip force**, is `F_max / s_0` of the weight-only load: the
//! problem is positively homogeneous, so scaling a load by `s` scales the forces
//! needed by `s`. The required force is a convex function of the load, so the
//! envelope's six vertices bound the whole octahedron of accelerations between
//! them. The same homogeneity gives the vertical vertices without a program of
//! their own: `±A·ẑ` loads the weight scaled by `1 ± A/g`, so its `s` is the
//! weight's divided by that factor (an upward acceleration beyond `g` turns the
//! load over and is solved).
//!
//! The other loads of one grasp go into one SOCP (their blocks are independent and the
//! objective is the sum of the `s_k`, so each is maximised on its own), solved by
//! clarabel's interior-point method. [`HoldSolver`] builds the sparsity pattern,
//! the KKT factorisation's symbolic structure and the solver's buffers once per
//! object and hand; each grasp only overwrites the contact values of the
//! constraint matrix ([`HoldSolver::solve`] allocates nothing of its own).
//!
//! ```
//! use nalgebra::{Isometry3, Point3, Vector3};
//! use grasp_gen::hold::{Contact, HoldOptions, HoldSolver, GRAVITY};
//! // a 5 cm cube held by two opposing fingers on its side faces, no envelope
//! let cube = sq_fit::Superquadric::new(Isometry3::identity(), Vector3::repeat(0.025), [0.1, 0.1])?;
//! let opts = HoldOptions { mass: Some(0.2), acceleration: 0.0, ..HoldOptions::default() };
//! let mut solver = HoldSolver::new(2, &cube, &[Isometry3::identity().rotation], 70.0, &opts)?;
//! let contacts = [
//!     Contact::new(Point3::new(-0.025, 0.0, 0.0), Vector3::x())?,
//!     Contact::new(Point3::new(0.025, 0.0, 0.0), -Vector3::x())?,
//! ];
//! let h = solver.solve(&contacts)?;
//! // each finger's friction carries half the weight: N = m g / (2 μ)
//! let need = 0.2 * GRAVITY / (2.0 * 0.5);
//! assert!((h.grip_force.unwrap() - need).abs() < 1e-6);
//! assert!((h.margin - 70.0 / need).abs() < 1e-4);
//! # Ok::<(), grasp_gen::Error>(())
//! ```

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{Isometry3, Point3, Unit, UnitQuaternion, Vector3};
use sq_fit::Superquadric;

use crate::closing::{Closure, MAX_FINGERS};
use crate::error::{invalid_arg, Error, Result};

/// Standard gravity, m/s².
pub const GRAVITY: f64 = 9.80665;

/// Default friction coefficient between pad and object (rubber-tipped fingers on
/// cardboard or plastic); also the cone of the closing's slip check
/// ([`crate::FRICTION_ANGLE`] = atan 0.5).
pub const DEFAULT_MU: f64 = 0.5;

/// Default density of the object, kg/m³ (a filled cardboard box or a plastic
/// bottle; a YCB cracker box is 411 g in 2.0 dm³, about 200; a full carton of
/// milk about 1000).
pub const DEFAULT_DENSITY: f64 = 600.0;

/// Default torsional friction `γ` (m): the torque about the contact normal a
/// pad's patch resists per newton of normal force. Uniform pressure on a patch
/// gives `γ = μ·ρ`, `ρ` the patch's mean distance from its centre (≈ 0.38·s for
/// a square of side `s`). A Franka pad on a flat face touches over its width
/// (17.5–22 mm) and the 30 mm contact band, `ρ ≈ 0.38·√(22·30 mm²) ≈ 9.8 mm`;
/// with μ = 0.5 that is 4.9 mm, taken as 5 mm. Curved faces touch on less: a
/// ball's pinch is resisted mostly by the tangential friction, which this
/// number does not enter.
pub const DEFAULT_TORSIONAL_FRICTION: f64 = 0.005;

/// Default smallest holding margin a kept grasp has (the load may grow by half
/// in its worst direction before the object slips).
pub const DEFAULT_MIN_HOLDING_MARGIN: f64 = 1.5;

/// Default acceleration envelope, m/s²: 0.3 g along any world axis, above
/// the peak Cartesian accelerations of the planner's timed motions with the
/// default joint limits (3 rad/s² at up to about 0.8 m from the joints), which
/// stay under 2.5 m/s².
pub const ACCELERATION_ENVELOPE: f64 = 0.3 * GRAVITY;

/// One point contact of a finger on the object, in the object frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Contact {
    /// Where the finger touches (the centre of its patch).
    pub point: Point3<f64>,
    /// Unit surface normal pointing into the object: the direction the finger pushes.
    pub normal: Unit<Vector3<f64>>,
}

impl Contact {
    /// A contact at `point` pushing along `inward` (normalised here).
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a non-finite point or a zero or non-finite normal.
    pub fn new(point: Point3<f64>, inward: Vector3<f64>) -> Result<Self> {
        if !point.coords.iter().all(|v| v.is_finite()) {
            return Err(invalid_arg(
                "contact",
                format!("point must be finite, got {point:?}"),
            ));
        }
        match Unit::try_new(inward, 1e-12) {
            Some(normal) if normal.iter().all(|v| v.is_finite()) => Ok(Self { point, normal }),
            _ => Err(invalid_arg(
                "contact",
                format!("normal must be finite and non-zero, got {inward:?}"),
            )),
        }
    }

    /// The contact on the superquadric at an object-frame surface point `point`,
    /// its normal from the analytic gradient there ([`Superquadric::local_normal_at`],
    /// `sq` in the object frame).
    pub fn on(sq: &Superquadric, point: Point3<f64>) -> Self {
        let local = sq.pose.inverse_transform_point(&point);
        let outward = sq.pose.rotation * sq.local_normal_at(&local);
        Self {
            point,
            normal: -outward,
        }
    }
}

/// The closure's contacts in the object frame (`object_to_tcp`: the grasp's
/// TCP pose in the object frame, as [`crate::Candidate::object_to_tcp`]); the
/// first [`Closure::fingers`] entries are set.
pub fn object_contacts(
    closure: &Closure,
    object_to_tcp: &Isometry3<f64>,
) -> [Contact; MAX_FINGERS] {
    closure.contacts.map(|c| Contact {
        point: object_to_tcp * c.point,
        normal: object_to_tcp.rotation * c.normal,
    })
}

/// What the holding computation assumes about friction, the object and its motion.
#[derive(Clone, Debug, PartialEq)]
pub struct HoldOptions {
    /// Coulomb friction coefficient of the pads on the object (≥ 0; 0 is frictionless).
    pub mu: f64,
    /// Torsional (soft-finger) friction `γ`, m: `|τ| ≤ γ·N` about each contact
    /// normal; 0 for point contacts with friction.
    pub torsional_friction: f64,
    /// The object's mass, kg; `None`: its superquadric's volume × `density`.
    pub mass: Option<f64>,
    /// Density used when `mass` is not given, kg/m³.
    pub density: f64,
    /// Half-width of the acceleration envelope along each world axis, m/s² (0: the
    /// weight alone).
    pub acceleration: f64,
    /// Grasps whose margin is below this are rejected by [`crate::evaluate`]
    /// (0: none are).
    pub min_margin: f64,
}

impl Default for HoldOptions {
    fn default() -> Self {
        Self {
            mu: DEFAULT_MU,
            torsional_friction: DEFAULT_TORSIONAL_FRICTION,
            mass: None,
            density: DEFAULT_DENSITY,
            acceleration: ACCELERATION_ENVELOPE,
            min_margin: DEFAULT_MIN_HOLDING_MARGIN,
        }
    }
}

impl HoldOptions {
    /// Checks every value: finite, `mu`, `torsional_friction`, `acceleration`,
    /// `min_margin` ≥ 0, `density` and `mass` (if given) > 0.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] naming the first bad value.
    pub fn validate(&self) -> Result<()> {
        let nonneg = |name: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(invalid_arg(
                    name,
                    format!("must be finite and >= 0, got {v}"),
                ))
            }
        };
        let pos = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(invalid_arg(
                    name,
                    format!("must be finite and > 0, got {v}"),
                ))
            }
        };
        nonneg("mu", self.mu)?;
        nonneg("torsional_friction", self.torsional_friction)?;
        nonneg("acceleration", self.acceleration)?;
        nonneg("min_holding_margin", self.min_margin)?;
        pos("density", self.density)?;
        if let Some(m) = self.mass {
            pos("mass", m)?;
        }
        Ok(())
    }

    /// The object's mass, kg: [`HoldOptions::mass`], else the exact volume of
    /// `sq` ([`Superquadric::volume`]) × [`HoldOptions::density`].
    pub fn mass_of(&self, sq: &Superquadric) -> f64 {
        self.mass.unwrap_or_else(|| sq.volume() * self.density)
    }
}

/// The verdict on one grasp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Holding {
    /// Normal force per finger needed to hold the object's weight (the least,
    /// over all force distributions, of the largest finger's normal force), N;
    /// `None` if no grip force holds it.
    pub grip_force: Option<f64>,
    /// The largest factor by which the load may grow in the worst direction of
    /// the disturbance set (module doc) with the forces inside the cones and the
    /// grip limit; 0 if the grasp cannot hold the object at all.
    pub margin: f64,
}

/// The variables of one load's block, per contact: the normal force, the two
/// tangential forces (if `μ > 0`) and the torsional torque (if `γ > 0`).
#[derive(Clone, Copy, Debug)]
struct Layout {
    contacts: usize,
    tangential: bool,
    torsion: bool,
    /// Loads (blocks).
    loads: usize,
}

impl Layout {
    fn per_contact(&self) -> usize {
        1 + 2 * usize::from(self.tangential) + usize::from(self.torsion)
    }
    /// Columns of one block: the contacts' variables and the load's scale `s_k`.
    fn per_load(&self) -> usize {
        self.contacts * self.per_contact() + 1
    }
    fn vars(&self) -> usize {
        self.loads * self.per_load()
    }
    /// Non-negative rows per contact: the grip limit, the two torsion bounds,
    /// `N ≥ 0` when no friction cone implies it.
    fn nonneg_per_contact(&self) -> usize {
        1 + 2 * usize::from(self.torsion) + usize::from(!self.tangential)
    }
}

/// The holding SOCP of one object and hand, reused grasp after grasp.
///
/// Units inside: forces in `F_max`, lengths in the object's largest semi-axis,
/// so every entry of the problem is of order one whatever the object.
pub struct HoldSolver {
    layout: Layout,
    solver: DefaultSolver<f64>,
    /// The constraint matrix's values, in the fixed sparsity pattern.
    nzval: Vec<f64>,
    /// Index into `nzval` of each block's first balance entry per contact:
    /// `balance[k * contacts + i]`.
    balance: Vec<usize>,
    /// Which blocks carry the weight alone (the grip force comes from them).
    weight_only: Vec<bool>,
    /// Envelope vertices that are a block's load scaled by a positive factor
    /// (`(block, factor)`): their scale is the block's divided by the factor.
    scaled: Vec<(usize, f64)>,
    centre: Point3<f64>,
    length: f64,
    mu: f64,
    max_force: f64,
}

impl std::fmt::Debug for HoldSolver {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("HoldSolver")
            .field("layout", &self.layout)
            .field("mu", &self.mu)
            .field("max_force", &self.max_force)
            .finish_non_exhaustive()
    }
}

/// The hand's grip-force limit must be a positive force.
fn check_grip_limit(max_grip_force: f64) -> Result<()> {
    if max_grip_force.is_finite() && max_grip_force > 0.0 {
        Ok(())
    } else {
        Err(invalid_arg(
            "max_grip_force",
            format!("must be finite and > 0 N, got {max_grip_force}"),
        ))
    }
}

/// `6 × 1` wrench of a unit force `d` at `r` (torque in units of the length scale).
#[inline]
fn wrench(r: &Vector3<f64>, d: &Vector3<f64>) -> [f64; 6] {
    let m = r.cross(d);
    [d.x, d.y, d.z, m.x, m.y, m.z]
}

/// Two unit tangents completing `n` to a right-handed frame (deterministic).
#[inline]
fn tangents(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let a = if n.x.abs() < 0.6 {
        Vector3::x()
    } else if n.y.abs() < 0.6 {
        Vector3::y()
    } else {
        Vector3::z()
    };
    let t1 = (a - n * n.dot(&a)).normalize();
    (t1, n.cross(&t1))
}

impl HoldSolver {
    /// The problem for a hand of `fingers` contacts holding `sq` (in the object
    /// frame; its centre is the centre of mass) at each object orientation in
    /// `orientations` (object frame → world, `z` up: the start and the goal),
    /// each finger pressing at most `max_grip_force` newtons.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for bad options ([`HoldOptions::validate`]), no
    /// orientation, 0 or more than [`MAX_FINGERS`] fingers, a non-positive or
    /// non-finite force limit, or a solver that refuses the problem;
    /// [`Error::InvalidShape`] for a degenerate superquadric.
    pub fn new(
        fingers: usize,
        sq: &Superquadric,
        orientations: &[UnitQuaternion<f64>],
        max_grip_force: f64,
        opts: &HoldOptions,
    ) -> Result<Self> {
        opts.validate()?;
        crate::error::check_shape(sq)?;
        check_grip_limit(max_grip_force)?;
        if orientations.is_empty() {
            return Err(invalid_arg("orientations", "need at least one"));
        }
        let mass = opts.mass_of(sq);
        if !(mass.is_finite() && mass > 0.0) {
            return Err(invalid_arg(
                "mass",
                format!("must be finite and > 0, got {mass}"),
            ));
        }
        let weight = mass * GRAVITY / max_grip_force;
        // the loads, object frame, in units of F_max: weight alone first, then the
        // envelope's vertices; equal loads (start and goal upright) kept once
        let mut loads: Vec<(Vector3<f64>, bool)> = Vec::new();
        let same =
            |v: &Vector3<f64>, w: &Vector3<f64>| (v - w).norm() <= 1e-12 * weight.max(1e-300);
        let push = |w: Vector3<f64>, alone: bool, loads: &mut Vec<(Vector3<f64>, bool)>| {
            if !loads.iter().any(|(v, _)| same(v, &w)) {
                loads.push((w, alone));
            }
        };
        for q in orientations {
            push(
                q.inverse_transform_vector(&Vector3::z()) * weight,
                true,
                &mut loads,
            );
        }
        // The vertical vertices are the weight scaled by 1 ± k, and the problem is
        // positively homogeneous (s(c·w) = s(w)/c): their margins follow from the
        // weight's without a block of their own.
        let mut scaled: Vec<(usize, f64)> = Vec::new();
        if opts.acceleration > 0.0 {
            let k = opts.acceleration / GRAVITY;
            for q in orientations {
                let down = q.inverse_transform_vector(&Vector3::z()) * weight;
                let of = loads
                    .iter()
                    .position(|(v, _)| same(v, &down))
                    .expect("every orientation's weight is a load");
                for c in [1.0 + k, 1.0 - k] {
                    if c > 0.0 {
                        if !scaled.contains(&(of, c)) {
                            scaled.push((of, c));
                        }
                    } else if c < 0.0 {
                        // an upward acceleration beyond g: the load turns over
                        push(down * c, false, &mut loads);
                    }
                }
                for axis in 0..2 {
                    for sign in [1.0, -1.0] {
                        let a = Vector3::z() + Vector3::ith(axis, sign * k);
                        push(q.inverse_transform_vector(&a) * weight, false, &mut loads);
                    }
                }
            }
        }
        Self::build(fingers, sq, &loads, scaled, max_grip_force, opts)
    }

    /// The problem for a hand of `fingers` contacts holding `sq` (object frame;
    /// its centre is the centre of mass) against each of `loads`: the force, in
    /// newtons and the object frame, that the contacts must supply through the
    /// centre of mass (`m·(a + g·ẑ)` for an acceleration `a` of the centre of
    /// mass, `ẑ` the world's up in the object frame), e.g. every sample of a
    /// timed motion's carrying phases ([`extreme_loads`] keeps the few that
    /// decide). [`Holding::margin`] is then the least over the loads, and
    /// [`Holding::grip_force`] the normal force per finger the most demanding
    /// of them needs.
    ///
    /// # Errors
    /// As [`HoldSolver::new`]; [`Error::InvalidArgument`] for no load or a
    /// non-finite one.
    pub fn for_loads(
        fingers: usize,
        sq: &Superquadric,
        loads: &[Vector3<f64>],
        max_grip_force: f64,
        opts: &HoldOptions,
    ) -> Result<Self> {
        opts.validate()?;
        check_grip_limit(max_grip_force)?;
        if loads.is_empty() {
            return Err(invalid_arg("loads", "need at least one"));
        }
        if let Some(i) = loads.iter().position(|w| !w.iter().all(|v| v.is_finite())) {
            return Err(invalid_arg("loads", format!("load {i} is not finite")));
        }
        let mut kept: Vec<(Vector3<f64>, bool)> = Vec::with_capacity(loads.len());
        for w in loads {
            let w = w / max_grip_force;
            if !kept.iter().any(|(v, _)| *v == w) {
                kept.push((w, true));
            }
        }
        Self::build(fingers, sq, &kept, Vec::new(), max_grip_force, opts)
    }

    /// The problem of `loads` (units of `max_grip_force`; `true`: a load the
    /// grip force is reported for) and the loads `scaled` from them.
    fn build(
        fingers: usize,
        sq: &Superquadric,
        loads: &[(Vector3<f64>, bool)],
        scaled: Vec<(usize, f64)>,
        max_grip_force: f64,
        opts: &HoldOptions,
    ) -> Result<Self> {
        crate::error::check_shape(sq)?;
        if fingers == 0 || fingers > MAX_FINGERS {
            return Err(invalid_arg(
                "fingers",
                format!("must be 1 to {MAX_FINGERS}, got {fingers}"),
            ));
        }
        let layout = Layout {
            contacts: fingers,
            tangential: opts.mu > 0.0,
            torsion: opts.torsional_friction > 0.0,
            loads: loads.len(),
        };
        let length = sq.scale.max();
        let torsion_scaled = opts.torsional_friction / length;
        let (nc, pc, nl) = (layout.contacts, layout.per_contact(), layout.loads);
        let zero_rows = 6 * nl;
        let nn_rows = nl * nc * layout.nonneg_per_contact();
        let soc_rows = if layout.tangential { 3 * nl * nc } else { 0 };
        let rows = zero_rows + nn_rows + soc_rows;
        let nonneg_row =
            |k: usize, i: usize| zero_rows + (k * nc + i) * layout.nonneg_per_contact();
        let soc_row = |k: usize, i: usize| zero_rows + nn_rows + 3 * (k * nc + i);

        // the sparsity pattern, column by column, rows ascending
        let mut colptr = Vec::with_capacity(layout.vars() + 1);
        let mut rowval = Vec::new();
        let mut nzval = Vec::new();
        let mut balance = Vec::with_capacity(nl * nc);
        let mut b = vec![0.0; rows];
        let mut q = vec![0.0; layout.vars()];
        colptr.push(0);
        for (k, (w, _)) in loads.iter().enumerate() {
            for i in 0..nc {
                balance.push(rowval.len());
                let nn = nonneg_row(k, i);
                // N: the whole balance (placeholder values, overwritten per grasp)
                for r in 0..6 {
                    rowval.push(6 * k + r);
                    nzval.push(1.0);
                }
                rowval.push(nn);
                nzval.push(1.0); // N ≤ 1
                b[nn] = 1.0;
                if layout.torsion {
                    // γN − τ ≥ 0, γN + τ ≥ 0
                    rowval.extend([nn + 1, nn + 2]);
                    nzval.extend([-torsion_scaled, -torsion_scaled]);
                }
                if !layout.tangential {
                    let r = nn + 1 + 2 * usize::from(layout.torsion);
                    rowval.push(r);
                    nzval.push(-1.0); // N ≥ 0
                } else {
                    rowval.push(soc_row(k, i));
                    nzval.push(-opts.mu); // (μN, T1, T2) ∈ SOC
                }
                colptr.push(rowval.len());
                if layout.tangential {
                    for t in 1..=2 {
                        for r in 0..6 {
                            rowval.push(6 * k + r);
                            nzval.push(1.0);
                        }
                        rowval.push(soc_row(k, i) + t);
                        nzval.push(-1.0);
                        colptr.push(rowval.len());
                    }
                }
                if layout.torsion {
                    for r in 3..6 {
                        rowval.push(6 * k + r);
                        nzval.push(1.0);
                    }
                    rowval.extend([nn + 1, nn + 2]);
                    nzval.extend([1.0, -1.0]);
                    colptr.push(rowval.len());
                }
            }
            // s_k: G x_k − s_k w_k = 0; the load passes through the centre of mass,
            // so only its force rows, all three kept (zeros too) for a fixed pattern
            for r in 0..3 {
                rowval.push(6 * k + r);
                nzval.push(-w[r]);
            }
            colptr.push(rowval.len());
            q[k * layout.per_load() + nc * pc] = -1.0;
        }
        let a = CscMatrix::new(rows, layout.vars(), colptr, rowval, nzval.clone());
        let p = CscMatrix::zeros((layout.vars(), layout.vars()));
        let mut cones = vec![
            SupportedConeT::ZeroConeT(zero_rows),
            SupportedConeT::NonnegativeConeT(nn_rows),
        ];
        if layout.tangential {
            cones.extend((0..nl * nc).map(|_| SupportedConeT::SecondOrderConeT(3)));
        }
        let settings = DefaultSettingsBuilder::default()
            .verbose(false)
            .presolve_enable(false)
            .input_sparse_dropzeros(false)
            .equilibrate_enable(false)
            .max_iter(100)
            .direct_solve_method("qdldl".to_string())
            .max_threads(1)
            .iterative_refinement_max_iter(3)
            .build()
            .map_err(|e| invalid_arg("solver settings", e.to_string()))?;
        let solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
            .map_err(|e| invalid_arg("holding problem", e.to_string()))?;
        Ok(Self {
            layout,
            solver,
            nzval,
            balance,
            weight_only: loads.iter().map(|(_, alone)| *alone).collect(),
            scaled,
            centre: Point3::from(sq.pose.translation.vector),
            length,
            mu: opts.mu,
            max_force: max_grip_force,
        })
    }

    /// How many contacts each grasp must give.
    pub fn fingers(&self) -> usize {
        self.layout.contacts
    }

    /// The grip force and holding margin of a grasp touching the object at
    /// `contacts` (object frame, one per finger, as [`object_contacts`] gives).
    ///
    /// An interior-point run that neither converges nor proves anything (a
    /// numerical failure) counts as not holding: margin 0, no grip force.
    ///
    /// # Errors
    /// [`Error::InvalidArgument`] for a number of contacts other than
    /// [`HoldSolver::fingers`] or a non-finite contact.
    pub fn solve(&mut self, contacts: &[Contact]) -> Result<Holding> {
        let l = self.layout;
        if contacts.len() != l.contacts {
            return Err(invalid_arg(
                "contacts",
                format!("expected {}, got {}", l.contacts, contacts.len()),
            ));
        }
        for (i, c) in contacts.iter().enumerate() {
            let finite = c
                .point
                .coords
                .iter()
                .chain(c.normal.iter())
                .all(|v| v.is_finite());
            if !finite {
                return Err(invalid_arg(
                    "contacts",
                    format!("contact {i} is not finite"),
                ));
            }
            let r = (c.point - self.centre) / self.length;
            let n = c.normal.into_inner();
            let (t1, t2) = tangents(&n);
            let (wn, w1, w2) = (wrench(&r, &n), wrench(&r, &t1), wrench(&r, &t2));
            for k in 0..l.loads {
                let mut at = self.balance[k * l.contacts + i];
                self.nzval[at..at + 6].copy_from_slice(&wn);
                at += 6 + 1 + 2 * usize::from(l.torsion) + 1;
                if l.tangential {
                    self.nzval[at..at + 6].copy_from_slice(&w1);
                    at += 7;
                    self.nzval[at..at + 6].copy_from_slice(&w2);
                    at += 7;
                }
                if l.torsion {
                    self.nzval[at..at + 3].copy_from_slice(&[n.x, n.y, n.z]);
                }
            }
        }
        self.solver
            .update_A(&self.nzval)
            .map_err(|e| invalid_arg("holding problem", e.to_string()))?;
        self.solver.solve();
        let sol = &self.solver.solution;
        if !matches!(
            sol.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            return Ok(Holding {
                grip_force: None,
                margin: 0.0,
            });
        }
        let s_col = l.contacts * l.per_contact();
        let scale = |k: usize| sol.x[k * l.per_load() + s_col].max(0.0);
        let (mut margin, mut weight) = (f64::INFINITY, f64::INFINITY);
        for k in 0..l.loads {
            let s = scale(k);
            margin = margin.min(s);
            if self.weight_only[k] {
                weight = weight.min(s);
            }
        }
        for &(k, factor) in &self.scaled {
            margin = margin.min(scale(k) / factor);
        }
        // below this the solver's tolerance, not the grasp, decides
        const HOLDS_NOTHING: f64 = 1e-7;
        let margin = if margin > HOLDS_NOTHING { margin } else { 0.0 };
        Ok(Holding {
            grip_force: (weight > HOLDS_NOTHING).then(|| self.max_force / weight),
            margin,
        })
    }
}

/// Hull vertices [`extreme_loads`] keeps at most: a timed motion's loads lie on
/// a smooth curve whose hull has dozens of vertices, and each costs the SOCP a
/// block.
pub const MAX_EXTREME_LOADS: usize = 16;

/// A few loads whose holding bounds the holding of all of `loads`: the margin
/// over them is at most the least over `loads`.
///
/// The force a grasp needs is a convex, positively homogeneous function of the
/// load, so its largest value over a polytope that contains the loads is at one
/// of the polytope's vertices. That polytope is the loads' convex hull where it
/// has at most [`MAX_EXTREME_LOADS`] vertices (then the margin is exactly the
/// least over the loads); else the hull of that many of its vertices, each
/// next one the vertex farthest outside the hull of those before, grown about
/// their centroid just enough to contain every other vertex (in the loads'
/// whitened frame; the growth scales only the loads' spread about their mean,
/// and a hull that would need growing by more than half is not used).
/// Loads too close to a plane or a line for a hull give the corners of their
/// bounding box instead, which contain them too.
pub fn extreme_loads(loads: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let finite: Vec<Vector3<f64>> = loads
        .iter()
        .filter(|w| w.iter().all(|v| v.is_finite()))
        .copied()
        .collect();
    if finite.len() <= 8 {
        return finite;
    }
    match hull_of(&finite) {
        Some((vertices, _)) if vertices.len() <= MAX_EXTREME_LOADS => vertices,
        Some((vertices, _)) => fewer_vertices(&vertices).unwrap_or(vertices),
        None => box_corners(&finite),
    }
}

/// A convex hull: its vertices and its triangles (indices into them).
type Hull = (Vec<Vector3<f64>>, Vec<[u32; 3]>);

/// The convex hull of `points`, if they span a volume.
fn hull_of(points: &[Vector3<f64>]) -> Option<Hull> {
    let pts: Vec<parry3d_f64::math::Vector> = points
        .iter()
        .map(|p| parry3d_f64::math::Vector::new(p.x, p.y, p.z))
        .collect();
    let (vertices, triangles) = parry3d_f64::transformation::try_convex_hull(&pts).ok()?;
    (vertices.len() >= 4 && !triangles.is_empty()).then(|| {
        (
            vertices
                .into_iter()
                .map(|v| Vector3::new(v.x, v.y, v.z))
                .collect(),
            triangles,
        )
    })
}

/// The most [`fewer_vertices`] grows its hull; a hull that needs more is too
/// poor a stand-in, and every vertex is solved instead.
const MAX_GROWTH: f64 = 1.5;

/// [`MAX_EXTREME_LOADS`] of the hull's `vertices`, grown about their centroid
/// until their hull contains every vertex; `None` if they do not span a volume
/// or need growing by more than [`MAX_GROWTH`]. The choice and the growth are
/// made with the vertices whitened (their principal axes scaled to unit
/// spread): a motion's loads are often a thin, long set, and growing it by the
/// same factor along its length as across would loosen it far more than the
/// thin direction needs. The vertices are chosen greedily: from the four
/// farthest apart, each next one is the vertex that lies farthest outside the
/// hull of those chosen (in the growth it would need).
fn fewer_vertices(vertices: &[Vector3<f64>]) -> Option<Vec<Vector3<f64>>> {
    let n = vertices.len() as f64;
    let mean = vertices.iter().sum::<Vector3<f64>>() / n;
    let cov = vertices
        .iter()
        .map(|v| (v - mean) * (v - mean).transpose())
        .sum::<nalgebra::Matrix3<f64>>()
        / n;
    let eig = nalgebra::SymmetricEigen::new(cov);
    let spread = eig.eigenvalues.map(|l| l.max(0.0).sqrt());
    let widest = spread.max();
    if !(widest.is_finite() && widest > 0.0) {
        return None;
    }
    // a flat direction keeps a thousandth of the widest spread: rounding there is no shape
    let spread = spread.map(|s| s.max(1e-3 * widest));
    let axes = eig.eigenvectors;
    let white: Vec<Vector3<f64>> = vertices
        .iter()
        .map(|v| (axes.transpose() * (v - mean)).component_div(&spread))
        .collect();
    let far = |p: &Vector3<f64>, q: &Vector3<f64>| (p - q).norm_squared();
    let origin = Vector3::zeros();
    let first = (0..white.len())
        .max_by(|&i, &j| far(&white[i], &origin).total_cmp(&far(&white[j], &origin)))?;
    let mut chosen = vec![first];
    let mut gap: Vec<f64> = white.iter().map(|v| far(v, &white[first])).collect();
    while chosen.len() < 4 {
        let next = (0..white.len()).max_by(|&i, &j| gap[i].total_cmp(&gap[j]))?;
        chosen.push(next);
        for (g, v) in gap.iter_mut().zip(&white) {
            *g = g.min(far(v, &white[next]));
        }
    }
    loop {
        let kept: Vec<Vector3<f64>> = chosen.iter().map(|&i| white[i]).collect();
        let (hull, triangles) = hull_of(&kept)?;
        let centre = hull.iter().sum::<Vector3<f64>>() / hull.len() as f64;
        // the growth each vertex needs to be inside every face's plane
        let faces: Vec<(Vector3<f64>, f64)> = triangles
            .iter()
            .filter_map(|t| {
                let [a, b, c] = t.map(|i| hull[i as usize]);
                let n = (b - a).cross(&(c - a));
                let h = n.dot(&(a - centre));
                (h.abs() > 1e-300).then(|| if h < 0.0 { (-n, -h) } else { (n, h) })
            })
            .collect();
        let need = |v: &Vector3<f64>| {
            faces
                .iter()
                .map(|(n, h)| n.dot(&(v - centre)) / h)
                .fold(1.0_f64, f64::max)
        };
        let (worst, grow) = white
            .iter()
            .enumerate()
            .map(|(i, v)| (i, need(v)))
            .max_by(|x, y| x.1.total_cmp(&y.1))?;
        if grow <= 1.0 + 1e-12 || chosen.len() >= MAX_EXTREME_LOADS || chosen.contains(&worst) {
            if grow > MAX_GROWTH {
                return None;
            }
            return Some(
                hull.iter()
                    .map(|p| axes * (centre + (p - centre) * grow).component_mul(&spread) + mean)
                    .collect(),
            );
        }
        chosen.push(worst);
    }
}

/// The eight corners of the points' bounding box (fewer where it is flat).
fn box_corners(points: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
    let (lo, hi) = points.iter().fold(
        (
            Vector3::repeat(f64::INFINITY),
            Vector3::repeat(f64::NEG_INFINITY),
        ),
        |(lo, hi), p| (lo.inf(p), hi.sup(p)),
    );
    let mut corners: Vec<Vector3<f64>> = Vec::with_capacity(8);
    for c in 0..8 {
        let v = Vector3::from_fn(|k, _| if c >> k & 1 == 0 { lo[k] } else { hi[k] });
        if !corners.contains(&v) {
            corners.push(v);
        }
    }
    corners
}

/// Convenience: the holding of one closed grasp, building the solver for it
/// (a loop over grasps should keep one [`HoldSolver`] instead).
///
/// # Errors
/// As [`HoldSolver::new`] and [`HoldSolver::solve`]; [`Error::InvalidHand`] if
/// the hand has no [`crate::Hand::max_grip_force`].
pub fn holding(
    hand: &crate::Hand,
    sq: &Superquadric,
    closure: &Closure,
    object_to_tcp: &Isometry3<f64>,
    orientations: &[UnitQuaternion<f64>],
    opts: &HoldOptions,
) -> Result<Holding> {
    let limit = grip_limit(hand)?;
    let mut solver = HoldSolver::new(closure.fingers, sq, orientations, limit, opts)?;
    let contacts = object_contacts(closure, object_to_tcp);
    solver.solve(&contacts[..closure.fingers.min(MAX_FINGERS)])
}

/// The hand's grip-force limit, or the error saying the hand file lacks it.
///
/// # Errors
/// [`Error::InvalidHand`] naming `max_grip_force`.
pub fn grip_limit(hand: &crate::Hand) -> Result<f64> {
    hand.max_grip_force.ok_or_else(|| Error::InvalidHand {
        hand: hand.name.clone(),
        reason: "no `max_grip_force` (N per finger): the holding check needs the hand's \
                 grip-force limit; add it to the hand file or set min_holding_margin = 0"
            .into(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tangents_are_an_orthonormal_right_handed_frame() {
        for n in [
            Vector3::x(),
            -Vector3::y(),
            Vector3::z(),
            Vector3::new(0.3, -0.5, 0.8).normalize(),
            Vector3::new(-0.7, 0.7, 0.1).normalize(),
        ] {
            let (a, b) = tangents(&n);
            assert!(a.dot(&n).abs() < 1e-12 && b.dot(&n).abs() < 1e-12 && a.dot(&b).abs() < 1e-12);
            assert!((a.norm() - 1.0).abs() < 1e-12 && (b.norm() - 1.0).abs() < 1e-12);
            assert!((a.cross(&b) - n).norm() < 1e-12);
        }
    }
}
