//! The method on small systems whose roots and steps are known.

use core::cell::Cell;

use super::*;

/// F(u) = (u0^2 - 4, u1 - u0, u2 - target) with an optional limit on the step of u0, recording
/// the unknowns of its evaluations.
struct Toy {
    target: f64,
    /// Largest |d u0| of one step (infinite: none).
    max_u0_step: f64,
    /// Whether `converged_when_stalled` accepts.
    accept_stalled: bool,
    /// Evaluations with the Jacobian, and without.
    exact: Cell<u32>,
    values: Cell<u32>,
    /// u of the second evaluation (the first trial point).
    first_trial: Cell<Option<[f64; 3]>>,
    /// A constant added to the first residual's square (no root for > 0).
    offset: f64,
}

impl Toy {
    fn new(target: f64) -> Self {
        Toy {
            target,
            max_u0_step: f64::INFINITY,
            accept_stalled: false,
            exact: Cell::new(0),
            values: Cell::new(0),
            first_trial: Cell::new(None),
            offset: 0.0,
        }
    }

    fn record(&self, u: &[f64; 3]) {
        if self.exact.get() + self.values.get() == 1 && self.first_trial.get().is_none() {
            self.first_trial.set(Some(*u));
        }
    }

    fn f(&self, u: &[f64; 3]) -> [f64; 3] {
        [u[0] * u[0] - 4.0 + self.offset, u[1] - u[0], u[2] - self.target]
    }
}

impl Equations<3> for Toy {
    fn row_scales(&self) -> [f64; 3] {
        [1.0, 1.0, 1.0]
    }

    fn residuals_and_jacobian(&self, u: &[f64; 3]) -> Option<([f64; 3], M3)> {
        self.record(u);
        self.exact.set(self.exact.get() + 1);
        Some((self.f(u), [[2.0 * u[0], 0.0, 0.0], [-1.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    }

    fn residuals(&self, u: &[f64; 3]) -> Option<[f64; 3]> {
        self.record(u);
        self.values.set(self.values.get() + 1);
        Some(self.f(u))
    }

    fn step_limit(&self, d: &[f64; 3]) -> f64 {
        let a = d[0].abs();
        if a > self.max_u0_step { self.max_u0_step / a } else { 1.0 }
    }

    fn converged(&self, _u: &[f64; 3], f: &[f64; 3]) -> bool {
        max_abs(f) <= 1e-12
    }

    fn converged_when_stalled(&self, _u: &[f64; 3], _f: &[f64; 3]) -> bool {
        self.accept_stalled
    }
}

const EXACT: Method = Method {
    max_starts: 2,
    damping: Damping { start: 1e-3, min: 1e-9, max: 1e12, max_tries: damping_tries(1e-9, 1e12) },
    jacobian: JacobianUpdate::Exact,
};

const BROYDEN: Method = Method { jacobian: JacobianUpdate::Broyden { progress: 1e-2 }, ..EXACT };

#[test]
fn both_jacobians_converge_to_the_root_within_the_bound() {
    for method in [EXACT, BROYDEN] {
        let mut eq = Toy::new(3.0);
        let c = solve(&mut eq, &method, 30, |i| (i == 0).then_some([1.0, 0.0, 1.0])).unwrap();
        for (k, root) in [2.0, 2.0, 3.0].iter().enumerate() {
            assert!((c.u[k] - root).abs() < 1e-12, "{method:?}: {:?}", c.u);
        }
        assert!(c.residual <= 1e-12);
        assert_eq!(c.evaluations, eq.exact.get() + eq.values.get());
        assert!(u64::from(c.evaluations) <= method.max_evaluations(30));
        match method.jacobian {
            // Every point with its Jacobian.
            JacobianUpdate::Exact => assert_eq!(eq.values.get(), 0),
            // The trial points without it.
            JacobianUpdate::Broyden { .. } => assert!(eq.values.get() > 0 && eq.exact.get() < c.evaluations),
            JacobianUpdate::ExactWhereNeeded => unreachable!(),
        }
    }
}

/// The Jacobian only where the iteration steps from a point: the same iterates, residual,
/// iterations and evaluations as with the Jacobian at every point, the trial points evaluated
/// without it, and no Jacobian at the converged point (one per step: the start's and those of the
/// points stepped from).
#[test]
fn jacobians_where_needed_give_the_same_iterates() {
    let where_needed = Method { jacobian: JacobianUpdate::ExactWhereNeeded, ..EXACT };
    for (target, start) in [(3.0, [1.0, 0.0, 1.0]), (0.001, [2.0, 2.0, 1.0]), (1.0, [8.0, 8.0, 1.0])] {
        let mut a = Toy::new(target);
        let ca = solve(&mut a, &EXACT, 30, |i| (i == 0).then_some(start)).unwrap();
        let mut b = Toy::new(target);
        let cb = solve(&mut b, &where_needed, 30, |i| (i == 0).then_some(start)).unwrap();
        assert_eq!(ca.u.map(f64::to_bits), cb.u.map(f64::to_bits));
        assert_eq!(
            (ca.residual, ca.iterations, ca.evaluations),
            (cb.residual, cb.iterations, cb.evaluations)
        );
        assert_eq!(a.exact.get(), ca.evaluations);
        assert_eq!(b.values.get(), cb.evaluations - 1, "{target}");
        assert_eq!(b.exact.get(), cb.iterations, "{target}");
        assert!(u64::from(cb.evaluations) <= where_needed.max_evaluations(30));
    }
}

/// A start near a solved neighbour, on the neighbour's Jacobian: the same root with no exact
/// Jacobian where the neighbour's serves (the start evaluated without its own), the exact one
/// where a step on it fails (a Jacobian of the wrong sign), the Jacobian ignored by a method
/// without Broyden's update and by the starts after the first, and a non-finite one ignored.
#[test]
fn a_start_near_a_neighbour_steps_on_its_jacobian() {
    let mut eq = Toy::new(3.0);
    let neighbour = solve(&mut eq, &BROYDEN, 30, |i| (i == 0).then_some([1.9, 1.9, 2.9])).unwrap();
    let start = |i: u32| (i == 0).then_some([2.01, 2.0, 3.02]);
    let root = |c: &Converged<3>| c.u.iter().zip([2.0, 2.0, 3.0]).all(|(u, r)| (u - r).abs() < 1e-12);
    let mut near = Toy::new(3.0);
    let c = solve_near(&mut near, &BROYDEN, 30, Some(neighbour.jacobian), start).unwrap();
    assert!(root(&c), "{:?}", c.u);
    assert_eq!(near.exact.get(), 0, "no exact Jacobian: {} values", near.values.get());
    let mut cold = Toy::new(3.0);
    let exact = solve(&mut cold, &BROYDEN, 30, start).unwrap();
    assert!(root(&exact) && cold.exact.get() >= 1);
    // A Jacobian of the wrong sign: its step raises the merit, the exact one is evaluated there.
    let mut wrong = Toy::new(3.0);
    let flipped = neighbour.jacobian.map(|row| row.map(|v| -v));
    let c = solve_near(&mut wrong, &BROYDEN, 30, Some(flipped), start).unwrap();
    assert!(root(&c) && wrong.exact.get() >= 1, "{:?}", c.u);
    for (method, jacobian) in [(EXACT, Some(neighbour.jacobian)), (BROYDEN, Some([[f64::NAN; 3]; 3]))] {
        let mut a = Toy::new(3.0);
        let ca = solve_near(&mut a, &method, 30, jacobian, start).unwrap();
        let mut b = Toy::new(3.0);
        let cb = solve(&mut b, &method, 30, start).unwrap();
        assert_eq!((ca.u, ca.evaluations, a.exact.get()), (cb.u, cb.evaluations, b.exact.get()));
    }
    // The second start gets its exact Jacobian.
    let mut second = Toy::new(3.0);
    let c = solve_near(&mut second, &BROYDEN, 30, Some(flipped), |i| (i == 1).then_some([2.01, 2.0, 3.02]))
        .unwrap();
    let mut plain = Toy::new(3.0);
    let p = solve(&mut plain, &BROYDEN, 30, |i| (i == 1).then_some([2.01, 2.0, 3.02])).unwrap();
    assert_eq!((c.u, c.evaluations), (p.u, p.evaluations));
}

/// The Newton step from t = 1 towards t = 0.001 is cut where the duration reaches a quarter of
/// itself, and so is every later step: the iteration needs five steps to get there.
#[test]
fn a_step_shrinks_the_duration_at_most_four_fold() {
    let mut eq = Toy::new(0.001);
    let c = solve(&mut eq, &EXACT, 30, |i| (i == 0).then_some([2.0, 2.0, 1.0])).unwrap();
    let first = eq.first_trial.get().unwrap();
    assert!((first[2] - MIN_DURATION_RATIO).abs() < 1e-15, "{first:?}");
    assert!((c.u[2] - 0.001).abs() < 1e-12);
    assert!(c.iterations >= 5, "{}", c.iterations);
}

#[test]
fn the_equations_limit_their_own_steps() {
    let mut eq = Toy { max_u0_step: 0.5, ..Toy::new(1.0) };
    let c = solve(&mut eq, &EXACT, 30, |i| (i == 0).then_some([8.0, 8.0, 1.0])).unwrap();
    // The full Newton step in u0 from 8 is -3.75: cut to 0.5.
    let first = eq.first_trial.get().unwrap();
    assert!((first[0] - 7.5).abs() < 1e-14, "{first:?}");
    assert!((c.u[0] - 2.0).abs() < 1e-12);
}

/// Without a root (u0^2 + 1 = 0) the merit has a floor: the start fails within its bound,
/// unless the equations accept the stalled point; with no start at all the solve says so.
#[test]
fn a_stalled_start_fails_or_is_accepted_as_the_equations_say() {
    let start = |i: u32| (i == 0).then_some([0.5, 0.5, 1.0]);
    let mut eq = Toy { offset: 5.0, ..Toy::new(1.0) };
    let e = solve(&mut eq, &EXACT, 30, start).unwrap_err();
    let Failure::NoConvergence { evaluations, residual, .. } = e else { panic!("{e:?}") };
    assert!(u64::from(evaluations) <= 1 + 30 * u64::from(EXACT.evaluations_per_iteration()));
    assert!(residual >= 1.0, "{residual}");
    let mut eq = Toy { offset: 5.0, accept_stalled: true, ..Toy::new(1.0) };
    let c = solve(&mut eq, &EXACT, 30, start).unwrap();
    assert!(c.u[0].abs() < 1e-3, "{:?}", c.u);
    let mut eq = Toy::new(1.0);
    assert_eq!(solve(&mut eq, &EXACT, 30, |_| None), Err(Failure::NoStart));
    // A start that cannot be evaluated (duration <= 0) is skipped for the next one.
    let c = solve(&mut eq, &EXACT, 30, |i| Some(if i == 0 { [2.0, 2.0, -1.0] } else { [2.0, 2.0, 1.0] }));
    assert_eq!(c.unwrap().u, [2.0, 2.0, 1.0]);
}

#[test]
fn the_damping_tries_count_the_loop_and_the_bound_adds_them_up() {
    assert_eq!(damping_tries(1e-9, 1e12), 22);
    assert_eq!(damping_tries(1e13, 1e12), 0);
    assert_eq!(EXACT.evaluations_per_iteration(), MAX_BACKTRACKS + 1 + 22);
    assert_eq!(BROYDEN.evaluations_per_iteration(), 2 * (MAX_BACKTRACKS + 1) + 1 + 22 + 1);
    assert_eq!(EXACT.max_evaluations(5), 2 * (1 + 5 * 33));
    assert_eq!(target_scales(-900.0, -3.0, 0.5), [1.0 / 1000.0, 1.0 / 3.5, 1.0 / 3.5]);
    assert_eq!(target_scales(0.0, 0.0, 0.0), [1.0 / 100.0, 1.0, 1.0]);
}

/// The settings of the laws' Newton solves are checked once ([`check_settings`]): every
/// violation reported, named, with its bound, and the same error from each law's settings.
#[test]
fn settings_are_checked_alike_for_every_law() {
    let mut seen = std::vec::Vec::new();
    check_settings(&mut |e| seen.push(e), f64::NAN, 0);
    assert_eq!(seen.len(), 2);
    assert_eq!((seen[0].name, seen[0].bound), ("tolerance", "finite and > 0"));
    assert_eq!(seen[1], GncError { name: "max_iterations", value: 0.0, bound: ">= 1" });
    let mut none = 0;
    check_settings(&mut |_| none += 1, 1e-9, 1);
    assert_eq!(none, 0);
    let tolerance = GncError { name: "tolerance", value: -1.0, bound: "finite and > 0" };
    let iterations = GncError { name: "max_iterations", value: 0.0, bound: ">= 1" };
    let flat = crate::FlatSolverSettings::default();
    let site = crate::FlatSiteSettings::default();
    let optimal = crate::OptimalSettings::default();
    for (t, i) in [
        (
            crate::FlatSolverSettings { tolerance: -1.0, ..flat }.validate(),
            crate::FlatSolverSettings { max_iterations: 0, ..flat }.validate(),
        ),
        (
            crate::FlatSiteSettings { tolerance: -1.0, ..site }.validate(),
            crate::FlatSiteSettings { max_iterations: 0, ..site }.validate(),
        ),
        (
            crate::OptimalSettings { tolerance: -1.0, ..optimal }.validate(),
            crate::OptimalSettings { max_iterations: 0, ..optimal }.validate(),
        ),
    ] {
        assert_eq!(t, Err(tolerance));
        assert_eq!(i, Err(iterations));
    }
}
