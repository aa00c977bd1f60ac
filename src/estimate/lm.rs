//! Levenberg–Marquardt weighted nonlinear least squares over nalgebra.
//!
//! Minimises χ²(x) = Σᵢ rᵢ(x)² for residuals already divided by their standard deviations
//! (Marquardt 1963; Press et al., *Numerical Recipes* 3rd ed. §15.5.2). Each iteration
//! solves (JᵀJ + λ·diag(JᵀJ)) δ = −Jᵀr with a forward-difference Jacobian; a step that
//! lowers χ² is accepted and λ divided by 10, otherwise λ is multiplied by 10.
//!
//! At the solution the covariance is C = s²(JᵀJ)⁻¹ with the a-posteriori variance factor
//! s² = χ²/(n − p), so standard errors do not depend on the assumed σ's scale (only on
//! their ratios). A Jacobian whose singular values span more than `max_condition` is
//! reported as undeterminable: the data cannot separate the parameters.

use nalgebra::{DMatrix, DVector};
use thiserror::Error;

/// Errors of the least-squares solver.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LmError {
    /// Fewer residuals than parameters.
    #[error("{residuals} residuals cannot determine {parameters} parameters")]
    TooFewResiduals {
        /// Number of residuals n.
        residuals: usize,
        /// Number of parameters p.
        parameters: usize,
    },
    /// The residual function failed.
    #[error("residual function: {0}")]
    Residual(String),
    /// The Jacobian is (numerically) rank deficient: the parameters are not separable.
    #[error(
        "parameters not determinable: Jacobian condition number {condition:.3e} > {max_condition:.1e}"
    )]
    Undeterminable {
        /// σ_max/σ_min of the weighted Jacobian.
        condition: f64,
        /// The limit.
        max_condition: f64,
    },
    /// Non-finite residuals.
    #[error("non-finite residual at iteration {iteration}")]
    NonFinite {
        /// Iteration number.
        iteration: usize,
    },
}

/// Solver options.
#[derive(Debug, Clone, PartialEq)]
pub struct LmOptions {
    /// Maximum iterations.
    pub max_iterations: usize,
    /// Initial damping λ.
    pub lambda0: f64,
    /// Stop when the relative χ² decrease of an accepted step is below this.
    pub cost_tolerance: f64,
    /// Forward-difference step for each parameter (same units as x).
    pub fd_steps: Vec<f64>,
    /// Largest acceptable Jacobian condition number.
    pub max_condition: f64,
}

impl LmOptions {
    /// Defaults for `p` parameters: 50 iterations, λ₀ = 1e-3, cost tolerance 1e-10, finite
    /// difference steps 1e-6, condition limit 1e10.
    pub fn new(p: usize) -> Self {
        Self {
            max_iterations: 50,
            lambda0: 1e-3,
            cost_tolerance: 1e-10,
            fd_steps: vec![1e-6; p],
            max_condition: 1e10,
        }
    }
}

/// The solution of a least-squares problem.
#[derive(Debug, Clone, PartialEq)]
pub struct LmSolution {
    /// Estimated parameters.
    pub x: DVector<f64>,
    /// Residuals at the solution (weighted).
    pub residuals: DVector<f64>,
    /// χ² = Σ r².
    pub chi2: f64,
    /// Covariance s²(JᵀJ)⁻¹ (units of x²).
    pub covariance: DMatrix<f64>,
    /// Standard errors √diag(C).
    pub standard_errors: DVector<f64>,
    /// A-posteriori variance factor s² = χ²/(n − p) (1 when n = p).
    pub variance_factor: f64,
    /// Iterations performed.
    pub iterations: usize,
    /// Whether the cost tolerance was reached (else the iteration limit).
    pub converged: bool,
    /// Jacobian condition number σ_max/σ_min.
    pub condition: f64,
}

fn jacobian<F>(
    f: &mut F,
    x: &DVector<f64>,
    r0: &DVector<f64>,
    steps: &[f64],
) -> Result<DMatrix<f64>, LmError>
where
    F: FnMut(&DVector<f64>) -> Result<DVector<f64>, String>,
{
    let mut j = DMatrix::zeros(r0.len(), x.len());
    for k in 0..x.len() {
        let mut xk = x.clone();
        xk[k] += steps[k];
        let rk = f(&xk).map_err(LmError::Residual)?;
        j.set_column(k, &((rk - r0) / steps[k]));
    }
    Ok(j)
}

/// Minimises Σ r(x)² from `x0`. `f` returns the weighted residual vector (fixed length).
pub fn levenberg_marquardt<F>(
    mut f: F,
    x0: DVector<f64>,
    options: &LmOptions,
) -> Result<LmSolution, LmError>
where
    F: FnMut(&DVector<f64>) -> Result<DVector<f64>, String>,
{
    let p = x0.len();
    let mut x = x0;
    let mut r = f(&x).map_err(LmError::Residual)?;
    let n = r.len();
    if n < p {
        return Err(LmError::TooFewResiduals {
            residuals: n,
            parameters: p,
        });
    }
    if r.iter().any(|v| !v.is_finite()) {
        return Err(LmError::NonFinite { iteration: 0 });
    }
    let mut chi2 = r.norm_squared();
    let mut lambda = options.lambda0;
    let mut j = jacobian(&mut f, &x, &r, &options.fd_steps)?;
    let mut iterations = 0;
    let mut converged = false;
    while iterations < options.max_iterations {
        iterations += 1;
        let jtj = j.transpose() * &j;
        let g = j.transpose() * &r;
        let mut a = jtj.clone();
        for k in 0..p {
            a[(k, k)] += lambda * jtj[(k, k)].max(1e-300);
        }
        let Some(delta) = a.clone().cholesky().map(|c| c.solve(&(-&g))) else {
            lambda *= 10.0;
            if lambda > 1e16 {
                break;
            }
            continue;
        };
        // Predicted χ² decrease of the linearised model, χ² − |r + Jδ|²: when even the
        // model expects no relative progress above the tolerance, x is the minimum (this
        // also stops the solver from chasing the residual function's numerical noise).
        let predicted = chi2 - (&r + &j * &delta).norm_squared();
        if predicted <= options.cost_tolerance * chi2.max(1e-300) {
            converged = true;
            break;
        }
        let x_new = &x + &delta;
        let r_new = f(&x_new).map_err(LmError::Residual)?;
        if r_new.iter().any(|v| !v.is_finite()) {
            lambda *= 10.0;
            continue;
        }
        let chi2_new = r_new.norm_squared();
        if chi2_new <= chi2 {
            let decrease = (chi2 - chi2_new) / chi2.max(1e-300);
            x = x_new;
            r = r_new;
            chi2 = chi2_new;
            lambda = (lambda / 10.0).max(1e-12);
            j = jacobian(&mut f, &x, &r, &options.fd_steps)?;
            if decrease < options.cost_tolerance || delta.norm() == 0.0 {
                converged = true;
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e8 {
                // No downhill step exists at the residuals' precision: x is the minimum.
                converged = true;
                break;
            }
        }
    }
    let svd = j.clone().svd(false, false);
    let smax = svd.singular_values.max();
    let smin = svd.singular_values.min();
    let condition = if smin > 0.0 {
        smax / smin
    } else {
        f64::INFINITY
    };
    if condition > options.max_condition {
        return Err(LmError::Undeterminable {
            condition,
            max_condition: options.max_condition,
        });
    }
    let variance_factor = if n > p { chi2 / (n - p) as f64 } else { 1.0 };
    let jtj = j.transpose() * &j;
    let inv = jtj.try_inverse().ok_or(LmError::Undeterminable {
        condition,
        max_condition: options.max_condition,
    })?;
    let covariance = inv * variance_factor;
    let standard_errors = covariance.diagonal().map(|v| v.max(0.0).sqrt());
    Ok(LmSolution {
        x,
        residuals: r,
        chi2,
        covariance,
        standard_errors,
        variance_factor,
        iterations,
        converged,
        condition,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// y = a·exp(−b t) + c with known truth and deterministic pseudo-noise.
    fn data() -> (Vec<f64>, Vec<f64>, f64) {
        let (a, b, c) = (2.5, 0.7, 0.3);
        let sigma = 0.01;
        let t: Vec<f64> = (0..40).map(|k| k as f64 * 0.2).collect();
        // Deterministic noise: a fixed ±1 pattern scaled by σ (mean ≈ 0).
        let y = t
            .iter()
            .enumerate()
            .map(|(k, &tk)| {
                a * (-b * tk).exp() + c + sigma * if (k * 7) % 3 == 0 { 1.0 } else { -0.5 }
            })
            .collect();
        (t, y, sigma)
    }

    #[test]
    fn recovers_exponential_decay_parameters() {
        let (t, y, sigma) = data();
        let f = |x: &DVector<f64>| -> Result<DVector<f64>, String> {
            Ok(DVector::from_iterator(
                t.len(),
                t.iter()
                    .zip(&y)
                    .map(|(tk, yk)| (x[0] * (-x[1] * tk).exp() + x[2] - yk) / sigma),
            ))
        };
        let sol = levenberg_marquardt(
            f,
            DVector::from_vec(vec![1.0, 0.2, 0.0]),
            &LmOptions::new(3),
        )
        .unwrap();
        assert!(sol.converged);
        for (est, truth) in sol.x.iter().zip([2.5, 0.7, 0.3]) {
            assert!((est - truth).abs() < 0.03, "{est} vs {truth}");
        }
        assert!(sol.standard_errors.iter().all(|s| *s > 0.0 && *s < 0.05));
    }

    #[test]
    fn linear_problem_matches_normal_equations_and_covariance() {
        // y = x0 + x1 t: LM must land on the normal-equation solution, and its covariance
        // must equal s²(AᵀA)⁻¹ exactly.
        let t: Vec<f64> = (0..10).map(f64::from).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|tk| 1.0 + 2.0 * tk + if (*tk as i32) % 2 == 0 { 0.1 } else { -0.1 })
            .collect();
        let f = |x: &DVector<f64>| -> Result<DVector<f64>, String> {
            Ok(DVector::from_iterator(
                t.len(),
                t.iter().zip(&y).map(|(tk, yk)| x[0] + x[1] * tk - yk),
            ))
        };
        let sol =
            levenberg_marquardt(f, DVector::from_vec(vec![0.0, 0.0]), &LmOptions::new(2)).unwrap();
        let a = DMatrix::from_fn(t.len(), 2, |i, j| if j == 0 { 1.0 } else { t[i] });
        let yv = DVector::from_vec(y.clone());
        let ata_inv = (a.transpose() * &a).try_inverse().unwrap();
        let x_ne = &ata_inv * a.transpose() * &yv;
        assert!((&sol.x - &x_ne).norm() < 1e-6, "{} vs {}", sol.x, x_ne);
        let s2 = (&a * &x_ne - &yv).norm_squared() / 8.0;
        assert!((&sol.covariance - ata_inv * s2).norm() < 1e-6);
    }

    #[test]
    fn refuses_undeterminable_and_underdetermined() {
        // Two parameters that only enter as their sum: rank-deficient.
        let f = |x: &DVector<f64>| -> Result<DVector<f64>, String> {
            Ok(DVector::from_iterator(
                5,
                (0..5).map(|k| x[0] + x[1] - k as f64),
            ))
        };
        assert!(matches!(
            levenberg_marquardt(f, DVector::from_vec(vec![0.0, 0.0]), &LmOptions::new(2)),
            Err(LmError::Undeterminable { .. })
        ));
        let g = |x: &DVector<f64>| -> Result<DVector<f64>, String> {
            Ok(DVector::from_vec(vec![x[0] - 1.0]))
        };
        assert!(matches!(
            levenberg_marquardt(g, DVector::from_vec(vec![0.0, 0.0]), &LmOptions::new(2)),
            Err(LmError::TooFewResiduals { .. })
        ));
    }
}
