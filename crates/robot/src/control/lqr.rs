//! A linear-quadratic regulator (LQR) in joint space towards one target Gaussian: the control
//! that moves the arm from one state of the robot MDP to the next. Pure computation (nalgebra);
//! the simulator executes it (`ilirl-sim`'s rollout).
//!
//! # The regulator
//! Per target state with mean `mu` and covariance `Sigma`, the state is
//! `x = (q - mu, qdot)` (14-D), the control `u` is the joint acceleration, and the model is the
//! exact zero-order-hold double integrator at the control period `T`
//! (`x+ = A x + B u`, `A = [I T I; 0 I]`, `B = [T^2/2 I; T I]`). The cost is
//! `sum x' Q x + u' R u` with `R = I` and `Q = blockdiag(Q_pos, velocity_weight I)`. The gain
//! `K` (`u = -K x`) comes from iterating the discrete algebraic Riccati equation to a fixed
//! point; it is computed once per target and cached.
//!
//! **Why the precision.** A mixture component says how tightly each joint-space direction
//! matters: the recorded data spread widely along directions that do not change the task
//! (e.g. where along the path the tray is) and hardly at all along the directions that keep
//! the spoon level, which every demonstration respected. Weighting the position error by the
//! precision `Sigma^-1` makes the regulator correct the tight directions first and hardest,
//! and lets it be lax where the demonstrations were. Raw precisions span orders of magnitude
//! (and are infinite for a rank-deficient covariance), so `Q_pos` keeps only their shape:
//! `Sigma`'s eigenvalues are floored at [`LqrParams::min_variance_rad2`], the precision is
//! scaled so that its largest eigenvalue becomes `w_max^4`, and every eigenvalue is floored at
//! `w_min^4` (`w` = [`LqrParams::max_natural_freq_rad_s`] and
//! [`LqrParams::min_natural_freq_rad_s`]). For a double integrator with `R = I`, a position
//! weight `w^4` gives (in continuous time, velocity weight 0) the closed-loop natural frequency
//! `w` with damping ratio 0.71, so the two parameters read as the stiffest and the softest
//! convergence rates, and every direction converges.
//!

use nalgebra::{SMatrix, SVector};

use crate::DOF;
use crate::discretise::Discretisation;

/// Why a regulator could not be built.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    #[error("control parameter {name} = {value} is out of range: expected {expected}")]
    Parameter {
        name: &'static str,
        value: f64,
        expected: &'static str,
    },
    #[error(
        "the LQR Riccati iteration did not converge in {iterations} iterations (relative \
         change {relative_change:e}); raise lqr.min_natural_freq_rad_s"
    )]
    RiccatiNotConverged {
        iterations: usize,
        relative_change: f64,
    },
}

/// Joint-space 7x7 matrix.
type M7 = SMatrix<f64, DOF, DOF>;
/// Joint-space vector.
type V7 = SVector<f64, DOF>;
/// LQR state dimension: joint position errors and velocities.
const NX: usize = 2 * DOF;
/// 14x14 state matrix.
pub type StateMatrix = SMatrix<f64, NX, NX>;
/// 14x7 input matrix.
pub type InputMatrix = SMatrix<f64, NX, DOF>;
/// 7x14 feedback gain: `u = -K x`.
pub type GainMatrix = SMatrix<f64, DOF, NX>;

/// Largest number of Riccati iterations before [`ControlError::RiccatiNotConverged`].
pub const MAX_RICCATI_ITERATIONS: usize = 100_000;
/// Relative change of the Riccati solution (max-abs norm) at which the iteration stops.
const RICCATI_TOLERANCE: f64 = 1e-11;

/// A target state: a Gaussian in joint space.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    /// Mean joint angles, rad.
    pub mean: [f64; DOF],
    /// Covariance, rad^2 (symmetric positive semi-definite; the regulator regularises it).
    pub covariance: [[f64; DOF]; DOF],
}

impl Component {
    /// The components of a fitted discretisation, in state order.
    pub fn all_from(d: &Discretisation) -> Vec<Component> {
        d.means
            .iter()
            .zip(&d.covariances)
            .map(|(mean, covariance)| Component {
                mean: *mean,
                covariance: *covariance,
            })
            .collect()
    }

    /// The first non-finite field, if any.
    pub fn non_finite_field(&self) -> Option<&'static str> {
        if self.mean.iter().any(|v| !v.is_finite()) {
            Some("mean")
        } else if self.covariance.iter().flatten().any(|v| !v.is_finite()) {
            Some("covariance")
        } else {
            None
        }
    }
}

/// Weights of the joint-space regulator (see the module docs for their meaning).
#[derive(Debug, Clone, PartialEq)]
pub struct LqrParams {
    /// Closed-loop natural frequency of the tightest direction of the target (its largest
    /// precision eigenvalue), rad/s (default 4); in (0, 20].
    pub max_natural_freq_rad_s: f64,
    /// Floor of the natural frequency of every other direction, rad/s (default 1.5); in
    /// [0.2, `max_natural_freq_rad_s`].
    pub min_natural_freq_rad_s: f64,
    /// Velocity block of `Q`, `velocity_weight * I`, in 1/s^2 with `R = I` (default 1); in
    /// [0, 1000].
    pub velocity_weight: f64,
    /// Floor of the target covariance's eigenvalues, rad^2 (default 1e-5, a 3.2 mrad standard
    /// deviation, about the motors' gravity sag); in (0, 1]. Makes rank-deficient covariances
    /// usable and bounds the precision used for the arrival test.
    pub min_variance_rad2: f64,
}

impl Default for LqrParams {
    fn default() -> Self {
        Self {
            max_natural_freq_rad_s: 4.0,
            min_natural_freq_rad_s: 1.5,
            velocity_weight: 1.0,
            min_variance_rad2: 1e-5,
        }
    }
}

impl LqrParams {
    pub fn check(&self) -> Result<(), ControlError> {
        let w_max = self.max_natural_freq_rad_s;
        if !(w_max.is_finite() && w_max > 0.0 && w_max <= 20.0) {
            return bad("max_natural_freq_rad_s", w_max, "in (0, 20] rad/s");
        }
        let w_min = self.min_natural_freq_rad_s;
        if !(w_min.is_finite() && (0.2..=w_max).contains(&w_min)) {
            return bad(
                "min_natural_freq_rad_s",
                w_min,
                "in [0.2, max_natural_freq_rad_s] rad/s",
            );
        }
        let v = self.velocity_weight;
        if !(v.is_finite() && (0.0..=1000.0).contains(&v)) {
            return bad("velocity_weight", v, "in [0, 1000] 1/s^2");
        }
        let s = self.min_variance_rad2;
        if !(s.is_finite() && s > 0.0 && s <= 1.0) {
            return bad("min_variance_rad2", s, "in (0, 1] rad^2");
        }
        Ok(())
    }
}

fn bad(name: &'static str, value: f64, expected: &'static str) -> Result<(), ControlError> {
    Err(ControlError::Parameter {
        name,
        value,
        expected,
    })
}

/// The discrete double integrator at `period_secs` with the acceleration held over the period
/// (exact): `(A, B)` for the state `(q, qdot)`.
pub fn double_integrator(period_secs: f64) -> (StateMatrix, InputMatrix) {
    let t = period_secs;
    let mut a = StateMatrix::identity();
    let mut b = InputMatrix::zeros();
    for j in 0..DOF {
        a[(j, DOF + j)] = t;
        b[(j, j)] = 0.5 * t * t;
        b[(DOF + j, j)] = t;
    }
    (a, b)
}

/// The regulator towards one target component.
#[derive(Debug, Clone, PartialEq)]
pub struct JointLqr {
    mean: V7,
    gain: GainMatrix,
    /// Inverse of the regularised covariance, 1/rad^2 (for the Mahalanobis distance).
    precision: M7,
    /// Eigenvalues of `Q_pos`, 1/s^4, ascending with the covariance's eigenvalues descending.
    position_weights: [f64; DOF],
    period_secs: f64,
    riccati_iterations: usize,
}

impl JointLqr {
    /// Regularises the component's covariance, builds `Q` from its precision and solves the
    /// discrete Riccati equation at the control period `period_secs` (in (0, 0.1] s).
    pub fn new(
        component: &Component,
        params: &LqrParams,
        period_secs: f64,
    ) -> Result<Self, ControlError> {
        params.check()?;
        if !(period_secs.is_finite() && period_secs > 0.0 && period_secs <= 0.1) {
            bad("control period", period_secs, "in (0, 0.1] s")?;
        }
        if let Some(field) = component.non_finite_field() {
            return Err(ControlError::Parameter {
                name: if field == "mean" {
                    "component mean"
                } else {
                    "component covariance"
                },
                value: f64::NAN,
                expected: "finite",
            });
        }
        let c = &component.covariance;
        let cov = M7::from_fn(|i, j| 0.5 * (c[i][j] + c[j][i]));
        let eig = cov.symmetric_eigen();
        let variances = eig.eigenvalues.map(|s| s.max(params.min_variance_rad2));
        let precisions = variances.map(|s| 1.0 / s);
        let top = precisions.max();
        let w_max4 = params.max_natural_freq_rad_s.powi(4);
        let floor = (params.min_natural_freq_rad_s / params.max_natural_freq_rad_s).powi(4);
        let weights = precisions.map(|l| w_max4 * (l / top).max(floor));
        let v = eig.eigenvectors;
        let symmetric = |m: M7| 0.5 * (m + m.transpose());
        let q_pos = symmetric(v * M7::from_diagonal(&weights) * v.transpose());
        let precision = symmetric(v * M7::from_diagonal(&precisions) * v.transpose());

        let mut q = StateMatrix::zeros();
        q.fixed_view_mut::<DOF, DOF>(0, 0).copy_from(&q_pos);
        for j in 0..DOF {
            q[(DOF + j, DOF + j)] = params.velocity_weight;
        }
        let (gain, riccati_iterations) = solve_riccati(&q, period_secs)?;
        let mut position_weights = [0.0; DOF];
        for (w, &x) in position_weights.iter_mut().zip(weights.iter()) {
            *w = x;
        }
        position_weights.sort_by(f64::total_cmp);
        Ok(Self {
            mean: V7::from(component.mean),
            gain,
            precision,
            position_weights,
            period_secs,
            riccati_iterations,
        })
    }

    /// The feedback gain `K`: `u = -K (q - mu, qdot)`.
    pub fn gain(&self) -> &GainMatrix {
        &self.gain
    }

    /// `A - B K` of the discrete model at the control period.
    pub fn closed_loop(&self) -> StateMatrix {
        let (a, b) = double_integrator(self.period_secs);
        a - b * self.gain
    }

    /// Control period the gain was computed for, seconds.
    pub fn period_secs(&self) -> f64 {
        self.period_secs
    }

    /// Riccati iterations it took to converge.
    pub fn riccati_iterations(&self) -> usize {
        self.riccati_iterations
    }

    /// Eigenvalues of the position block of `Q` (ascending), 1/s^4: each lies in
    /// `[w_min^4, w_max^4]`.
    pub fn position_weights(&self) -> [f64; DOF] {
        self.position_weights
    }

    /// The unclamped commanded acceleration at `(q, qdot)`, rad/s^2.
    pub fn acceleration(&self, q_rad: &[f64; DOF], qdot_rad_s: &[f64; DOF]) -> [f64; DOF] {
        let mut x = SVector::<f64, NX>::zeros();
        for j in 0..DOF {
            x[j] = q_rad[j] - self.mean[j];
            x[DOF + j] = qdot_rad_s[j];
        }
        let u = -(self.gain * x);
        let mut out = [0.0; DOF];
        for (o, &v) in out.iter_mut().zip(u.iter()) {
            *o = v;
        }
        out
    }

    /// Mahalanobis distance of `q` to the target mean under the regularised covariance.
    pub fn mahalanobis(&self, q_rad: &[f64; DOF]) -> f64 {
        let e = V7::from(*q_rad) - self.mean;
        (e.transpose() * self.precision * e)[(0, 0)].max(0.0).sqrt()
    }
}

/// Iterates `P <- Q + A'PA - A'PB (R + B'PB)^-1 B'PA` (`R = I`) from `P = Q` to a fixed point;
/// returns the gain `(R + B'PB)^-1 B'PA` and the iteration count.
fn solve_riccati(q: &StateMatrix, period_secs: f64) -> Result<(GainMatrix, usize), ControlError> {
    let (a, b) = double_integrator(period_secs);
    let r = M7::identity();
    let gain_of = |p: &StateMatrix| -> Option<GainMatrix> {
        let btp = b.transpose() * p;
        let s = r + btp * b;
        s.cholesky().map(|c| c.solve(&(btp * a)))
    };
    let not_converged = |iterations, relative_change| ControlError::RiccatiNotConverged {
        iterations,
        relative_change,
    };
    let mut p = *q;
    let mut change = f64::INFINITY;
    for it in 1..=MAX_RICCATI_ITERATIONS {
        let k = gain_of(&p).ok_or(not_converged(it, f64::NAN))?;
        let next = q + a.transpose() * p * (a - b * k);
        let next = 0.5 * (next + next.transpose());
        let scale = next.amax();
        change = (next - p).amax() / scale;
        p = next;
        if !change.is_finite() {
            return Err(not_converged(it, change));
        }
        if change <= RICCATI_TOLERANCE {
            let k = gain_of(&p).ok_or(not_converged(it, change))?;
            return Ok((k, it));
        }
    }
    Err(not_converged(MAX_RICCATI_ITERATIONS, change))
}
