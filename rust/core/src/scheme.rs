//! The time-integration schemes: Newmark's method, Chung and Hulbert's
//! generalized-alpha method, and WEC-Sim's explicit RK4 ([`crate::explicit`]).
//!
//! The two implicit schemes are written as one generalized-alpha update: the
//! equation of motion is enforced at `t_{n+1-alpha}`,
//!
//! ```text
//! M a_{n+1-alpha_m} + (B v + R + C x)_{n+1-alpha_f} = F_{n+1-alpha_f},
//! x_{n+1} = x_n + dt v_n + dt^2 ((1/2 - beta) a_n + beta a_{n+1}),
//! v_{n+1} = v_n + dt ((1 - gamma) a_n + gamma a_{n+1}),
//! ```
//!
//! with `q_{n+1-alpha} = (1 - alpha) q_{n+1} + alpha q_n` and `R` the
//! radiation memory force. Plain Newmark is `alpha_m = alpha_f = 0`.

use crate::error::{Error, Result};

/// A time-integration scheme with its parameters, each checked where it is made.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Scheme {
    /// Newmark's method.
    Newmark(Newmark),
    /// Chung and Hulbert's generalized-alpha method.
    GeneralizedAlpha(GeneralizedAlpha),
    /// WEC-Sim's explicit fourth-order Runge-Kutta with the memory force held
    /// over each step, for cross-checks with WEC-Sim ([`crate::explicit`]); it
    /// needs the force at the step midpoints.
    Rk4,
}

/// Newmark's method with its `beta` and `gamma`. `beta = 1/4, gamma = 1/2`
/// is the average-acceleration
/// (trapezoidal) rule: second order, unconditionally stable, no numerical
/// dissipation. It is unconditionally stable whenever `gamma >= 1/2` and
/// `beta >= (gamma + 1/2)^2 / 4`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newmark {
    beta: f64,
    gamma: f64,
}

impl Newmark {
    /// Checks `beta > 0` (the stepper is implicit) and `gamma >= 1/2`, both finite.
    pub fn new(beta: f64, gamma: f64) -> Result<Self> {
        if !(beta.is_finite() && beta > 0.0) {
            return Err(Error::Parameter {
                argument: "beta",
                expected: "finite and > 0 (the stepper is implicit)",
                value: beta,
            });
        }
        if !(gamma.is_finite() && gamma >= 0.5) {
            return Err(Error::Parameter {
                argument: "gamma",
                expected: "finite and >= 0.5 (smaller values amplify every mode)",
                value: gamma,
            });
        }
        Ok(Self { beta, gamma })
    }

    /// The displacement parameter.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// The velocity parameter.
    pub fn gamma(&self) -> f64 {
        self.gamma
    }
}

/// Chung and Hulbert's generalized-alpha method (J. Appl. Mech. 60, 1993):
/// second order and unconditionally stable, with spectral radius `rho_inf`
/// in the high-frequency limit, so modes far above `1/dt` (stiff
/// connectors) are damped while low frequencies keep their accuracy.
/// `rho_inf = 1` dissipates nothing, like average-acceleration Newmark.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GeneralizedAlpha {
    rho_inf: f64,
}

impl GeneralizedAlpha {
    /// Checks `rho_inf` in `[0, 1]`.
    pub fn new(rho_inf: f64) -> Result<Self> {
        if !(0.0..=1.0).contains(&rho_inf) {
            return Err(Error::Parameter {
                argument: "rho_inf",
                expected: "in [0, 1]",
                value: rho_inf,
            });
        }
        Ok(Self { rho_inf })
    }

    /// The high-frequency spectral radius.
    pub fn rho_inf(&self) -> f64 {
        self.rho_inf
    }
}

/// The four coefficients of an implicit step (Newmark when both alphas are 0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Implicit {
    /// Weight of the old acceleration in the inertia term.
    pub(crate) alpha_m: f64,
    /// Weight of the old state in the damping, restoring and force terms.
    pub(crate) alpha_f: f64,
    /// Newmark displacement parameter.
    pub(crate) beta: f64,
    /// Newmark velocity parameter.
    pub(crate) gamma: f64,
}

impl Scheme {
    /// [`Newmark::new`] as a scheme.
    pub fn newmark(beta: f64, gamma: f64) -> Result<Self> {
        Newmark::new(beta, gamma).map(Self::Newmark)
    }

    /// [`GeneralizedAlpha::new`] as a scheme.
    pub fn generalized_alpha(rho_inf: f64) -> Result<Self> {
        GeneralizedAlpha::new(rho_inf).map(Self::GeneralizedAlpha)
    }

    /// The scheme's name as `vlfs` spells it: `newmark`, `generalized-alpha` or `rk4`.
    pub fn name(&self) -> &'static str {
        match self {
            Scheme::Newmark(_) => "newmark",
            Scheme::GeneralizedAlpha(_) => "generalized-alpha",
            Scheme::Rk4 => "rk4",
        }
    }

    /// The coefficients of an implicit scheme's step; `None` for RK4.
    pub(crate) fn implicit(&self) -> Option<Implicit> {
        match *self {
            Scheme::Newmark(Newmark { beta, gamma }) => Some(Implicit {
                alpha_m: 0.0,
                alpha_f: 0.0,
                beta,
                gamma,
            }),
            Scheme::GeneralizedAlpha(GeneralizedAlpha { rho_inf }) => {
                let alpha_m = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0);
                let alpha_f = rho_inf / (rho_inf + 1.0);
                Some(Implicit {
                    alpha_m,
                    alpha_f,
                    beta: 0.25 * (1.0 - alpha_m + alpha_f).powi(2),
                    gamma: 0.5 - alpha_m + alpha_f,
                })
            }
            Scheme::Rk4 => None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn generalized_alpha_with_rho_one_has_trapezoidal_beta_gamma() {
        let s = Scheme::generalized_alpha(1.0).unwrap().implicit().unwrap();
        assert!((s.alpha_m - 0.5).abs() < 1e-15 && (s.alpha_f - 0.5).abs() < 1e-15);
        assert!((s.beta - 0.25).abs() < 1e-15 && (s.gamma - 0.5).abs() < 1e-15);
    }

    #[test]
    fn newmark_has_no_alphas_and_rk4_no_implicit_step() {
        let s = Scheme::newmark(0.3, 0.6).unwrap().implicit().unwrap();
        assert_eq!(
            (s.alpha_m, s.alpha_f, s.beta, s.gamma),
            (0.0, 0.0, 0.3, 0.6)
        );
        assert_eq!(Scheme::Rk4.implicit(), None);
    }

    #[test]
    fn bad_parameters_are_named() {
        let err = Scheme::newmark(0.25, 0.3).unwrap_err();
        assert!(err.to_string().starts_with("`gamma` must be"));
        let err = Scheme::generalized_alpha(1.5).unwrap_err();
        assert!(err.to_string().starts_with("`rho_inf` must be in [0, 1]"));
        assert!(GeneralizedAlpha::new(f64::NAN).is_err());
    }
}
