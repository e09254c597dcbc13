//! A compact bounded Levenberg–Marquardt solver for small dense problems.
//!
//! The light fit has at most a few dozen parameters and a few thousand residuals, and each
//! residual touches only `8L + 9` of the `10L + 27` parameters, so the normal equations `JᵀJ δ = −Jᵀr`
//! are cheap to accumulate row by row and a dense Cholesky of the small system is exact and fast.
//! Bounds are handled by projection (Kanzow, Yamashita & Fukushima 2004, "Levenberg–Marquardt
//! methods with strong local convergence properties for solving nonlinear equations with convex
//! constraints"): a variable at a bound whose gradient pushes outward is frozen for the step, the
//! step is solved on the rest and the trial point is clamped into the box. Damping follows
//! Marquardt (`μ·diag(JᵀJ)`, so parameters of every unit are treated alike) with Nielsen's update
//! of `μ` (Nielsen 1999, "Damping parameter in Marquardt's method", IMM-REP-1999-05). A step is
//! taken only when it lowers the cost, so the cost never increases. A trial point after a taken
//! step gets its normal equations at once (they include the cost): most such steps are taken
//! too, and a taken step needs them anyway. After a refused step the next trial is costed first
//! (no Jacobian), and its normal equations follow only if it is taken: a new light's start is
//! often refused several times in a row while `μ` grows (measured: every start of the first and
//! third stage of a three-light fit refused all four of its trials).

/// What a problem gives the solver.
pub trait LeastSquares {
    fn parameter_count(&self) -> usize;
    /// `½|r(x)|²`.
    fn cost(&self, x: &[f64]) -> f64;
    /// `½|r|²`, `JᵀJ` (row-major, `len × len`, both triangles) and `Jᵀr`, for the columns where
    /// `active` is true (the others are left zero).
    fn normal_equations(&self, x: &[f64], active: &[bool]) -> (f64, Vec<f64>, Vec<f64>);
}

/// Stopping rules and limits.
#[derive(Clone, Copy, Debug)]
pub struct Settings {
    pub max_iterations: usize,
    /// Stop when an accepted step lowers the cost by less than this fraction.
    pub cost_tolerance: f64,
}

/// The solver's result.
#[derive(Clone, Debug)]
pub struct Solution {
    pub x: Vec<f64>,
    pub cost: f64,
    /// Passes over the residuals: the normal equations (which give the cost too) or, for a
    /// trial after a refused step, the cost alone.
    pub evaluations: usize,
    pub iterations: usize,
}

/// Solves `A x = b` for symmetric positive definite `A` (`n × n`, row-major) in place by
/// Cholesky; `None` when `A` is not numerically positive definite.
fn cholesky_solve(a: &mut [f64], b: &mut [f64], n: usize) -> Option<()> {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return None;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= a[i * n + k] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= a[k * n + i] * b[k];
        }
        b[i] = s / a[i * n + i];
    }
    Some(())
}

/// Minimises `½|r(x)|²` over the box `[lo, hi]` from `x0`, moving only the `active` variables.
pub fn minimise(
    problem: &impl LeastSquares,
    x0: &[f64],
    lo: &[f64],
    hi: &[f64],
    active: &[bool],
    settings: Settings,
) -> Solution {
    let n = problem.parameter_count();
    let mut x: Vec<f64> = (0..n).map(|i| x0[i].clamp(lo[i], hi[i])).collect();
    let (mut cost, mut h, mut g) = problem.normal_equations(&x, active);
    let mut evaluations = 1;
    let mut refused = false;
    let mut mu = 1e-3;
    let mut nu = 2.0;
    let mut iterations = 0;
    while iterations < settings.max_iterations && cost > 0.0 && cost.is_finite() {
        iterations += 1;
        let free: Vec<usize> = (0..n)
            .filter(|&i| {
                active[i]
                    && !(x[i] <= lo[i] && g[i] > 0.0)
                    && !(x[i] >= hi[i] && g[i] < 0.0)
                    && h[i * n + i] > 0.0
            })
            .collect();
        if free.is_empty() {
            break;
        }
        let m = free.len();
        let mut a = vec![0.0; m * m];
        let mut b = vec![0.0; m];
        for (r, &i) in free.iter().enumerate() {
            for (c, &j) in free.iter().enumerate() {
                a[r * m + c] = h[i * n + j];
            }
            a[r * m + r] *= 1.0 + mu;
            b[r] = -g[i];
        }
        if cholesky_solve(&mut a, &mut b, m).is_none() {
            mu *= nu;
            nu *= 2.0;
            if mu > 1e16 {
                break;
            }
            continue;
        }
        let mut trial = x.clone();
        for (r, &i) in free.iter().enumerate() {
            trial[i] = (x[i] + b[r]).clamp(lo[i], hi[i]);
        }
        // Predicted decrease of the quadratic model for the projected step.
        let step: Vec<f64> = (0..n).map(|i| trial[i] - x[i]).collect();
        let mut predicted = 0.0;
        for &i in &free {
            let mut hs = 0.0;
            for &j in &free {
                hs += h[i * n + j] * step[j];
            }
            predicted -= g[i] * step[i] + 0.5 * step[i] * hs;
        }
        // The normal equations at the trial point, not just its cost: most steps are taken, and
        // then the Jacobian there is needed anyway. After a refusal, the cost alone first says
        // whether they are needed.
        let taken = |c: f64| c < cost && c.is_finite();
        let worth = !refused || {
            evaluations += 1;
            taken(problem.cost(&trial))
        };
        let normal = worth.then(|| {
            evaluations += 1;
            problem.normal_equations(&trial, active)
        });
        let accepted = normal.filter(|(c, _, _)| taken(*c));
        refused = accepted.is_none();
        if let Some((trial_cost, trial_h, trial_g)) = accepted {
            let gain = if predicted > 0.0 {
                (cost - trial_cost) / predicted
            } else {
                1.0
            };
            let relative = (cost - trial_cost) / cost;
            x = trial;
            (cost, h, g) = (trial_cost, trial_h, trial_g);
            mu *= (1.0f64 / 3.0).max(1.0 - (2.0 * gain - 1.0).powi(3));
            nu = 2.0;
            if relative < settings.cost_tolerance {
                break;
            }
        } else {
            mu *= nu;
            nu *= 2.0;
            if mu > 1e16 {
                break;
            }
        }
    }
    Solution {
        x,
        cost,
        evaluations,
        iterations,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rosenbrock as least squares: r = (10(y − x²), 1 − x).
    struct Rosenbrock;
    impl LeastSquares for Rosenbrock {
        fn parameter_count(&self) -> usize {
            2
        }
        fn cost(&self, x: &[f64]) -> f64 {
            let r = [10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]];
            0.5 * (r[0] * r[0] + r[1] * r[1])
        }
        fn normal_equations(&self, x: &[f64], _: &[bool]) -> (f64, Vec<f64>, Vec<f64>) {
            let r = [10.0 * (x[1] - x[0] * x[0]), 1.0 - x[0]];
            let j = [[-20.0 * x[0], 10.0], [-1.0, 0.0]];
            let mut h = vec![0.0; 4];
            let mut g = vec![0.0; 2];
            for (row, res) in j.iter().zip(r) {
                for a in 0..2 {
                    g[a] += row[a] * res;
                    for b in 0..2 {
                        h[a * 2 + b] += row[a] * row[b];
                    }
                }
            }
            (self.cost(x), h, g)
        }
    }

    const SETTINGS: Settings = Settings {
        max_iterations: 200,
        cost_tolerance: 1e-15,
    };

    #[test]
    fn finds_the_unconstrained_minimum() {
        let s = minimise(
            &Rosenbrock,
            &[-1.2, 1.0],
            &[-5.0; 2],
            &[5.0; 2],
            &[true; 2],
            SETTINGS,
        );
        assert!(
            (s.x[0] - 1.0).abs() < 1e-6 && (s.x[1] - 1.0).abs() < 1e-6,
            "{:?}",
            s.x
        );
    }

    #[test]
    fn respects_bounds_and_finds_the_bounded_minimum() {
        // With x ≤ 0.5 the minimum is at x = 0.5, y = 0.25.
        let s = minimise(
            &Rosenbrock,
            &[-1.2, 1.0],
            &[-5.0; 2],
            &[0.5, 5.0],
            &[true; 2],
            SETTINGS,
        );
        assert!(
            (s.x[0] - 0.5).abs() < 1e-9 && (s.x[1] - 0.25).abs() < 1e-6,
            "{:?}",
            s.x
        );
    }

    #[test]
    fn frozen_variables_stay_put_and_cost_never_rises() {
        let x0 = [-1.2, 1.0];
        let s = minimise(
            &Rosenbrock,
            &x0,
            &[-5.0; 2],
            &[5.0; 2],
            &[false, true],
            SETTINGS,
        );
        assert_eq!(s.x[0], -1.2);
        assert!(s.cost <= Rosenbrock.cost(&x0));
        assert!((s.x[1] - 1.44).abs() < 1e-9);
    }

    #[test]
    fn cholesky_refuses_indefinite() {
        let mut a = vec![1.0, 2.0, 2.0, 1.0];
        let mut b = vec![1.0, 1.0];
        assert!(cholesky_solve(&mut a, &mut b, 2).is_none());
    }
}
