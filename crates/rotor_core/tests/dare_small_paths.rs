//! The DARE's small-order path (n, m ≤ `SMALL_MAX`, dense loops and its own QR eigenvalues)
//! against the general faer path, on random stabilizable problems, well and ill conditioned:
//! both must succeed or both fail, the small path's residual (recomputed here with faer) must be
//! at round-off or near the general path's,
//! the two solutions must agree, and the closed-loop eigenvalues `dare` returns must be those of
//! A − BG computed by faer.

use faer::{c64, Mat, MatRef, Side};
use rotor_core::linalg::eigenvalues;
use rotor_core::riccati::{dare, dare_general, DareOptions, SMALL_MAX};

/// xorshift64*: deterministic uniform numbers in [−1, 1).
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let x = self.0.wrapping_mul(0x2545_F491_4F6C_DD1D);
        (x >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
    fn mat(&mut self, r: usize, c: usize) -> Mat<f64> {
        Mat::from_fn(r, c, |_, _| self.next())
    }
    fn below(&mut self, k: usize) -> usize {
        (((self.next() + 1.0) * 0.5 * k as f64) as usize).min(k - 1)
    }
}

/// ‖AᵀPA − P − AᵀPB(R + BᵀPB)⁻¹BᵀPA + Q‖_F over the sum of the four terms' norms (the scale
/// of its round-off, which ‖P‖ alone is not when A is badly scaled), by faer.
fn residual(a: MatRef<'_, f64>, b: MatRef<'_, f64>, q: MatRef<'_, f64>, r: MatRef<'_, f64>, p: MatRef<'_, f64>) -> f64 {
    use faer::linalg::solvers::Solve;
    let s = r + b.transpose() * p * b;
    let bpa = b.transpose() * p * a;
    let k = s.partial_piv_lu().solve(&bpa);
    let (apa, apbk) = (a.transpose() * p * a, a.transpose() * p * b * &k);
    let res = &apa - p - &apbk + q;
    res.norm_l2() / (apa.norm_l2() + p.norm_l2() + apbk.norm_l2() + q.norm_l2())
}

/// The largest distance from an eigenvalue in `x` to its partner in `y` (greedy matching).
fn spectrum_distance(x: &[c64], y: &[c64]) -> f64 {
    assert_eq!(x.len(), y.len());
    let mut free: Vec<c64> = y.to_vec();
    let mut worst = 0.0f64;
    for z in x {
        let (k, d) = free.iter().enumerate().map(|(k, w)| (k, (z - w).norm())).min_by(|u, v| u.1.total_cmp(&v.1)).unwrap();
        worst = worst.max(d);
        free.swap_remove(k);
    }
    worst
}

/// A random problem of kind `kind`, ρ(A) in [0.5, 1.5] (0 plain, 1 near-singular Q, 2 cheap control R = 1e-6,
/// 3 expensive control R = 1e6, 4 a mode at |λ| = 1.0005, 5 badly scaled A (similarity by
/// 10^±2.5), 6 singular A, 7 rank-one Q).
fn problem(rng: &mut Rng, n: usize, m: usize, kind: usize) -> (Mat<f64>, Mat<f64>, Mat<f64>, Mat<f64>) {
    let mut a = rng.mat(n, n);
    let rho = eigenvalues(a.as_ref()).unwrap().iter().map(|z| z.norm()).fold(0.0, f64::max).max(1e-3);
    let target = if kind == 4 { 1.0005 } else { 1.0 + 0.5 * rng.next() };
    a = Mat::from_fn(n, n, |i, j| a[(i, j)] * target / rho);
    let b = rng.mat(n, m);
    let mut q = Mat::<f64>::identity(n, n);
    let mut r = Mat::<f64>::identity(m, m);
    match kind {
        1 => q = Mat::from_fn(n, n, |i, j| if i == j { 10f64.powf(-10.0 * i as f64 / n.max(2) as f64) } else { 0.0 }),
        2 => r = Mat::from_fn(m, m, |i, j| if i == j { 1e-6 } else { 0.0 }),
        3 => r = Mat::from_fn(m, m, |i, j| if i == j { 1e6 } else { 0.0 }),
        5 => {
            let d: Vec<f64> = (0..n).map(|i| 10f64.powf(-2.5 + 5.0 * i as f64 / (n.max(2) - 1) as f64)).collect();
            a = Mat::from_fn(n, n, |i, j| a[(i, j)] * d[i] / d[j]);
        }
        6 => {
            for j in 0..n {
                a[(0, j)] = 0.0;
            }
        }
        7 => {
            let c = rng.mat(1, n);
            q = c.transpose() * &c;
        }
        _ => {
            let c = rng.mat(n, n);
            let w = rng.mat(m, m);
            q = c.transpose() * &c * faer::Scale(0.1) + Mat::<f64>::identity(n, n) * faer::Scale(1e-3);
            r = w.transpose() * &w + Mat::<f64>::identity(m, m) * faer::Scale(0.1);
        }
    }
    (a, b, q, r)
}

#[test]
fn small_and_general_paths_agree() {
    let mut rng = Rng(0x1234_5678_9ABC_DEF1);
    let opts = DareOptions::default();
    let (mut solved, mut worst_small, mut worst_general) = (0, 0.0f64, 0.0f64);
    for case in 0..400 {
        let kind = case % 8;
        let n = 1 + rng.below(SMALL_MAX);
        let m = 1 + rng.below(n.min(5));
        let (a, b, q, r) = problem(&mut rng, n, m, kind);
        let (a, b, q, r) = (a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref());
        let small = dare(a, b, q, r, &opts);
        let general = dare_general(a, b, q, r, &opts);
        let (s, g) = match (small, general) {
            (Ok(s), Ok(g)) => (s, g),
            (Err(es), Err(eg)) => {
                assert_eq!(std::mem::discriminant(&es), std::mem::discriminant(&eg), "case {case}: {es} / {eg}");
                continue;
            }
            (s, g) => panic!("case {case} (kind {kind}, n {n}, m {m}): small {:?} but general {:?}", s.map(|l| l.residual), g.map(|l| l.residual)),
        };
        solved += 1;
        let (rs, rg) = (residual(a, b, q, r, s.p.as_ref()), residual(a, b, q, r, g.p.as_ref()));
        worst_small = worst_small.max(rs);
        worst_general = worst_general.max(rg);
        // round-off; where it is not (only the badly scaled A of kind 5, at 1e-14 … 1e-8), both
        // paths sit at the problem's floor, the refinement step rising or falling by chance: up
        // to 11× apart either way here, so 30× per case and the worst case no worse overall
        assert!(rs <= 1e-14 || rs <= 30.0 * rg, "case {case} (kind {kind}, n {n}, m {m}): residual {rs:.2e} (general {rg:.2e})");
        // the solutions agree to what the conditioning of P allows (single-input systems of 20–30
        // states reach ‖ΔP‖/‖P‖ ≈ 1e-8 with both residuals at 1e-15)
        let pn = g.p.norm_l2().max(1.0);
        let dp = (&s.p - &g.p).norm_l2() / pn;
        assert!(dp <= 1e-6, "case {case} (kind {kind}, n {n}, m {m}): ‖ΔP‖/‖P‖ = {dp:.2e}");
        // P symmetric positive semi-definite
        assert!((&s.p - s.p.transpose()).norm_max() == 0.0);
        let pmin = s.p.self_adjoint_eigenvalues(Side::Lower).unwrap()[0];
        assert!(pmin >= -1e-10 * pn, "case {case}: P has eigenvalue {pmin:.2e}");
        // the returned closed-loop eigenvalues are those faer finds for A − BG, inside the unit
        // circle, to 1e-9·‖A − BG‖ or to 10× the spread of faer's own answer between A − BG and its
        // transpose (badly scaled A give sensitive eigenvalues: that spread reaches 8e-3 there)
        let ac = a - b * &s.g;
        let eig = eigenvalues(ac.as_ref()).unwrap();
        let scale = ac.norm_l2().max(1.0);
        let d = spectrum_distance(&s.closed_loop, &eig);
        let act = ac.transpose().to_owned();
        let d_faer = spectrum_distance(&eigenvalues(act.as_ref()).unwrap(), &eig);
        assert!(d <= 1e-9 * scale + 10.0 * d_faer, "case {case} (kind {kind}, n {n}, m {m}): eigenvalues differ by {d:.2e}; faer's of A − BG and its transpose by {d_faer:.2e}; ‖A − BG‖ = {scale:.2e}");
        assert!(s.closed_loop.iter().all(|z| z.norm() < 1.0));
    }
    assert!(solved >= 300, "only {solved} of 400 problems solved");
    assert!(worst_small <= 2.0 * worst_general, "worst residual {worst_small:.2e} against the general path's {worst_general:.2e}");
    eprintln!("{solved} solved; worst residual small {worst_small:.2e}, general {worst_general:.2e}");
}

/// Above `SMALL_MAX` the general path is taken: `dare` and `dare_general` give the same bits.
#[test]
fn above_small_max_is_the_general_path() {
    let mut rng = Rng(7);
    let n = SMALL_MAX + 1;
    let (a, b, q, r) = problem(&mut rng, n, 2, 0);
    let s = dare(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &DareOptions::default()).unwrap();
    let g = dare_general(a.as_ref(), b.as_ref(), q.as_ref(), r.as_ref(), &DareOptions::default()).unwrap();
    assert_eq!((&s.p - &g.p).norm_max(), 0.0);
}
