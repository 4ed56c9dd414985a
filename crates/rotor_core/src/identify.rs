//! Identification of a discrete linear model from input–output data: OKID followed by ERA.
//!
//! The model identified is
//!
//! ```text
//! s_{k+1} = A s_k + B u_k,        w_k = C s_k + D u_k,
//! ```
//!
//! with s hidden. For a simulation sampled once per period with its controls held, u_k are the
//! control increments ΔΘ_k and w_k the increments of the measured quantities (trim errors and
//! outputs); s_k = Δx_k is then the state increment, and the unknown equilibrium cancels.
//!
//! 1. **OKID** (observer/Kalman filter identification; J.-N. Juang, M. Phan, L. G. Horta,
//!    R. W. Longman, "Identification of observer/Kalman filter Markov parameters: theory and
//!    experiments", J. Guidance, Control, and Dynamics 16(2), 1993). With an observer gain M
//!    that makes Ā = A + MC deadbeat (it exists when (A, C) is observable, whatever the stability
//!    of A), the data obey exactly, once k ≥ p and p q ≥ the observability index,
//!
//!    ```text
//!    w_k = D u_k + Σ_{j=1..p} Ȳ_j [u_{k−j}; w_{k−j}],   Ȳ_j = [C Ā^{j−1}(B + MD), −C Ā^{j−1} M],
//!    ```
//!
//!    a linear least-squares problem for the observer Markov parameters Ȳ_j, which stay bounded
//!    for an unstable A (that is why OKID works for unstable systems). The system Markov
//!    parameters Y_0 = D, Y_k = C A^{k−1} B follow by the recursion
//!    Y_k = Ȳ⁽¹⁾_k + Σ_{i=1..min(k,p)} Ȳ⁽²⁾_i Y_{k−i} (Ȳ⁽¹⁾_k = 0 for k > p).
//! 2. **ERA** (eigensystem realization algorithm; J.-N. Juang, R. S. Pappa, "An eigensystem
//!    realization algorithm for modal parameter identification and model reduction",
//!    J. Guidance, Control, and Dynamics 8(5), 1985): the block Hankel matrices
//!    H(0)_{ij} = Y_{i+j+1}, H(1)_{ij} = Y_{i+j+2} (α block rows, β block columns), the SVD
//!    H(0) = U Σ Vᵀ truncated to order r, and the balanced realization
//!    A = Σ^{−1/2} Uᵀ H(1) V Σ^{−1/2}, B = Σ^{1/2} Vᵀ E_m, C = E_qᵀ U Σ^{1/2}, D = Y_0.
//!
//! The order r is chosen from the Hankel singular values by [`choose_order`] (a threshold set by
//! the fit's own residual) unless given.

use crate::error::{Error, Result};
use faer::Mat;
use faer::MatRef;

/// Options of [`identify`].
#[derive(Debug, Clone)]
pub struct IdentifyOptions {
    /// The observer order p (number of past samples in the OKID regression); p·q must reach the
    /// observability index of (A, C).
    pub observer_order: usize,
    /// Block rows α of the Hankel matrix (default: p).
    pub hankel_rows: Option<usize>,
    /// Block columns β of the Hankel matrix (default: p).
    pub hankel_cols: Option<usize>,
    /// The realization's order; `None` chooses it by [`choose_order`].
    pub order: Option<usize>,
    /// Relative floor of the Hankel singular values (default 1e-10): singular values below
    /// `floor · σ_1` count as zero in [`choose_order`].
    pub floor: f64,
    /// Singular values below `noise_factor · ε · σ_1` (ε the OKID fit's relative residual) count
    /// as zero too (default 10).
    pub noise_factor: f64,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions { observer_order: 4, hankel_rows: None, hankel_cols: None, order: None, floor: 1e-10, noise_factor: 10.0 }
    }
}

/// An identified realization.
#[derive(Debug, Clone)]
pub struct Realization {
    /// r × r.
    pub a: Mat<f64>,
    /// r × m.
    pub b: Mat<f64>,
    /// q × r.
    pub c: Mat<f64>,
    /// q × m.
    pub d: Mat<f64>,
    /// The order r.
    pub order: usize,
    /// The singular values of H(0), largest first (all of them, not only the r kept).
    pub singular_values: Vec<f64>,
    /// The system Markov parameters Y_0 = D, Y_1 = CB, …, Y_{α+β} recovered from OKID.
    pub markov: Vec<Mat<f64>>,
    /// The observer Markov parameters [D, Ȳ_1, …, Ȳ_p], q × (m + p(m + q)).
    pub observer_markov: Mat<f64>,
    /// ‖w − ŵ‖_F / ‖w‖_F of the OKID least-squares fit over the rows used.
    pub fit_residual: f64,
}

/// Least squares min ‖X M − W‖ for X by a truncated SVD of M (singular values below
/// `1e-12 σ_1` dropped: a rank-deficient regression gives the minimum-norm solution).
fn lstsq_rows(m: MatRef<'_, f64>, w: MatRef<'_, f64>) -> Result<Mat<f64>> {
    // X M = W  ⇔  Mᵀ Xᵀ = Wᵀ; M is (unknowns × samples).
    let mt = m.transpose().to_owned();
    let svd = mt.thin_svd().map_err(|e| Error::Linalg(format!("SVD of the OKID regression failed: {e:?}")))?;
    let (u, s, v) = (svd.U(), svd.S().column_vector(), svd.V());
    let k = s.nrows();
    let smax = if k > 0 { s[0] } else { 0.0 };
    let cut = 1e-12 * smax;
    // Xᵀ = V Σ⁺ Uᵀ Wᵀ
    let utw = u.transpose() * w.transpose();
    let mut scaled = Mat::<f64>::zeros(k, w.nrows());
    for i in 0..k {
        if s[i] > cut && s[i] > 0.0 {
            for j in 0..w.nrows() {
                scaled[(i, j)] = utw[(i, j)] / s[i];
            }
        }
    }
    Ok((v * scaled).transpose().to_owned())
}

/// The observer Markov parameters [D, Ȳ_1, …, Ȳ_p] (q × (m + p(m+q))) from inputs `u` (l × m)
/// and outputs `w` (l × q), one row per sample, and the relative residual of the fit.
pub fn okid_observer_markov(u: MatRef<'_, f64>, w: MatRef<'_, f64>, p: usize) -> Result<(Mat<f64>, f64)> {
    let (l, m, q) = (u.nrows(), u.ncols(), w.ncols());
    crate::linalg::check(u, "input sequence", (l, m))?;
    crate::linalg::check(w, "output sequence", (l, q))?;
    if m == 0 || q == 0 {
        return Err(Error::invalid("identification data", "needs at least one input and one output"));
    }
    if p == 0 {
        return Err(Error::invalid("observer order", "must be at least 1"));
    }
    let unknowns = m + p * (m + q);
    if l < p + unknowns {
        return Err(Error::invalid(
            "identification data",
            format!("{l} samples are too few for observer order {p} with {m} inputs and {q} outputs: need at least {}", p + unknowns),
        ));
    }
    let ns = l - p;
    // regression matrix: (unknowns × ns), column t for sample k = p + t
    let reg = Mat::<f64>::from_fn(unknowns, ns, |r, t| {
        let k = p + t;
        if r < m {
            return u[(k, r)];
        }
        let rr = r - m;
        let (j, i) = (rr / (m + q) + 1, rr % (m + q));
        if i < m {
            u[(k - j, i)]
        } else {
            w[(k - j, i - m)]
        }
    });
    let target = Mat::<f64>::from_fn(q, ns, |i, t| w[(p + t, i)]);
    let x = lstsq_rows(reg.as_ref(), target.as_ref())?;
    let fit = &x * &reg - &target;
    let denom = target.norm_l2().max(f64::MIN_POSITIVE);
    Ok((x, fit.norm_l2() / denom))
}

/// System Markov parameters Y_0 … Y_{count−1} from the observer Markov parameters of
/// [`okid_observer_markov`] (m inputs, q outputs, order p).
pub fn system_markov(obs: MatRef<'_, f64>, m: usize, q: usize, p: usize, count: usize) -> Vec<Mat<f64>> {
    let blk1 = |j: usize| obs.subcols(m + (j - 1) * (m + q), m); // q × m, Ȳ⁽¹⁾_j
    let blk2 = |j: usize| obs.subcols(m + (j - 1) * (m + q) + m, q); // q × q, Ȳ⁽²⁾_j
    let mut ys: Vec<Mat<f64>> = Vec::with_capacity(count);
    if count == 0 {
        return ys;
    }
    ys.push(obs.subcols(0, m).to_owned());
    for k in 1..count {
        let mut yk = if k <= p { blk1(k).to_owned() } else { Mat::<f64>::zeros(q, m) };
        for i in 1..=k.min(p) {
            yk += blk2(i) * &ys[k - i];
        }
        ys.push(yk);
    }
    ys
}

/// The order from Hankel singular values σ_1 ≥ σ_2 ≥ …: the number of them above
/// `threshold · σ_1` (0 when σ_1 = 0). [`identify`] sets the threshold to
/// max(floor, noise_factor · ε), ε the relative residual of OKID's least squares: the part of the
/// data that no linear model of the observer order explains (nonlinearity, noise, round-off)
/// produces singular values of about that relative size, so those below it are not trusted.
pub fn choose_order(sv: &[f64], threshold: f64) -> usize {
    if sv.is_empty() || sv[0] <= 0.0 {
        return 0;
    }
    let t = threshold.max(0.0) * sv[0];
    sv.iter().take_while(|&&v| v > t).count()
}

/// ERA's output: (A, B, C, D, the Hankel singular values).
pub type Era = (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>, Vec<f64>);

/// ERA on system Markov parameters `markov` (Y_0 … with at least α+β+1 entries): the balanced
/// realization of order `order` (or [`choose_order`]'s with relative `threshold`).
pub fn era(markov: &[Mat<f64>], alpha: usize, beta: usize, order: Option<usize>, threshold: f64) -> Result<Era> {
    if alpha == 0 || beta == 0 {
        return Err(Error::invalid("Hankel size", "needs at least one block row and column"));
    }
    if markov.len() < alpha + beta + 1 {
        return Err(Error::invalid("Markov parameters", format!("ERA with {alpha} × {beta} blocks needs {} of them, found {}", alpha + beta + 1, markov.len())));
    }
    let (q, m) = (markov[0].nrows(), markov[0].ncols());
    let h = |shift: usize| Mat::<f64>::from_fn(alpha * q, beta * m, |r, c| markov[r / q + c / m + 1 + shift][(r % q, c % m)]);
    let (h0, h1) = (h(0), h(1));
    let svd = h0.thin_svd().map_err(|e| Error::Linalg(format!("SVD of the Hankel matrix failed: {e:?}")))?;
    let s = svd.S().column_vector();
    let sv: Vec<f64> = (0..s.nrows()).map(|i| s[i]).collect();
    let r = match order {
        Some(r) => {
            if r == 0 || r > sv.len() {
                return Err(Error::invalid("order", format!("{r} must be between 1 and {} (the Hankel matrix's rank bound min(α q, β m))", sv.len())));
            }
            r
        }
        None => choose_order(&sv, threshold),
    };
    if sv[0] <= 0.0 {
        return Err(Error::invalid("identification data", "the Hankel matrix is zero: the outputs do not respond to the inputs"));
    }
    if r == 0 {
        return Err(Error::invalid(
            "identification data",
            format!("no Hankel singular value rises above the threshold {threshold:.3e} × σ_1 set by the fit's residual: no linear model explains the data (a smaller excitation, a simulator that repeats itself, or a larger observer order)"),
        ));
    }
    let (u, v) = (svd.U().subcols(0, r), svd.V().subcols(0, r));
    let sq: Vec<f64> = sv[..r].iter().map(|x| x.sqrt()).collect();
    let core = u.transpose() * &h1 * v;
    let a = Mat::<f64>::from_fn(r, r, |i, j| core[(i, j)] / (sq[i] * sq[j]));
    let b = Mat::<f64>::from_fn(r, m, |i, j| sq[i] * v[(j, i)]);
    let c = Mat::<f64>::from_fn(q, r, |i, j| u[(i, j)] * sq[j]);
    let d = markov[0].clone();
    Ok((a, b, c, d, sv))
}

/// OKID then ERA: the realization (A, B, C, D) of the data `u` (l × m inputs) → `w` (l × q
/// outputs), one row per sample.
pub fn identify(u: MatRef<'_, f64>, w: MatRef<'_, f64>, opts: &IdentifyOptions) -> Result<Realization> {
    let p = opts.observer_order;
    let (m, q) = (u.ncols(), w.ncols());
    if !(opts.floor.is_finite() && opts.floor > 0.0 && opts.floor < 1.0) {
        return Err(Error::invalid("floor", format!("{} must be in (0, 1)", opts.floor)));
    }
    if !(opts.noise_factor.is_finite() && opts.noise_factor >= 0.0) {
        return Err(Error::invalid("noise_factor", format!("{} must be finite and ≥ 0", opts.noise_factor)));
    }
    let alpha = opts.hankel_rows.unwrap_or(p);
    let beta = opts.hankel_cols.unwrap_or(p);
    let (obs, fit) = okid_observer_markov(u, w, p)?;
    let markov = system_markov(obs.as_ref(), m, q, p, alpha + beta + 2);
    let threshold = opts.floor.max(opts.noise_factor * fit);
    let (a, b, c, d, sv) = era(&markov, alpha, beta, opts.order, threshold)?;
    let order = a.nrows();
    Ok(Realization { a, b, c, d, order, singular_values: sv, markov, observer_markov: obs, fit_residual: fit })
}

#[cfg(test)]
mod tests {
    use super::*;
    use faer::c64;

    use crate::test_rng::Rng;

    /// A random n-state system whose A has the eigenvalues `eigs` (pairs a ± bi given as (a, b),
    /// b = 0 for a real one) in a random basis.
    fn system(eigs: &[(f64, f64)], m: usize, q: usize, seed: u64) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
        let mut rng = Rng(seed);
        let n: usize = eigs.iter().map(|&(_, b)| if b == 0.0 { 1 } else { 2 }).sum();
        let mut blk = Mat::<f64>::zeros(n, n);
        let mut i = 0;
        for &(a, b) in eigs {
            if b == 0.0 {
                blk[(i, i)] = a;
                i += 1;
            } else {
                blk[(i, i)] = a;
                blk[(i + 1, i + 1)] = a;
                blk[(i, i + 1)] = b;
                blk[(i + 1, i)] = -b;
                i += 2;
            }
        }
        let t = Mat::<f64>::from_fn(n, n, |r, c| rng.next() + if r == c { 2.0 } else { 0.0 });
        let tinv = crate::linalg::solve(t.as_ref(), Mat::<f64>::identity(n, n).as_ref(), "T").unwrap();
        let a = &t * &blk * &tinv;
        let b = Mat::<f64>::from_fn(n, m, |_, _| rng.next());
        let c = Mat::<f64>::from_fn(q, n, |_, _| rng.next());
        let d = Mat::<f64>::from_fn(q, m, |_, _| rng.next());
        (a, b, c, d)
    }

    /// Noise-free data from a random ±1 input, starting from a non-zero state.
    fn simulate(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>, l: usize, seed: u64) -> (Mat<f64>, Mat<f64>) {
        let mut rng = Rng(seed);
        let (n, m, q) = (a.nrows(), b.ncols(), c.nrows());
        let u = Mat::<f64>::from_fn(l, m, |_, _| if rng.next() > 0.0 { 1.0 } else { -1.0 });
        let mut x = Mat::<f64>::from_fn(n, 1, |_, _| rng.next());
        let mut w = Mat::<f64>::zeros(l, q);
        for k in 0..l {
            let uk = u.subrows(k, 1).transpose().to_owned();
            let yk = c * &x + d * &uk;
            for i in 0..q {
                w[(k, i)] = yk[(i, 0)];
            }
            x = a * &x + b * &uk;
        }
        (u, w)
    }

    fn markov_truth(a: &Mat<f64>, b: &Mat<f64>, c: &Mat<f64>, d: &Mat<f64>, count: usize) -> Vec<Mat<f64>> {
        let mut out = vec![d.clone()];
        let mut ak_b = b.clone();
        for _ in 1..count {
            out.push(c * &ak_b);
            ak_b = a * &ak_b;
        }
        out
    }

    fn sorted_eigs(a: &Mat<f64>) -> Vec<c64> {
        let mut e = crate::linalg::eigenvalues(a.as_ref()).unwrap();
        e.sort_by(|x, y| x.re.partial_cmp(&y.re).unwrap().then(x.im.partial_cmp(&y.im).unwrap()));
        e
    }

    fn check_case(eigs: &[(f64, f64)], m: usize, q: usize, p: usize, seed: u64) {
        let (a, b, c, d) = system(eigs, m, q, seed);
        let n = a.nrows();
        let (u, w) = simulate(&a, &b, &c, &d, 6 * p * (m + q) + 20, seed + 1);
        let real = identify(u.as_ref(), w.as_ref(), &IdentifyOptions { observer_order: p, ..Default::default() }).unwrap();
        assert_eq!(real.order, n, "order from the singular values {:?}", real.singular_values);
        assert!(real.fit_residual < 1e-10, "OKID fit residual {}", real.fit_residual);
        // the identified realization's Markov parameters against the truth, well beyond the
        // ones ERA used
        let truth = markov_truth(&a, &b, &c, &d, 3 * p + 3);
        let ident = markov_truth(&real.a, &real.b, &real.c, &real.d, 3 * p + 3);
        for (k, (yt, yi)) in truth.iter().zip(&ident).enumerate() {
            let err = (yt - yi).norm_max();
            let scale = yt.norm_max().max(1.0);
            assert!(err < 1e-8 * scale, "Markov parameter {k}: error {err:e} (scale {scale:e})");
        }
        let (et, ei) = (sorted_eigs(&a), sorted_eigs(&real.a));
        for (x, y) in et.iter().zip(&ei) {
            assert!((*x - *y).norm() < 1e-8, "eigenvalue {x:?} identified as {y:?}");
        }
        // the singular values beyond the order are round-off
        if real.singular_values.len() > n {
            assert!(real.singular_values[n] < 1e-10 * real.singular_values[0]);
        }
    }

    #[test]
    fn stable_system_identified() {
        check_case(&[(0.5, 0.6), (-0.7, 0.1), (0.2, 0.0)], 2, 2, 4, 7);
    }

    #[test]
    fn unstable_system_identified() {
        // a pair outside the unit circle (|λ| = 1.077) and a real one at 1.05
        check_case(&[(-0.35, 1.02), (0.6, 0.3), (1.05, 0.0)], 3, 3, 3, 11);
    }

    #[test]
    fn single_output_needs_observer_order_at_least_n() {
        // q = 1: the observability index is n = 4, so p = 4 suffices (and p = 6 too)
        check_case(&[(0.3, 0.8), (-0.9, 0.2)], 1, 1, 6, 3);
    }

    #[test]
    fn order_rule() {
        assert_eq!(choose_order(&[1.0, 0.5, 1e-9, 1e-10], 1e-8), 2);
        assert_eq!(choose_order(&[1.0, 0.5, 1e-9, 1e-10], 1e-12), 4);
        assert_eq!(choose_order(&[1.0, 0.5, 0.2], 1e-10), 3);
        assert_eq!(choose_order(&[0.0, 0.0], 1e-10), 0);
        assert_eq!(choose_order(&[1.0, 1e-14, 1e-15], 1e-10), 1);
    }

    #[test]
    fn too_few_samples_is_an_error() {
        let u = Mat::<f64>::zeros(10, 2);
        let w = Mat::<f64>::zeros(10, 2);
        let e = identify(u.as_ref(), w.as_ref(), &IdentifyOptions::default()).unwrap_err();
        assert!(e.to_string().contains("too few"), "{e}");
    }

    #[test]
    fn fixed_order_is_honoured() {
        let (a, b, c, d) = system(&[(0.5, 0.6), (0.1, 0.0)], 2, 2, 5);
        let (u, w) = simulate(&a, &b, &c, &d, 80, 9);
        let real = identify(u.as_ref(), w.as_ref(), &IdentifyOptions { observer_order: 3, order: Some(2), ..Default::default() }).unwrap();
        assert_eq!((real.a.nrows(), real.b.ncols(), real.c.nrows()), (2, 2, 2));
        let bad = identify(u.as_ref(), w.as_ref(), &IdentifyOptions { observer_order: 3, order: Some(99), ..Default::default() });
        assert!(bad.is_err());
    }
}
