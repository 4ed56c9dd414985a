//! `ground-resonance`: Hammond's N-bladed rotor with lag hinges on a pitching and rolling body.
//!
//! C. E. Hammond, "An Application of Floquet Theory to Prediction of Mechanical Instability",
//! J. AHS 19(4), 1974. SI units, time in seconds, period T = 2π/Ω (one revolution).
//!
//! Blade k = 1..N (state `xi{k}`) sits at azimuth ψ_k = Ωt + 2π(k−1)/N, so blade 1 is the one at
//! ψ = Ωt (the i of ψ_i = Ωt + 2πi/N in `docs/models.md` is k − 1 and runs 0..N−1). Its lag ξ_k
//! is positive in the direction of rotation. The hub moves by x (fore-aft) and y (lateral):
//!
//! ```text
//! I_b ξ̈_k + c_k ξ̇_k + (k_ξ + e S_b Ω²) ξ_k + S_b(−sinψ_k ẍ + cosψ_k ÿ) = 0
//! (m_x + N m_b) ẍ + c_x ẋ + k_x x + S_b Σ_k d²/dt²(−sinψ_k ξ_k) = F_x
//! (m_y + N m_b) ÿ + c_y ẏ + k_y y + S_b Σ_k d²/dt²( cosψ_k ξ_k) = F_y
//! d²/dt²(sinψ ξ) = sinψ ξ̈ + 2Ω cosψ ξ̇ − Ω² sinψ ξ
//! d²/dt²(cosψ ξ) = cosψ ξ̈ − 2Ω sinψ ξ̇ − Ω² cosψ ξ
//! ```
//!
//! The hub is at height h above the body's pivot: x = h·pitch, y = −h·roll. The control is a
//! base roll moment M (N·m), F_y = −M/h, F_x = 0. Multiplying the x equation by h and the y
//! equation by −h (virtual work of δpitch, δroll) gives, with q = (ξ_1..ξ_N, pitch, roll), the
//! symmetric configuration-dependent mass matrix
//!
//! ```text
//! M(t) = [ I_b·1_N        −S_b h s    −S_b h c ]     s_k = sinψ_k, c_k = cosψ_k
//!        [ −S_b h sᵀ    (m_x+N m_b)h²     0     ]
//!        [ −S_b h cᵀ        0      (m_y+N m_b)h² ]
//! pitch row: … + c_x h² pitch' + k_x h² pitch − S_b h Σ(2Ω c_k ξ̇_k − Ω² s_k ξ_k) = 0
//! roll row:  … + c_y h² roll'  + k_y h² roll  + S_b h Σ(2Ω s_k ξ̇_k + Ω² c_k ξ_k) = M
//! ```
//!
//! Each right-hand side call solves M(t) q̈ = r by block elimination on the stack: the blade
//! block is I_b·1, so the 2 × 2 Schur complement h²·diag(m_x+N m_b, m_y+N m_b) − (S_b h)²/I_b
//! Σ_k (s_k, c_k)(s_k, c_k)ᵀ is solved first and the blade accelerations follow. That complement
//! is positive definite for every ψ exactly when min(m_x, m_y) + N m_b > λ S_b²/I_b with λ = N/2
//! for N ≥ 3 and λ = N for N ≤ 2 (the largest eigenvalue of Σ_k (s_k, c_k)(s_k, c_k)ᵀ); the
//! constructor checks it. (A real blade has S_b² ≤ m_b I_b, which implies it.)
//!
//! States: ξ_1..ξ_N, pitch, roll, ξ̇_1..ξ̇_N, pitch rate, roll rate (rad, rad/s); one control M.
//! No trim constraints: this is a stabilization problem.

use super::ModelInfo;
use crate::error::{Error, ModelError, Result};
use crate::model::{Model, ModelSpec, ParamSpec, Params, Tangent};
use std::f64::consts::PI;

/// The largest number of blades (the right-hand side works in fixed-size stack arrays).
pub const MAX_BLADES: usize = 8;

const SPECS: &[ParamSpec] = &[
    ParamSpec::new("N", 4.0, 1.0, MAX_BLADES as f64, "number of blades (integer)"),
    ParamSpec::new("m_b", 94.9, 0.0, 1e5, "blade mass, kg"),
    ParamSpec::new("S_b", 289.1, 0.0, 1e6, "blade first mass moment about the lag hinge, kg·m"),
    ParamSpec::new("I_b", 1084.7, 1e-6, 1e7, "blade mass moment of inertia about the lag hinge, kg·m²"),
    ParamSpec::new("e", 0.3048, 0.0, 100.0, "lag hinge offset from the shaft, m"),
    ParamSpec::new("k_xi", 0.0, 0.0, 1e10, "lag spring, N·m/rad"),
    ParamSpec::new("c_xi", 4067.5, 0.0, 1e9, "lag damper of each working blade, N·m·s/rad"),
    ParamSpec::new("m_x", 8026.6, 0.0, 1e8, "effective body mass in x (fore-aft, pitch), kg"),
    ParamSpec::new("m_y", 3283.6, 0.0, 1e8, "effective body mass in y (lateral, roll), kg"),
    ParamSpec::new("k_x", 1_240_481.8, 0.0, 1e11, "hub stiffness in x, N/m"),
    ParamSpec::new("k_y", 1_240_481.8, 0.0, 1e11, "hub stiffness in y, N/m"),
    ParamSpec::new("c_x", 51_078.7, 0.0, 1e10, "hub damping in x, N·s/m"),
    ParamSpec::new("c_y", 25_539.35, 0.0, 1e10, "hub damping in y, N·s/m"),
    ParamSpec::new("Omega", 27.0, 0.1, 1e3, "rotor speed, rad/s"),
    ParamSpec::new("inoperative", 1.0, 0.0, MAX_BLADES as f64, "blade (1..N) whose lag damper is off; 0 = none"),
    ParamSpec::new("h", 1.0, 1e-3, 100.0, "hub height above the body pivot, m (x = h·pitch, y = −h·roll)"),
];

/// The registry entry.
pub static INFO: ModelInfo = ModelInfo {
    name: "ground-resonance",
    doc: "Hammond's ground resonance: N lagging blades on a pitching and rolling body (linear, 2N+4 states, 1 roll-moment control)",
    params: SPECS,
    constraint_sets: &[],
    build: |given, _constraints| Ok(Box::new(GroundResonance::new(given)?)),
};

/// The ground-resonance model; see the module documentation.
#[derive(Debug, Clone)]
pub struct GroundResonance {
    n: usize,
    omega: f64,
    i_b: f64,
    /// S_b h.
    s_h: f64,
    /// Rotating lag stiffness k_ξ + e S_b Ω².
    k_lag: f64,
    /// Lag damper of each blade (0 for the inoperative one).
    c_blade: [f64; MAX_BLADES],
    /// (sin, cos) of the blade phase 2π(k−1)/N.
    phase: [(f64, f64); MAX_BLADES],
    /// (m_x + N m_b) h², (m_y + N m_b) h².
    mx_h2: f64,
    my_h2: f64,
    cx_h2: f64,
    cy_h2: f64,
    kx_h2: f64,
    ky_h2: f64,
    inoperative: usize,
    steps: usize,
    spec: ModelSpec,
}

/// The reference angle of the stabilization defaults: the size of the default roll step and the
/// angle reference θ_ref of the Riccati scaling (1°, in rad).
pub const REFERENCE_ANGLE: f64 = std::f64::consts::PI / 180.0;

fn integer(p: &Params, name: &str) -> Result<usize> {
    let v = p.value(name);
    if v.fract() != 0.0 {
        return Err(Error::invalid(format!("parameter '{name}' of model 'ground-resonance'"), format!("{v} is not an integer")));
    }
    Ok(v as usize)
}

impl GroundResonance {
    /// Build from (name, value) pairs; unknown names, values out of range, a non-integer `N`
    /// or `inoperative`, `inoperative > N` and a mass matrix that is not positive definite are
    /// errors naming the parameter.
    pub fn new(given: &[(String, f64)]) -> Result<Self> {
        let p = Params::new("ground-resonance", SPECS, given)?;
        let n = integer(&p, "N")?;
        let inoperative = integer(&p, "inoperative")?;
        if inoperative > n {
            return Err(Error::invalid(
                "parameter 'inoperative' of model 'ground-resonance'",
                format!("blade {inoperative} does not exist on a {n}-bladed rotor (use 1..{n}, or 0 for none)"),
            ));
        }
        let v = |name: &str| p.value(name);
        let (m_b, s_b, i_b, e, h) = (v("m_b"), v("S_b"), v("I_b"), v("e"), v("h"));
        let omega = v("Omega");
        let nf = n as f64;
        let (mx, my) = (v("m_x") + nf * m_b, v("m_y") + nf * m_b);
        let lam = if n >= 3 { nf / 2.0 } else { nf };
        let coupling = lam * s_b * s_b / i_b;
        if mx.min(my) <= coupling {
            return Err(Error::invalid(
                "parameters 'm_x', 'm_y', 'm_b', 'S_b', 'I_b' of model 'ground-resonance'",
                format!(
                    "the mass matrix is not positive definite: min(m_x, m_y) + N·m_b = {} must exceed {} S_b²/I_b = {coupling} \
                     (a rigid blade has S_b² ≤ m_b·I_b)",
                    mx.min(my),
                    lam
                ),
            ));
        }
        let mut c_blade = [0.0; MAX_BLADES];
        let mut phase = [(0.0, 1.0); MAX_BLADES];
        for k in 0..n {
            c_blade[k] = if k + 1 == inoperative { 0.0 } else { v("c_xi") };
            phase[k] = (2.0 * PI * k as f64 / nf).sin_cos();
        }
        let mut gr = GroundResonance {
            n,
            omega,
            i_b,
            s_h: s_b * h,
            k_lag: v("k_xi") + e * s_b * omega * omega,
            c_blade,
            phase,
            mx_h2: mx * h * h,
            my_h2: my * h * h,
            cx_h2: v("c_x") * h * h,
            cy_h2: v("c_y") * h * h,
            kx_h2: v("k_x") * h * h,
            ky_h2: v("k_y") * h * h,
            inoperative,
            steps: 0,
            spec: ModelSpec::new("ground-resonance", 2 * n + 4, 1, 0, 2.0 * PI / omega),
        };
        gr.steps = gr.steps_for_accuracy();
        gr.spec = gr.build_spec(&p, my)?;
        Ok(gr)
    }

    /// The spec: names, units (rad, rad/s, N·m; time in s), and the stabilization defaults.
    ///
    /// Riccati scaling: θ_ref = 1° ([`REFERENCE_ANGLE`]) for every angle (the lags ξ_k, pitch,
    /// roll) and θ_ref·Ω for every rate: the model's motions are at frequencies of the order of
    /// Ω (in the blade frame the regressing and advancing lag whirl at |ω − Ω| ≈ 8–10 rad/s, the
    /// body modes at 12–19 rad/s, the advancing lag reaches 37 rad/s at Ω = 27 rad/s). The
    /// moment reference is the base roll moment whose impulse over one revolution, M_ref·T,
    /// gives the roll inertia (m_y + N m_b) h² the reference rate θ_ref·Ω: M_ref = (m_y + N m_b)
    /// h² θ_ref Ω² / 2π (7418 N·m at the defaults). The observer's measurement reference is a
    /// tenth of that of the measured quantity (pitch and roll known to 0.1° when θ_ref = 1°).
    /// The default disturbance is a roll step of 1° (everything else at rest), the paper's "step
    /// input in roll"; a stabilization flies 150 periods controlled (the default run settles to
    /// 1e-8 in under 90) and 40 free (the unstable multiplier 1.078 grows the roll step about
    /// 20-fold).
    fn build_spec(&self, p: &Params, m_y_total: f64) -> Result<ModelSpec> {
        let n = self.n;
        let ns = 2 * n + 4;
        let mut state_names: Vec<String> = (1..=n).map(|k| format!("xi{k}")).collect();
        state_names.push("pitch".into());
        state_names.push("roll".into());
        state_names.extend((1..=n).map(|k| format!("xi{k}_dot")));
        state_names.push("pitch_dot".into());
        state_names.push("roll_dot".into());
        let half = |a: &str, b: &str| -> Vec<String> { (0..ns).map(|i| if i < ns / 2 { a } else { b }.to_string()).collect() };
        let mut state_groups = vec!["lag".to_string(); ns];
        for (i, g) in [(n, "pitch"), (n + 1, "roll"), (2 * n + 2, "pitch"), (2 * n + 3, "roll")] {
            state_groups[i] = g.into();
        }
        let mut state_angles = vec![false; ns];
        state_angles[n] = true;
        state_angles[n + 1] = true;
        let omega = self.omega;
        // angles (the first half) θ_ref, rates (the second half) θ_ref·Ω
        let state_scales: Vec<f64> = (0..ns).map(|i| if i < ns / 2 { REFERENCE_ANGLE } else { REFERENCE_ANGLE * omega }).collect();
        let h = p.value("h");
        let inertia = m_y_total * (h * h);
        let moment = inertia * REFERENCE_ANGLE * (omega * omega) / (2.0 * PI);
        let mut disturbance = vec![0.0; ns];
        disturbance[n + 1] = REFERENCE_ANGLE;
        ModelSpec {
            steps_per_period: self.steps,
            state_names,
            control_names: vec!["roll_moment".into()],
            // A state (rad or rad/s) above 1e4 is divergence: at rotor frequencies (up to about
            // 2Ω) that is a lag of a few hundred radians, far outside any physical motion of this
            // linear model, yet far above the small perturbations of a Floquet analysis.
            state_bound: 1e4,
            time_unit: "s".into(),
            rate_unit: "1/s".into(),
            state_units: half("rad", "rad/s"),
            control_units: vec!["N·m".into()],
            state_angles,
            state_groups,
            state_scales: Some(state_scales),
            control_scales: Some(vec![moment]),
            output_scale_factor: Some(0.1),
            default_disturbance: disturbance,
            default_periods: (150, 40),
            parameters: SPECS.iter().map(|s| (s.name.to_string(), p.value(s.name))).collect(),
            ..ModelSpec::new("ground-resonance", ns, 1, 0, 2.0 * PI / omega)
        }
        .validated()
    }

    /// Default RK4 steps per revolution: the largest step h_max with h_max·ω_max ≤ 1/16, where
    /// ω_max bounds the fastest frozen-time rate of the system (see `docs/ground_resonance.md`
    /// for the convergence study), at least 256, rounded up to a multiple of 8N so that
    /// per-blade-passage sampling divides the period evenly.
    fn steps_for_accuracy(&self) -> usize {
        let nf = self.n as f64;
        let lam = if self.n >= 3 { nf / 2.0 } else { nf };
        // Effective inertias with the coupling removed (the Schur complements), which raise the
        // frozen-time frequencies above the uncoupled ones.
        let g = self.s_h * self.s_h / self.i_b;
        let (mx, my) = (self.mx_h2 - lam * g, self.my_h2 - lam * g);
        let i_eff = self.i_b - lam * self.s_h * self.s_h / self.mx_h2.min(self.my_h2);
        let c_max = self.c_blade.iter().copied().fold(0.0, f64::max);
        let rate = |m: f64, c: f64, k: f64| c / m + (k / m).sqrt();
        // Blade coordinates see the fixed-frame frequencies shifted by ±Ω.
        let w_lag = rate(i_eff, c_max, self.k_lag);
        let w_body = rate(mx, self.cx_h2, self.kx_h2).max(rate(my, self.cy_h2, self.ky_h2));
        let w_max = self.omega + w_lag.max(w_body);
        let t = 2.0 * PI / self.omega;
        let steps = (16.0 * w_max * t).ceil().max(256.0) as usize;
        let q = 8 * self.n;
        steps.div_ceil(q) * q
    }

    #[inline]
    fn sin_cos(&self, t: f64, s: &mut [f64; MAX_BLADES], c: &mut [f64; MAX_BLADES]) {
        let (s0, c0) = (self.omega * t).sin_cos();
        for k in 0..self.n {
            let (sp, cp) = self.phase[k];
            s[k] = s0 * cp + c0 * sp;
            c[k] = c0 * cp - s0 * sp;
        }
    }
}

impl Model for GroundResonance {
    /// The model is linear and homogeneous in (x, Θ): f = A(t)x + B(t)Θ, so its directional
    /// derivative is f itself at the direction, and the exact Jacobian of the period map is the
    /// RK4 map applied to the directions (see [`Tangent`] below).
    fn tangent(&self) -> Option<&dyn Tangent> {
        Some(self)
    }
    fn spec(&self) -> &ModelSpec {
        &self.spec
    }
    fn passages_per_period(&self) -> usize {
        if self.inoperative == 0 {
            self.n
        } else {
            1
        }
    }
    /// At t = T/N blade k sits where blade k + 1 sat at t = 0 (blade N where blade 1 sat): the
    /// equivalent state at t = 0 has blade k + 1's coordinates equal to blade k's, i.e. the
    /// blade angles and rates are shifted cyclically by one place; the body states stay.
    fn relabel_passage(&self, x: &mut [f64]) {
        let n = self.n;
        x[..n].rotate_right(1);
        x[n + 2..2 * n + 2].rotate_right(1);
    }
    #[inline]
    fn rhs(&self, t: f64, x: &[f64], theta: &[f64], dx: &mut [f64]) -> std::result::Result<(), ModelError> {
        let n = self.n;
        let (om, s_h, i_b) = (self.omega, self.s_h, self.i_b);
        let mut s = [0.0; MAX_BLADES];
        let mut c = [0.0; MAX_BLADES];
        self.sin_cos(t, &mut s, &mut c);
        let (pitch, roll) = (x[n], x[n + 1]);
        let (pitch_d, roll_d) = (x[2 * n + 2], x[2 * n + 3]);
        let xi_d = &x[n + 2..2 * n + 2];
        // Blade rows: I_b ξ̈_k + (hub coupling) = r_k; body rows: (body inertia) + coupling = R.
        let mut r = [0.0; MAX_BLADES];
        let mut r_pitch = -self.cx_h2 * pitch_d - self.kx_h2 * pitch;
        let mut r_roll = -self.cy_h2 * roll_d - self.ky_h2 * roll + theta[0];
        let (mut ss, mut sc, mut cc, mut sr, mut cr) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for k in 0..n {
            let (xk, vk, sk, ck) = (x[k], xi_d[k], s[k], c[k]);
            r[k] = -self.c_blade[k] * vk - self.k_lag * xk;
            r_pitch += s_h * (2.0 * om * ck * vk - om * om * sk * xk);
            r_roll -= s_h * (2.0 * om * sk * vk + om * om * ck * xk);
            ss += sk * sk;
            sc += sk * ck;
            cc += ck * ck;
            sr += sk * r[k];
            cr += ck * r[k];
        }
        // Schur complement on (pitch, roll): ξ̈_k = (r_k + S_b h (s_k pitch'' + c_k roll''))/I_b.
        let g = s_h * s_h / i_b;
        let (a11, a12, a22) = (self.mx_h2 - g * ss, -g * sc, self.my_h2 - g * cc);
        let (b1, b2) = (r_pitch + s_h / i_b * sr, r_roll + s_h / i_b * cr);
        let det = a11 * a22 - a12 * a12;
        let pitch_dd = (a22 * b1 - a12 * b2) / det;
        let roll_dd = (a11 * b2 - a12 * b1) / det;
        dx[..n].copy_from_slice(xi_d);
        dx[n] = pitch_d;
        dx[n + 1] = roll_d;
        for k in 0..n {
            dx[n + 2 + k] = (r[k] + s_h * (s[k] * pitch_dd + c[k] * roll_dd)) / i_b;
        }
        dx[2 * n + 2] = pitch_dd;
        dx[2 * n + 3] = roll_dd;
        Ok(())
    }
}

impl Tangent for GroundResonance {
    /// f(t, x, Θ) and, for each of the k directions, ∂f/∂x·xt + ∂f/∂Θ·tht = f(t, xt, tht): the
    /// right-hand side is linear and homogeneous in (x, Θ) (no forcing term), so this is exact.
    fn rhs_tangent(&self, t: f64, x: &[f64], theta: &[f64], k: usize, xt: &[f64], tht: &[f64], dx: &mut [f64], dxt: &mut [f64]) -> std::result::Result<(), ModelError> {
        self.rhs(t, x, theta, dx)?;
        let (n, m) = (self.spec.n_states, self.spec.n_controls);
        for j in 0..k {
            self.rhs(t, &xt[j * n..(j + 1) * n], &tht[j * m..(j + 1) * m], &mut dxt[j * n..(j + 1) * n])?;
        }
        Ok(())
    }
    /// No trim constraints.
    fn constraints_tangent(&self, _t: f64, _x: &[f64], _theta: &[f64], _k: usize, _xt: &[f64], _tht: &[f64], _g: &mut [f64], _gt: &mut [f64]) -> std::result::Result<(), ModelError> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(given: &[(&str, f64)]) -> GroundResonance {
        let g: Vec<(String, f64)> = given.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        GroundResonance::new(&g).unwrap()
    }

    fn err(given: &[(&str, f64)]) -> String {
        let g: Vec<(String, f64)> = given.iter().map(|(k, v)| (k.to_string(), *v)).collect();
        GroundResonance::new(&g).unwrap_err().to_string()
    }

    #[test]
    fn the_exact_jacobian_is_the_period_map_of_the_directions() {
        // linear and homogeneous: column j of ∂x(τ)/∂[x0; Θ] is x(τ) from x0 = e_j (or Θ = e_j)
        use crate::integrate::{period_map, MapOptions};
        use crate::jacobian::{jacobian, Difference, JacobianOptions};
        let m = model(&[]);
        let n = m.n_states();
        let o = MapOptions::default();
        let exact = JacobianOptions { difference: Difference::Exact, ..Default::default() };
        let x0: Vec<f64> = (0..n).map(|i| 1e-3 * (i as f64 + 1.0).cos()).collect();
        let jac = jacobian(&m, &x0, &[250.0], &o, &exact).unwrap();
        for j in 0..=n {
            let (mut e, mut th) = (vec![0.0; n], vec![0.0]);
            if j < n { e[j] = 1.0 } else { th[0] = 1.0 }
            let col = period_map(&m, &e, &th, &o).unwrap().x;
            for (i, &c) in col.iter().enumerate() {
                let want = c - if i == j { 1.0 } else { 0.0 };
                let got = jac.j[(i, j)];
                assert!((got - want).abs() <= 1e-12 * (1.0 + want.abs()), "J[{i},{j}] = {got}, x(τ) of the direction: {want}");
            }
        }
        let central = JacobianOptions { difference: Difference::Central, ..Default::default() };
        let fd = jacobian(&m, &x0, &[250.0], &o, &central).unwrap();
        for i in 0..n {
            for j in 0..n {
                let (a, b) = (jac.j[(i, j)], fd.j[(i, j)]);
                assert!((a - b).abs() <= 1e-6 * (1.0 + a.abs()), "J[{i},{j}]: exact {a}, central {b}");
            }
        }
    }

    use crate::test_rng::Rng;

    /// Dense Gaussian elimination with partial pivoting (test only).
    fn solve(mut a: Vec<Vec<f64>>, mut b: Vec<f64>) -> Vec<f64> {
        let n = b.len();
        for col in 0..n {
            let p = (col..n).max_by(|&i, &j| a[i][col].abs().total_cmp(&a[j][col].abs())).unwrap();
            a.swap(col, p);
            b.swap(col, p);
            let pivot = a[col].clone();
            for row in col + 1..n {
                let f = a[row][col] / pivot[col];
                a[row][col..].iter_mut().zip(&pivot[col..]).for_each(|(v, p)| *v -= f * p);
                b[row] -= f * b[col];
            }
        }
        let mut x = vec![0.0; n];
        for row in (0..n).rev() {
            let s: f64 = (row + 1..n).map(|k| a[row][k] * x[k]).sum();
            x[row] = (b[row] - s) / a[row][row];
        }
        x
    }

    /// The equations of docs/models.md §2 in x, y (forces), assembled densely and solved, with
    /// pitch = x/h, roll = −y/h and F_y = −M/h.
    fn reference_rhs(p: &[(&str, f64)], t: f64, x: &[f64], m_roll: f64) -> Vec<f64> {
        let get = |name: &str| p.iter().find(|(k, _)| *k == name).map(|(_, v)| *v).unwrap();
        let n = get("N") as usize;
        let (m_b, s_b, i_b, e, k_xi, c_xi) = (get("m_b"), get("S_b"), get("I_b"), get("e"), get("k_xi"), get("c_xi"));
        let (mx, my) = (get("m_x") + n as f64 * m_b, get("m_y") + n as f64 * m_b);
        let (om, h, inop) = (get("Omega"), get("h"), get("inoperative") as usize);
        // Unknowns: ξ̈_1..ξ̈_N, ẍ, ÿ.
        let dim = n + 2;
        let mut a = vec![vec![0.0; dim]; dim];
        let mut b = vec![0.0; dim];
        let (xh, yh) = (h * x[n], -h * x[n + 1]);
        let (xh_d, yh_d) = (h * x[2 * n + 2], -h * x[2 * n + 3]);
        for k in 0..n {
            let psi = om * t + 2.0 * PI * k as f64 / n as f64;
            let (s, c) = psi.sin_cos();
            let (xi, xi_d) = (x[k], x[n + 2 + k]);
            let ck = if k + 1 == inop { 0.0 } else { c_xi };
            a[k][k] = i_b;
            a[k][n] = -s_b * s;
            a[k][n + 1] = s_b * c;
            b[k] = -ck * xi_d - (k_xi + e * s_b * om * om) * xi;
            // d²/dt²(−sinψ ξ) = −(s ξ̈ + 2Ω c ξ̇ − Ω² s ξ)
            a[n][k] = -s_b * s;
            b[n] += s_b * (2.0 * om * c * xi_d - om * om * s * xi);
            // d²/dt²(cosψ ξ) = c ξ̈ − 2Ω s ξ̇ − Ω² c ξ
            a[n + 1][k] = s_b * c;
            b[n + 1] -= s_b * (-2.0 * om * s * xi_d - om * om * c * xi);
        }
        a[n][n] = mx;
        a[n + 1][n + 1] = my;
        b[n] += -get("c_x") * xh_d - get("k_x") * xh;
        b[n + 1] += -get("c_y") * yh_d - get("k_y") * yh - m_roll / h;
        let acc = solve(a, b);
        let mut dx = x[n + 2..].to_vec();
        dx.extend_from_slice(&acc[..n]);
        dx.push(acc[n] / h);
        dx.push(-acc[n + 1] / h);
        dx
    }

    const DEFAULTS: &[(&str, f64)] = &[
        ("N", 4.0),
        ("m_b", 94.9),
        ("S_b", 289.1),
        ("I_b", 1084.7),
        ("e", 0.3048),
        ("k_xi", 0.0),
        ("c_xi", 4067.5),
        ("m_x", 8026.6),
        ("m_y", 3283.6),
        ("k_x", 1_240_481.8),
        ("k_y", 1_240_481.8),
        ("c_x", 51_078.7),
        ("c_y", 25_539.35),
        ("Omega", 27.0),
        ("inoperative", 1.0),
        ("h", 1.0),
    ];

    fn with(over: &[(&'static str, f64)]) -> Vec<(&'static str, f64)> {
        let mut p = DEFAULTS.to_vec();
        for (k, v) in over {
            p.iter_mut().find(|(n, _)| n == k).unwrap().1 = *v;
        }
        p
    }

    #[test]
    fn rhs_matches_dense_assembly_of_the_force_equations() {
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for over in [
            vec![],
            vec![("N", 3.0), ("inoperative", 0.0), ("h", 1.7), ("k_xi", 2e5)],
            vec![("N", 5.0), ("inoperative", 4.0), ("h", 0.6)],
            vec![("N", 2.0), ("inoperative", 2.0), ("m_x", 500.0)],
            vec![("N", 8.0), ("inoperative", 8.0), ("Omega", 40.0)],
        ] {
            let p = with(&over);
            let m = model(&p);
            let ns = m.n_states();
            for _ in 0..20 {
                let t = 3.0 * rng.next();
                let x: Vec<f64> = (0..ns).map(|_| rng.next()).collect();
                let u = 1e4 * rng.next();
                let mut dx = vec![0.0; ns];
                m.rhs(t, &x, &[u], &mut dx).unwrap();
                let r = reference_rhs(&p, t, &x, u);
                for i in 0..ns {
                    assert!((dx[i] - r[i]).abs() <= 1e-10 * (1.0 + r[i].abs()), "{over:?} state {i}: {} vs {}", dx[i], r[i]);
                }
            }
        }
    }

    #[test]
    fn rhs_is_equivariant_under_the_blade_passage_relabelling() {
        // f(P x, t) = P f(x, t + T/N) when every damper works.
        let m = model(&with(&[("inoperative", 0.0), ("N", 5.0)]));
        let (ns, tau) = (m.n_states(), m.period() / 5.0);
        let mut rng = Rng(12345);
        for _ in 0..10 {
            let t = rng.next();
            let x: Vec<f64> = (0..ns).map(|_| rng.next()).collect();
            let mut px = x.clone();
            m.relabel_passage(&mut px);
            let (mut a, mut b) = (vec![0.0; ns], vec![0.0; ns]);
            m.rhs(t, &px, &[0.3], &mut a).unwrap();
            m.rhs(t + tau, &x, &[0.3], &mut b).unwrap();
            m.relabel_passage(&mut b);
            for i in 0..ns {
                assert!((a[i] - b[i]).abs() < 1e-10 * (1.0 + a[i].abs()), "state {i}");
            }
        }
    }

    fn rk4(m: &GroundResonance, t0: f64, t1: f64, steps: usize, x: &mut [f64]) {
        let ns = m.n_states();
        let h = (t1 - t0) / steps as f64;
        let (mut k1, mut k2, mut k3, mut k4, mut y) = (vec![0.0; ns], vec![0.0; ns], vec![0.0; ns], vec![0.0; ns], vec![0.0; ns]);
        for j in 0..steps {
            let t = t0 + j as f64 * h;
            m.rhs(t, x, &[0.0], &mut k1).unwrap();
            (0..ns).for_each(|i| y[i] = x[i] + 0.5 * h * k1[i]);
            m.rhs(t + 0.5 * h, &y, &[0.0], &mut k2).unwrap();
            (0..ns).for_each(|i| y[i] = x[i] + 0.5 * h * k2[i]);
            m.rhs(t + 0.5 * h, &y, &[0.0], &mut k3).unwrap();
            (0..ns).for_each(|i| y[i] = x[i] + h * k3[i]);
            m.rhs(t + h, &y, &[0.0], &mut k4).unwrap();
            (0..ns).for_each(|i| x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
        }
    }

    #[test]
    fn period_map_is_n_relabelled_passage_maps() {
        let m = model(&with(&[("inoperative", 0.0)]));
        assert_eq!(m.passages_per_period(), 4);
        let (ns, tt) = (m.n_states(), m.period());
        let steps = m.default_steps_per_period();
        assert_eq!(steps % 4, 0);
        let mut rng = Rng(777);
        let x0: Vec<f64> = (0..ns).map(|_| rng.next()).collect();
        let mut full = x0.clone();
        rk4(&m, 0.0, tt, steps, &mut full);
        let mut pass = x0.clone();
        for _ in 0..4 {
            rk4(&m, 0.0, tt / 4.0, steps / 4, &mut pass);
            m.relabel_passage(&mut pass);
        }
        for i in 0..ns {
            assert!((full[i] - pass[i]).abs() < 1e-12 * (1.0 + full[i].abs()), "state {i}: {} vs {}", full[i], pass[i]);
        }
        assert_eq!(model(DEFAULTS).passages_per_period(), 1);
    }

    #[test]
    fn default_steps_resolve_the_period_map() {
        // Doubling the steps changes x(T) by far less than the 1e-6 the Floquet checks need.
        for over in [vec![], vec![("Omega", 10.0)], vec![("Omega", 60.0), ("N", 3.0)]] {
            let m = model(&with(&over));
            let ns = m.n_states();
            let steps = m.default_steps_per_period();
            let mut rng = Rng(99);
            let x0: Vec<f64> = (0..ns).map(|_| rng.next()).collect();
            let (mut a, mut b) = (x0.clone(), x0);
            rk4(&m, 0.0, m.period(), steps, &mut a);
            rk4(&m, 0.0, m.period(), 2 * steps, &mut b);
            let scale = b.iter().fold(1.0_f64, |s, v| s.max(v.abs()));
            let diff = a.iter().zip(&b).fold(0.0_f64, |s, (p, q)| s.max((p - q).abs()));
            assert!(diff < 1e-7 * scale, "{over:?}: {diff} at {steps} steps");
        }
    }

    /// Monodromy over one sampling interval with the project's integrator (the model is linear
    /// and x(τ) = 0 for x(0) = 0, so column j is the map of the unit vector e_j).
    fn monodromy(m: &GroundResonance, samples: usize) -> crate::floquet::Floquet {
        use crate::integrate::{period_map, MapOptions};
        let opts = MapOptions { samples_per_period: samples, ..Default::default() };
        let ns = m.n_states();
        let cols: Vec<Vec<f64>> = (0..ns)
            .map(|j| {
                let mut e = vec![0.0; ns];
                e[j] = 1.0;
                period_map(m, &e, &[0.0], &opts).unwrap().x
            })
            .collect();
        let phi = faer::Mat::<f64>::from_fn(ns, ns, |r, c| cols[c][r]);
        crate::floquet::Floquet::new(phi.as_ref(), m.period() / samples as f64).unwrap()
    }

    #[test]
    fn revolution_multipliers_are_powers_of_the_passage_ones() {
        let m = model(&with(&[("inoperative", 0.0)]));
        let rev = monodromy(&m, 1);
        let pass = monodromy(&m, 4);
        let mut unmatched: Vec<_> = rev.multipliers.clone();
        for mu in &pass.multipliers {
            let p = mu.powi(4);
            let (j, d) = unmatched.iter().enumerate().map(|(j, r)| (j, (r - p).norm())).min_by(|a, b| a.1.total_cmp(&b.1)).unwrap();
            assert!(d < 1e-9, "{p:?}: nearest revolution multiplier is {d} away");
            unmatched.remove(j);
        }
    }

    #[test]
    fn one_inoperative_damper_destabilizes_the_default_rotor() {
        // The paper's Fig. 4: unstable with blade 1's damper off, stable with all working (the
        // Deutsch criterion holds at the defaults).
        assert!(monodromy(&model(DEFAULTS), 1).spectral_radius() > 1.0);
        assert!(monodromy(&model(&with(&[("inoperative", 0.0)])), 1).spectral_radius() < 1.0);
    }

    #[test]
    fn default_steps_follow_the_documented_rule() {
        // h·(Ω + ω_max) ≤ 1/16 per step, at least 256, a multiple of 8N (python/rotortrim/mbc.py
        // `default_steps_per_period` implements the same rule).
        assert_eq!(model(DEFAULTS).default_steps_per_period(), 256);
        assert_eq!(model(&with(&[("Omega", 10.0)])).default_steps_per_period(), 384);
        assert_eq!(model(&with(&[("Omega", 5.0)])).default_steps_per_period(), 640);
        assert_eq!(model(&with(&[("N", 3.0), ("Omega", 20.0)])).default_steps_per_period(), 264);
    }

    #[test]
    fn names_and_registry() {
        let m = crate::models::builtin("ground-resonance", &[("N".to_string(), 3.0)], "").unwrap();
        assert_eq!(m.n_states(), 10);
        assert_eq!(m.state_names(), ["xi1", "xi2", "xi3", "pitch", "roll", "xi1_dot", "xi2_dot", "xi3_dot", "pitch_dot", "roll_dot"]);
        assert_eq!((m.n_controls(), m.n_constraints()), (1, 0));
        assert!((m.period() - 2.0 * PI / 27.0).abs() < 1e-15);
    }

    #[test]
    fn stabilization_defaults_follow_their_definitions() {
        let given = [("N".to_string(), 3.0), ("Omega".to_string(), 20.0), ("h".to_string(), 1.5), ("m_y".to_string(), 3000.0)];
        let m = GroundResonance::new(&given).unwrap();
        let s = m.spec();
        let (n, om) = (s.n_states, 20.0);
        let names = &s.state_names;
        let sx = s.state_scales.as_ref().unwrap();
        for (i, name) in names.iter().enumerate() {
            let want = if name.ends_with("_dot") { REFERENCE_ANGLE * om } else { REFERENCE_ANGLE };
            assert!((sx[i] - want).abs() <= 1e-15 * want, "{name}: {}", sx[i]);
            assert_eq!(s.state_units[i], if name.ends_with("_dot") { "rad/s" } else { "rad" });
            assert_eq!(s.default_disturbance[i], if name == "roll" { 1f64.to_radians() } else { 0.0 }, "{name}");
        }
        // M_ref·T gives the roll inertia (m_y + N m_b) h² the reference rate θ_ref·Ω
        let moment = s.control_scales.as_ref().unwrap()[0];
        let inertia = (3000.0 + 3.0 * 94.9) * 1.5 * 1.5;
        assert!((moment * s.period - inertia * REFERENCE_ANGLE * om).abs() < 1e-12 * moment * s.period);
        assert_eq!((s.output_scale_factor, s.default_periods, n), (Some(0.1), (150, 40), 10));
        assert_eq!((s.time_unit.as_str(), s.rate_unit.as_str(), s.control_units[0].as_str()), ("s", "1/s", "N·m"));
    }

    #[test]
    fn invalid_parameters_are_rejected_by_name() {
        assert!(err(&[("m_b", -1.0)]).contains("'m_b'"));
        assert!(err(&[("m_x", -5.0)]).contains("'m_x'"));
        assert!(err(&[("N", 2.5)]).contains("not an integer"));
        assert!(err(&[("N", 9.0)]).contains("'N'"));
        assert!(err(&[("N", 3.0), ("inoperative", 4.0)]).contains("'inoperative'"));
        assert!(err(&[("m_x", 0.0), ("m_b", 0.0), ("S_b", 1000.0)]).contains("positive definite"));
        assert!(err(&[("bogus", 1.0)]).contains("unknown parameter"));
    }
}
