//! Issue 19's closed forms for the holding SOCP: an antipodal pinch on a box,
//! the same pinch slid along a 30 cm bar until torsional friction gives out,
//! two fingers on a sphere 40° off the antipodal line, and frictionless
//! contacts that hold only when they cage the object from below.
mod common;
use common::*;

use grasp_gen::hold::{object_contacts, Contact, HoldOptions, HoldSolver, Holding, GRAVITY};
use grasp_gen::{Closure, Hand};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use rand::{Rng, SeedableRng};
use sq_fit::Superquadric;

const FMAX: f64 = 70.0;

fn upright() -> [UnitQuaternion<f64>; 1] {
    [UnitQuaternion::identity()]
}

/// The weight alone (no acceleration envelope), so the closed forms are statics.
fn statics(mu: f64) -> HoldOptions {
    HoldOptions {
        mu,
        acceleration: 0.0,
        ..HoldOptions::default()
    }
}

/// The Franka hand from above (approach −z), closing along the object's `y`,
/// TCP at `(x, 0, z)` in the object frame; the closed grasp's pose and closure.
fn pinch_from_above(sq: &Superquadric, x: f64, z: f64) -> (Isometry3<f64>, Closure) {
    let rot = UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0)
        * UnitQuaternion::from_euler_angles(0.0, 0.0, std::f64::consts::FRAC_PI_2);
    let tcp = Isometry3::from_parts(Translation3::new(x, 0.0, z), rot);
    Hand::franka().close(sq, &tcp, 0.003).unwrap()
}

fn solve(sq: &Superquadric, pose: &Isometry3<f64>, c: &Closure, opts: &HoldOptions) -> Holding {
    let mut s = HoldSolver::new(c.fingers, sq, &upright(), FMAX, opts).unwrap();
    let contacts = object_contacts(c, pose);
    s.solve(&contacts[..c.fingers]).unwrap()
}

#[test]
fn the_closing_gives_contacts_on_the_faces_with_inward_gradient_normals() {
    let sq = boxy([0.08, 0.05, 0.12]);
    let (pose, c) = pinch_from_above(&sq, 0.01, 0.04);
    assert_eq!(c.fingers, 2);
    let contacts = object_contacts(&c, &pose);
    for k in &contacts[..2] {
        // on a y face, pushing into the box, the patch centred on the finger
        assert!((k.point.y.abs() - 0.025).abs() < 1e-5, "{k:?}");
        // (the ε = 0.1 box rounds off towards its top: a 1e-4 rad tilt at 38 mm of 60)
        assert!((k.normal.y + k.point.y.signum()).abs() < 1e-6, "{k:?}");
        assert!(
            k.normal
                .into_inner()
                .angle(&(-Vector3::y() * k.point.y.signum()))
                < 1e-3
        );
        assert!((k.point.x - 0.01).abs() < 1e-9, "{k:?}");
        assert!(k.point.z < 0.06 && k.point.z > 0.06 - 0.03, "{k:?}");
    }
}

/// A box 4 cm high pinched from above with the pad's sample lines at
/// `z = −15, 0, +15 mm`: the patch is centred on the centre of mass's height,
/// where the ε = 0.1 box's side faces are flat to machine precision.
fn low_box_pinch() -> (Superquadric, Isometry3<f64>, Closure) {
    let sq = boxy([0.08, 0.05, 0.04]);
    let (pose, c) = pinch_from_above(&sq, 0.0, -0.006);
    for k in &object_contacts(&c, &pose)[..2] {
        assert!(k.point.coords.xz().norm() < 1e-12, "{k:?}");
        assert!((k.normal.y.abs() - 1.0).abs() < 1e-15, "{k:?}");
    }
    (sq, pose, c)
}

#[test]
fn antipodal_pinch_on_a_box_needs_m_g_over_two_mu() {
    let (sq, pose, c) = low_box_pinch();
    for (mu, mass) in [(0.3, 0.25), (0.5, 0.4), (0.8, 1.3)] {
        let opts = HoldOptions {
            mass: Some(mass),
            ..statics(mu)
        };
        let h = solve(&sq, &pose, &c, &opts);
        let need = mass * GRAVITY / (2.0 * mu);
        let grip = h.grip_force.unwrap();
        assert!((grip - need).abs() < 1e-6, "mu {mu}: {grip} vs {need}");
        // no envelope: the load can grow until the needed force reaches the limit
        assert!((h.margin - FMAX / need).abs() < 1e-6 * FMAX / need, "{h:?}");
    }
    // the mass from the superquadric's volume and the density
    let h = solve(&sq, &pose, &c, &statics(0.5));
    let mass = sq.volume() * 600.0;
    assert!((h.grip_force.unwrap() - mass * GRAVITY).abs() < 1e-6);
}

#[test]
fn the_envelope_lowers_the_margin_by_its_worst_vertex() {
    // contacts at the centre of mass's height: the worst vertex is the upward
    // acceleration for μ < 0.5, N = m (g + A) / (2 μ)
    let sq = boxy([0.08, 0.05, 0.12]);
    let contacts = [
        Contact::on(&sq, Point3::new(0.0, -0.025, 0.0)),
        Contact::on(&sq, Point3::new(0.0, 0.025, 0.0)),
    ];
    let (mu, mass, a) = (0.4, 0.5, 3.0);
    let opts = HoldOptions {
        mu,
        mass: Some(mass),
        acceleration: a,
        ..HoldOptions::default()
    };
    let mut s = HoldSolver::new(2, &sq, &upright(), FMAX, &opts).unwrap();
    let h = s.solve(&contacts).unwrap();
    let worst = mass * (GRAVITY + a) / (2.0 * mu);
    assert!(
        (h.margin - FMAX / worst).abs() < 1e-6 * FMAX / worst,
        "{h:?}"
    );
    assert!((h.grip_force.unwrap() - mass * GRAVITY / (2.0 * mu)).abs() < 1e-6);
}

#[test]
fn a_pinch_slid_along_a_bar_fails_once_the_torque_exceeds_torsional_friction() {
    // 30 cm bar lying along x, 5 cm square section, mass from the density
    let bar = boxy([0.30, 0.05, 0.05]);
    let mass = bar.volume() * 600.0;
    let (mu, gamma) = (0.5, 0.003);
    let opts = HoldOptions {
        torsional_friction: gamma,
        ..statics(mu)
    };
    // two fingers, each resisting γ N about the closing line: m g d ≤ 2 γ F_max
    let threshold = 2.0 * gamma * FMAX / (mass * GRAVITY);
    assert!(threshold > 0.03 && threshold < 0.13, "{threshold}");
    for d in [0.0, 0.03, threshold - 0.005, threshold + 0.005, 0.11] {
        let (pose, c) = pinch_from_above(&bar, d, 0.005);
        let h = solve(&bar, &pose, &c, &opts);
        let x = object_contacts(&c, &pose)[0].point.x;
        assert!((x - d).abs() < 1e-9);
        let need = (mass * GRAVITY / (2.0 * mu)).max(mass * GRAVITY * d / (2.0 * gamma));
        let grip = h.grip_force.unwrap();
        // towards the bar's ends its ε = 0.1 faces begin to round off (the normal
        // tilts by (x/a)^19 b/a, 2e-5 rad at 9 cm), which the closed form ignores
        let tol = if d <= 0.05 { 1e-6 } else { 1e-4 };
        assert!((grip - need).abs() < tol * need, "d {d}: {grip} vs {need}");
        assert!(
            (h.margin - FMAX / need).abs() < tol * FMAX / need,
            "d {d}: {h:?}"
        );
        assert_eq!(h.margin >= 1.0, d <= threshold, "d {d}: {h:?}");
    }
    // without torsional friction no grasp off the centre of mass holds
    let (pose, c) = pinch_from_above(&bar, 0.03, 0.005);
    let h = solve(
        &bar,
        &pose,
        &c,
        &HoldOptions {
            torsional_friction: 0.0,
            ..opts.clone()
        },
    );
    assert_eq!(h.margin, 0.0, "{h:?}");
    assert_eq!(h.grip_force, None);
    let (pose, c) = pinch_from_above(&bar, 0.0, 0.005);
    let h = solve(
        &bar,
        &pose,
        &c,
        &HoldOptions {
            torsional_friction: 0.0,
            ..opts
        },
    );
    assert!((h.grip_force.unwrap() - mass * GRAVITY / (2.0 * mu)).abs() < 1e-6);
}

/// Two contacts on a ball of radius `r`, in the vertical `xz` plane, each normal
/// `off` radians from the line joining them (horizontal, above the centre for
/// `above`, below it otherwise).
fn flank_pinch(ball: &Superquadric, off: f64, above: bool) -> [Contact; 2] {
    let r = ball.scale.x;
    let half = std::f64::consts::FRAC_PI_2 - off; // half the central angle
    let z = if above {
        r * half.cos()
    } else {
        -r * half.cos()
    };
    [
        Contact::on(ball, Point3::new(-r * half.sin(), 0.0, z)),
        Contact::on(ball, Point3::new(r * half.sin(), 0.0, z)),
    ]
}

fn ball() -> Superquadric {
    Superquadric::new(Isometry3::identity(), Vector3::repeat(0.035), [1.0, 1.0]).unwrap()
}

#[test]
fn two_fingers_forty_degrees_off_the_antipodal_line_need_mu_above_tan_forty() {
    let ball = ball();
    let off = 40f64.to_radians();
    let contacts = flank_pinch(&ball, off, true);
    // the normals come from the gradient: 40° off the line between the contacts
    let line = (contacts[1].point - contacts[0].point).normalize();
    assert!((contacts[0].normal.dot(&line) - off.cos()).abs() < 1e-12);
    let mass = 0.058;
    for (mu, holds) in [(1.0, true), (0.5, false), (0.85, true), (0.83, false)] {
        let opts = HoldOptions {
            mass: Some(mass),
            ..statics(mu)
        };
        let mut s = HoldSolver::new(2, &ball, &upright(), FMAX, &opts).unwrap();
        let h = s.solve(&contacts).unwrap();
        assert_eq!(h.margin >= 1.0, holds, "mu {mu}: {h:?}");
        if holds {
            // full friction up the cone: 2 N (μ cos 40° − sin 40°) = m g
            let need = mass * GRAVITY / (2.0 * (mu * off.cos() - off.sin()));
            let grip = h.grip_force.unwrap();
            assert!(
                (grip - need).abs() < 1e-6 * need,
                "mu {mu}: {grip} vs {need}"
            );
        } else {
            assert_eq!(h.margin, 0.0, "mu {mu}: {h:?}");
            assert_eq!(h.grip_force, None);
        }
    }
}

#[test]
fn zero_friction_holds_only_contacts_that_cage_the_object_from_below() {
    let frictionless = HoldOptions {
        mu: 0.0,
        torsional_friction: 0.0,
        mass: Some(0.3),
        acceleration: 0.0,
        ..HoldOptions::default()
    };
    // an antipodal pinch on a box's sides: nothing holds the weight
    let (sq, pose, c) = low_box_pinch();
    let h = solve(&sq, &pose, &c, &frictionless);
    assert_eq!((h.margin, h.grip_force), (0.0, None));
    // on a ball: contacts above the centre push it down, below it they carry it
    let ball = ball();
    let mut s = HoldSolver::new(2, &ball, &upright(), FMAX, &frictionless).unwrap();
    let off = 40f64.to_radians();
    let h = s.solve(&flank_pinch(&ball, off, true)).unwrap();
    assert_eq!((h.margin, h.grip_force), (0.0, None));
    let h = s.solve(&flank_pinch(&ball, off, false)).unwrap();
    let need = 0.3 * GRAVITY / (2.0 * off.sin());
    assert!((h.grip_force.unwrap() - need).abs() < 1e-6 * need, "{h:?}");
    // three random contacts on the ball: they hold iff the upward direction lies
    // in the cone of their normals (all pass through the centre: no torque)
    let mut s3 = HoldSolver::new(3, &ball, &upright(), FMAX, &frictionless).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(19);
    let (mut held, mut dropped) = (0, 0);
    while held + dropped < 60 {
        let contacts: Vec<Contact> = (0..3)
            .map(|_| {
                let v = Vector3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..0.6),
                )
                .normalize();
                Contact::on(&ball, Point3::from(v * 0.035))
            })
            .collect();
        let m = nalgebra::Matrix3::from_columns(&[
            contacts[0].normal.into_inner(),
            contacts[1].normal.into_inner(),
            contacts[2].normal.into_inner(),
        ]);
        let Some(coef) = m.try_inverse().map(|inv| inv * Vector3::z()) else {
            continue;
        };
        // far from the boundary, where the solver's tolerance cannot decide
        if coef.min().abs() < 0.05 * coef.abs().max() || m.determinant().abs() < 0.05 {
            continue;
        }
        let h = s3.solve(&contacts).unwrap();
        if coef.min() > 0.0 {
            held += 1;
            let need = 0.3 * GRAVITY * coef.max();
            let grip = h.grip_force.unwrap();
            assert!(
                (grip - need).abs() < 1e-5 * need,
                "{coef:?}: {grip} vs {need}"
            );
        } else {
            dropped += 1;
            assert_eq!(h.margin, 0.0, "{coef:?}: {h:?}");
        }
    }
    assert!(held >= 5 && dropped >= 5, "held {held}, dropped {dropped}");
}

#[test]
fn bad_options_and_contacts_are_errors_naming_the_value() {
    let sq = boxy([0.08, 0.05, 0.12]);
    for (opts, key) in [
        (
            HoldOptions {
                mu: -0.1,
                ..HoldOptions::default()
            },
            "mu",
        ),
        (
            HoldOptions {
                mu: f64::NAN,
                ..HoldOptions::default()
            },
            "mu",
        ),
        (
            HoldOptions {
                density: 0.0,
                ..HoldOptions::default()
            },
            "density",
        ),
        (
            HoldOptions {
                mass: Some(-1.0),
                ..HoldOptions::default()
            },
            "mass",
        ),
        (
            HoldOptions {
                torsional_friction: f64::INFINITY,
                ..HoldOptions::default()
            },
            "torsional_friction",
        ),
    ] {
        let e = HoldSolver::new(2, &sq, &upright(), FMAX, &opts).unwrap_err();
        assert!(e.to_string().contains(key), "{e}");
    }
    let e = HoldSolver::new(2, &sq, &upright(), 0.0, &HoldOptions::default()).unwrap_err();
    assert!(e.to_string().contains("max_grip_force"), "{e}");
    let mut s = HoldSolver::new(2, &sq, &upright(), FMAX, &HoldOptions::default()).unwrap();
    let one = [Contact::on(&sq, Point3::new(0.0, 0.025, 0.0))];
    assert!(s.solve(&one).is_err());
    assert!(Contact::new(Point3::origin(), Vector3::zeros()).is_err());
    // a hand without a force limit cannot be checked
    let hand = Hand {
        max_grip_force: None,
        ..Hand::franka()
    };
    let e = grasp_gen::hold::grip_limit(&hand).unwrap_err().to_string();
    assert!(
        e.contains("max_grip_force") && e.contains("franka_hand"),
        "{e}"
    );
    assert_eq!(grasp_gen::hold::grip_limit(&Hand::franka()).unwrap(), 70.0);
}

#[test]
fn evaluation_rejects_what_cannot_hold_and_keeps_the_ranking_of_the_rest() {
    let hand = Hand::franka();
    let sq = cracker();
    let w = world(&[]);
    let ctx = grasp_gen::Context {
        start: &w,
        goal: &w,
        object_start: resting(0.45, 0.25, 0.105),
        object_goal: resting(0.55, -0.1, 0.105),
    };
    let gopts = grasp_gen::GenerateOptions {
        spacing: 0.03,
        ..Default::default()
    };
    let c = grasp_gen::generate(&hand, &sq, &gopts).unwrap();
    let light = grasp_gen::evaluate(&c, &hand, &sq, &ctx, &cracker_opts()).unwrap();
    // the same box at 1.2 kg (the default 600 kg/m³): grasps far from its centre
    // of mass, which only torsional friction can keep from pivoting, go
    let heavy = HoldOptions {
        mass: Some(1.2),
        ..HoldOptions::default()
    };
    let opts = grasp_gen::EvalOptions {
        hold: Some(heavy.clone()),
        ..Default::default()
    };
    let set = grasp_gen::evaluate(&c, &hand, &sq, &ctx, &opts).unwrap();
    assert!(
        set.rejected.cannot_hold > light.rejected.cannot_hold,
        "{}",
        set.summary()
    );
    assert!(!set.is_empty(), "{}", set.summary());
    assert_eq!(set.len() + set.rejected.total(), c.len());
    assert_eq!(
        set.rejected.count(grasp_gen::Reason::CannotHold),
        set.rejected.cannot_hold
    );
    // each dropped candidate once, with its pose and the reason it is counted under
    let mut seen: Vec<usize> = set.rejects.iter().map(|r| r.index).collect();
    seen.extend(set.grasps.iter().map(|g| g.index));
    seen.sort_unstable();
    assert_eq!(seen, (0..c.len()).collect::<Vec<_>>());
    for (reason, n) in set.rejected.counts() {
        let listed = set.rejects.iter().filter(|r| r.reason == reason);
        assert_eq!(listed.clone().count(), n, "{reason:?}");
        for r in listed {
            assert_eq!(r.object_to_tcp, c[r.index].object_to_tcp);
        }
    }
    // the kept grasps hold with the margin and keep their order from the light run
    let kept: Vec<usize> = set.grasps.iter().map(|g| g.index).collect();
    let light_order: Vec<usize> = light
        .grasps
        .iter()
        .map(|g| g.index)
        .filter(|i| kept.contains(i))
        .collect();
    assert_eq!(kept, light_order);
    let mut solver = HoldSolver::new(
        2,
        &sq,
        &[ctx.object_start.rotation, ctx.object_goal.rotation],
        70.0,
        &heavy,
    )
    .unwrap();
    for g in &set.grasps {
        let h = g.holding.unwrap();
        assert!(h.margin >= 1.5, "{h:?}");
        let cand = &c[g.index];
        let k = object_contacts(cand.closure.as_ref().unwrap(), &cand.object_to_tcp);
        assert_eq!(solver.solve(&k[..2]).unwrap(), h);
    }
    // a rejected one is held off its centre of mass: the light box keeps it
    let dropped: Vec<&grasp_gen::RankedGrasp> = light
        .grasps
        .iter()
        .filter(|g| !kept.contains(&g.index))
        .collect();
    assert!(!dropped.is_empty());
    for g in dropped {
        let cand = &c[g.index];
        let k = object_contacts(cand.closure.as_ref().unwrap(), &cand.object_to_tcp);
        let h = solver.solve(&k[..2]).unwrap();
        assert!(h.margin < 1.5, "{h:?}");
        let mid = nalgebra::center(&k[0].point, &k[1].point);
        assert!(
            mid.coords.norm() > 0.03,
            "held {:.3} m off the centre: {h:?}",
            mid.coords.norm()
        );
    }
    // without the check nothing is computed and nothing rejected for it
    let none = grasp_gen::EvalOptions {
        hold: None,
        ..Default::default()
    };
    let set = grasp_gen::evaluate(&c, &hand, &sq, &ctx, &none).unwrap();
    assert_eq!(set.rejected.cannot_hold, 0);
    assert!(set.grasps.iter().all(|g| g.holding.is_none()));
    assert!(set.len() >= light.len());
    // a hand without a grip-force limit is an error while the check is on
    let bare = Hand {
        max_grip_force: None,
        ..hand
    };
    let e = grasp_gen::evaluate(&c, &bare, &sq, &ctx, &cracker_opts()).unwrap_err();
    assert!(e.to_string().contains("max_grip_force"), "{e}");
}

/// The envelope's margin is the least of its seven loads' own programs: each
/// vertex `a` solved alone as a weight-only problem, its gravity turned to
/// `ẑ + a/g` and the mass scaled by `|ẑ + a/g|`. This is what the solver's
/// shortcut for the vertical vertices (the weight's margin over `1 ± A/g`)
/// must give, on every seventh closing grasp of the YCB cracker box, upright and
/// tilted, at 0.3 g and at 1.5 g (where the downward vertex pulls the object up).
#[test]
fn the_envelope_margin_is_the_least_of_its_vertices_solved_one_by_one() {
    let hand = Hand::franka();
    let sq = cracker();
    let cands = grasp_gen::generate(&hand, &sq, &grasp_gen::GenerateOptions::default()).unwrap();
    let closed: Vec<_> = cands
        .iter()
        .filter_map(|c| c.closure.as_ref().ok().map(|cl| (c.object_to_tcp, *cl)))
        .step_by(7)
        .collect();
    assert!(closed.len() > 30, "{}", closed.len());
    let mass = 1.2;
    for (k, held_as) in [0.3, 1.5].into_iter().flat_map(|k| {
        [
            UnitQuaternion::identity(),
            UnitQuaternion::from_euler_angles(0.5, -0.3, 1.1),
        ]
        .map(|q| (k, q))
    }) {
        let a = k * GRAVITY;
        let opts = HoldOptions {
            mass: Some(mass),
            acceleration: a,
            ..HoldOptions::default()
        };
        let mut envelope = HoldSolver::new(2, &sq, &[held_as], FMAX, &opts).unwrap();
        // one weight-only solver per vertex (and the weight itself)
        let mut vertices: Vec<HoldSolver> = std::iter::once(Vector3::z())
            .chain(
                (0..3)
                    .flat_map(|i| [1.0, -1.0].map(|sign| Vector3::z() + Vector3::ith(i, sign * k))),
            )
            .map(|g| {
                // the orientation whose gravity, in the object frame, points along
                // the vertex's load: held_as⁻¹ ĝ
                let along = held_as.inverse_transform_vector(&g.normalize());
                let turned = UnitQuaternion::rotation_between(&along, &Vector3::z())
                    .unwrap_or_else(|| {
                        UnitQuaternion::from_euler_angles(std::f64::consts::PI, 0.0, 0.0)
                    });
                let single = HoldOptions {
                    mass: Some(mass * g.norm()),
                    acceleration: 0.0,
                    ..HoldOptions::default()
                };
                HoldSolver::new(2, &sq, &[turned], FMAX, &single).unwrap()
            })
            .collect();
        let mut held = 0;
        for (pose, cl) in &closed {
            let c = object_contacts(cl, pose);
            let h = envelope.solve(&c[..2]).unwrap();
            let least = vertices
                .iter_mut()
                .map(|v| v.solve(&c[..2]).unwrap().margin)
                .fold(f64::INFINITY, f64::min);
            assert!(
                (h.margin - least).abs() <= 1e-5 * least.max(1.0),
                "margin {} against the vertices' least {least}",
                h.margin
            );
            held += usize::from(h.margin >= 1.5);
        }
        // at 0.3 g the grasps are not all of one verdict: the comparison sees both
        if k < 1.0 {
            assert!(
                held > 0 && held < closed.len(),
                "{held} of {}",
                closed.len()
            );
        }
    }
}

/// A timed motion's loads: the weight turning with the object and its
/// acceleration along the path (a seeded random walk, up to 1 g; the box at
/// 0.4 kg). The margin over the vertices of their convex hull is the margin over
/// every load solved on its own, and the grip force the most demanding needs;
/// the few loads `extreme_loads` keeps give at most that margin, and not much
/// less (under 12 %, 8 % seen) though the load here wanders over a whole g in
/// every direction: a timed motion's loads lie on a smooth curve, and on the
/// demo's the margin falls by 0.75 %.
#[test]
fn the_margin_over_a_motions_loads_is_the_margin_over_their_hull_vertices() {
    use grasp_gen::hold::extreme_loads;
    let hand = Hand::franka();
    let sq = cracker();
    let cands = grasp_gen::generate(&hand, &sq, &grasp_gen::GenerateOptions::default()).unwrap();
    let closed: Vec<_> = cands
        .iter()
        .filter_map(|c| c.closure.as_ref().ok().map(|cl| (c.object_to_tcp, *cl)))
        .step_by(23)
        .collect();
    assert!(closed.len() > 10, "{}", closed.len());
    let opts = HoldOptions {
        mass: Some(0.4),
        ..HoldOptions::default()
    };
    let weight = 0.4 * GRAVITY;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(19);
    let mut a: Vector3<f64> = Vector3::zeros();
    let mut tilt: Vector3<f64> = Vector3::zeros();
    let loads: Vec<Vector3<f64>> = (0..120)
        .map(|_| {
            let step: Vector3<f64> = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            a = (a + step).cap_magnitude(GRAVITY);
            let turn: Vector3<f64> = Vector3::from_fn(|_, _| rng.random_range(-1.0..1.0));
            tilt = (tilt + 0.01 * turn).cap_magnitude(0.3);
            let to_object = UnitQuaternion::from_scaled_axis(tilt).inverse();
            to_object * (Vector3::z() * weight + a * 0.4)
        })
        .collect();
    // the whole hull and the few extreme_loads keeps of it
    let hull_vertices = {
        let pts: Vec<parry3d_f64::math::Vector> = loads
            .iter()
            .map(|w| parry3d_f64::math::Vector::new(w.x, w.y, w.z))
            .collect();
        let (v, _) = parry3d_f64::transformation::try_convex_hull(&pts).unwrap();
        v.into_iter()
            .map(|v| Vector3::new(v.x, v.y, v.z))
            .collect::<Vec<_>>()
    };
    let extreme = extreme_loads(&loads);
    println!(
        "{} of {} loads are hull vertices, {} kept",
        hull_vertices.len(),
        loads.len(),
        extreme.len()
    );
    assert!(hull_vertices.len() > grasp_gen::hold::MAX_EXTREME_LOADS);
    assert_eq!(extreme.len(), grasp_gen::hold::MAX_EXTREME_LOADS);
    let mut whole = HoldSolver::for_loads(2, &sq, &hull_vertices, FMAX, &opts).unwrap();
    let mut hull = HoldSolver::for_loads(2, &sq, &extreme, FMAX, &opts).unwrap();
    let mut one: Vec<HoldSolver> = loads
        .iter()
        .map(|w| HoldSolver::for_loads(2, &sq, &[*w], FMAX, &opts).unwrap())
        .collect();
    let (mut holding, mut failing) = (0, 0);
    for (pose, cl) in &closed {
        let c = object_contacts(cl, pose);
        let h = whole.solve(&c[..2]).unwrap();
        let singles: Vec<Holding> = one.iter_mut().map(|s| s.solve(&c[..2]).unwrap()).collect();
        let least = singles
            .iter()
            .map(|s| s.margin)
            .fold(f64::INFINITY, f64::min);
        assert!(
            (h.margin - least).abs() <= 1e-5 * least.max(1.0),
            "hull margin {} against the loads' least {least}",
            h.margin
        );
        // the few: never more than the loads' least, and not much less
        let few = hull.solve(&c[..2]).unwrap().margin;
        assert!(
            few <= least * (1.0 + 1e-6) + 1e-9 && few >= 0.88 * least,
            "{few} from the kept loads against the loads' least {least}"
        );
        if let Some(f) = h.grip_force {
            let most = singles
                .iter()
                .filter_map(|s| s.grip_force)
                .fold(0.0_f64, f64::max);
            assert!((f - most).abs() <= 1e-4 * most, "grip {f} vs {most}");
        }
        holding += usize::from(h.margin >= 1.5);
        failing += usize::from(h.margin < 1.5);
    }
    // the comparison sees grasps of both verdicts
    assert!(holding > 0 && failing > 0, "{holding} hold, {failing} fail");
}

/// Loads on a line or a plane have no hull: the corners of their box stand in,
/// which hold them all: the margin over the corners is at most the loads' own.
#[test]
fn flat_load_sets_are_bounded_by_their_box() {
    use grasp_gen::hold::extreme_loads;
    let line: Vec<Vector3<f64>> = (0..20)
        .map(|k| Vector3::new(0.0, 0.0, 10.0 + 0.1 * f64::from(k)))
        .collect();
    let ext = extreme_loads(&line);
    let (lo, hi) = (
        ext.iter().map(|v| v.z).fold(f64::INFINITY, f64::min),
        ext.iter().map(|v| v.z).fold(0.0, f64::max),
    );
    assert_eq!((lo, hi), (10.0, 11.9));
    assert!(ext.len() <= 8);
    let few = [Vector3::z(), Vector3::x()];
    assert_eq!(extreme_loads(&few), few.to_vec());
}
