//! The attention critic with shared parameters
//! ([`crate::nets::critic::AttentionCritic`], `shared = true`), forward and
//! backward by hand on flat buffers: the same function, and the gradients
//! burn's autodiff gives it (tested to 1e-5 of each tensor's largest),
//! without a graph, with fused element-wise passes, and with every buffer
//! kept between updates.
//!
//! Rows are agent-major, row `i * batch + r` for agent i and sample r, as
//! in the burn critic's `[agents, batch, .]` tensors. Per row:
//!
//! ```text
//! PRE = o W_se + b_se            SE = lrelu(PRE)
//! SAP = o W_sa + W_a[a] + b_sa   SA = lrelu(SAP)
//! Q = SE W_q   K = SA W_k   V = lrelu(SA W_v + b_v)
//! x_i = sum_{j != i} softmax_j(Q_i . K_j / sqrt(d)) V_j          (per head)
//! DV_i = sum_j d_ij (SE_j W_dv,j) + b_dv, d_ij = max(0, -cos(E_i, E_j))
//! HP = SE W_hse + x W_hx (+ DV W_hdv) + b_h     Qout = lrelu(HP) W_o + b_o
//! ```
//!
//! with E the pre-activation PRE (F-MAAC's variant) or SE (eq. 16 as
//! written).

use super::gemm::{Mat, Threads, matmul};
use crate::nets::critic::Dissimilarity;

/// The leaky ReLU slope of the critic's layers.
const SLOPE: f32 = 0.01;
/// Added to the encodings' norms in the cosines, as the burn layer does.
const EPS: f32 = 1e-8;
/// The one-hot action width.
const A: usize = fmaac_core::Action::COUNT;

/// The sizes of a shared critic.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shape {
    /// Agents (at least 2: each attends over the others).
    pub agents: usize,
    /// Floats per observation.
    pub obs_dim: usize,
    /// Encoder width.
    pub hidden: usize,
    /// Attention heads.
    pub heads: usize,
    /// The DV layer and what it compares.
    pub dissimilarity: Dissimilarity,
}

/// The shared critic's parameters, or their gradients, as flat row-major
/// matrices `[inputs, outputs]` (biases `[outputs]`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Weights {
    /// SE: `[obs, h]`, `[h]`.
    pub se_w: Vec<f32>,
    /// See `se_w`.
    pub se_b: Vec<f32>,
    /// SAE, observation part: `[obs, h]`, `[h]`.
    pub sa_w: Vec<f32>,
    /// See `sa_w`.
    pub sa_b: Vec<f32>,
    /// SAE, action part: `[7, h]`.
    pub sa_a: Vec<f32>,
    /// Keys `[h, h]`.
    pub k_w: Vec<f32>,
    /// Queries `[h, h]`.
    pub q_w: Vec<f32>,
    /// Values `[h, h]`, `[h]`.
    pub v_w: Vec<f32>,
    /// See `v_w`.
    pub v_b: Vec<f32>,
    /// DV: one `[h, h]` block per agent j, `[agents * h, h]`, and `[h]`
    /// (empty without the layer).
    pub dv_w: Vec<f32>,
    /// See `dv_w`.
    pub dv_b: Vec<f32>,
    /// The Q head's hidden layer: from SE `[h, h]`, its bias `[h]`, from x
    /// `[h, h]`, from DV `[h, h]` (empty without the layer).
    pub hse_w: Vec<f32>,
    /// See `hse_w`.
    pub h_b: Vec<f32>,
    /// See `hse_w`.
    pub hx_w: Vec<f32>,
    /// See `hse_w`.
    pub hdv_w: Vec<f32>,
    /// The Q head's output `[h, 7]`, `[7]`.
    pub out_w: Vec<f32>,
    /// See `out_w`.
    pub out_b: Vec<f32>,
}

impl Weights {
    /// Every tensor, in one fixed order (for sizing, zeroing and tests).
    pub fn tensors_mut(&mut self) -> [&mut Vec<f32>; 17] {
        [
            &mut self.se_w,
            &mut self.se_b,
            &mut self.sa_w,
            &mut self.sa_b,
            &mut self.sa_a,
            &mut self.k_w,
            &mut self.q_w,
            &mut self.v_w,
            &mut self.v_b,
            &mut self.dv_w,
            &mut self.dv_b,
            &mut self.hse_w,
            &mut self.h_b,
            &mut self.hx_w,
            &mut self.hdv_w,
            &mut self.out_w,
            &mut self.out_b,
        ]
    }

    /// Zeros of the sizes of `shape`'s parameters.
    fn zeros_like(&mut self, s: &Shape) {
        let (o, h, n) = (s.obs_dim, s.hidden, s.agents);
        let dv = s.dissimilarity != Dissimilarity::Off;
        let sizes = [
            o * h,
            h,
            o * h,
            h,
            A * h,
            h * h,
            h * h,
            h * h,
            h,
            if dv { n * h * h } else { 0 },
            if dv { h } else { 0 },
            h * h,
            h,
            h * h,
            if dv { h * h } else { 0 },
            h * A,
            A,
        ];
        for (t, len) in self.tensors_mut().into_iter().zip(sizes) {
            t.clear();
            t.resize(len, 0.0);
        }
    }
}

/// One forward pass's activations, kept for the backward pass; every
/// buffer is reused by the next pass.
#[derive(Clone, Debug, Default)]
pub struct Activations {
    shape: Option<(Shape, usize)>,
    pre: Vec<f32>,
    se: Vec<f32>,
    sap: Vec<f32>,
    sa: Vec<f32>,
    qv: Vec<f32>,
    kv: Vec<f32>,
    vp: Vec<f32>,
    v: Vec<f32>,
    /// The scaled scores, `[batch, heads, agents, agents]` (the burn
    /// critic's `logits`), unmasked.
    pub logits: Vec<f32>,
    /// The attention weights, same layout, zero on the diagonal.
    pub weights: Vec<f32>,
    x: Vec<f32>,
    /// The encodings' norms, per row.
    norm: Vec<f32>,
    /// The cosines, `[batch, agents, agents]`.
    cos: Vec<f32>,
    /// The dissimilarity weights d_ij, same layout (empty without DV).
    pub dissimilarity: Vec<f32>,
    /// SE_j W_dv,j, per agent j: `[agents, batch, h]`.
    blocks: Vec<f32>,
    dv: Vec<f32>,
    hp: Vec<f32>,
    hid: Vec<f32>,
    /// Q for each action of each agent, `[agents, batch, 7]`.
    pub q: Vec<f32>,
}

/// The gradient buffers of one backward pass, reused by the next.
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    dhid: Vec<f32>,
    dse: Vec<f32>,
    dx: Vec<f32>,
    ddv: Vec<f32>,
    dblocks: Vec<f32>,
    dqv: Vec<f32>,
    dkv: Vec<f32>,
    dv: Vec<f32>,
    dsa: Vec<f32>,
    dpre: Vec<f32>,
    denc: Vec<f32>,
}

fn lrelu(x: f32) -> f32 {
    if x < 0.0 { SLOPE * x } else { x }
}

fn lrelu_grad(x: f32) -> f32 {
    if x < 0.0 { SLOPE } else { 1.0 }
}

fn sized(v: &mut Vec<f32>, len: usize) {
    v.clear();
    v.resize(len, 0.0);
}

/// Adds `bias` to every row of `out` (rows of `bias.len()`).
fn add_rows(out: &mut [f32], bias: &[f32]) {
    for row in out.chunks_exact_mut(bias.len()) {
        for (y, b) in row.iter_mut().zip(bias) {
            *y += b;
        }
    }
}

/// Sums the rows of `m` (rows of `out.len()`) into `out`.
fn column_sums(out: &mut [f32], m: &[f32]) {
    out.fill(0.0);
    for row in m.chunks_exact(out.len()) {
        for (s, x) in out.iter_mut().zip(row) {
            *s += x;
        }
    }
}

fn dot(a: &[f32], b: &[f32]) -> f32 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// The forward pass for observations `obs` (`[agents, batch, obs_dim]`)
/// and actions `actions` (`[agents, batch]` indices), into `act`.
///
/// # Panics
/// When the inputs do not have `shape`'s sizes, or `shape.agents < 2`.
pub fn forward(s: &Shape, w: &Weights, obs: &[f32], actions: &[u8], act: &mut Activations, threads: Threads) {
    let (n, o, h, heads) = (s.agents, s.obs_dim, s.hidden, s.heads);
    assert!(n >= 2 && heads > 0 && h % heads == 0, "the fast critic needs 2+ agents and whole heads: {s:?}");
    let b = actions.len() / n;
    assert_eq!((actions.len(), obs.len()), (n * b, n * b * o), "inputs of another shape than {s:?}");
    let (rows, d) = (n * b, h / heads);
    act.shape = Some((*s, b));
    for v in [&mut act.pre, &mut act.se, &mut act.sap, &mut act.sa, &mut act.qv, &mut act.kv, &mut act.vp] {
        sized(v, rows * h);
    }
    for v in [&mut act.v, &mut act.x, &mut act.hp, &mut act.hid] {
        sized(v, rows * h);
    }
    let obs_m = Mat::new(obs, rows, o);

    // Encoders.
    matmul(&mut act.pre, obs_m, Mat::new(&w.se_w, o, h), false, threads);
    add_rows(&mut act.pre, &w.se_b);
    for (y, &x) in act.se.iter_mut().zip(&act.pre) {
        *y = lrelu(x);
    }
    matmul(&mut act.sap, obs_m, Mat::new(&w.sa_w, o, h), false, threads);
    for (row, &a) in act.sap.chunks_exact_mut(h).zip(actions) {
        let wa = &w.sa_a[a as usize * h..(a as usize + 1) * h];
        for ((y, wa), bias) in row.iter_mut().zip(wa).zip(&w.sa_b) {
            *y += wa + bias;
        }
    }
    for (y, &x) in act.sa.iter_mut().zip(&act.sap) {
        *y = lrelu(x);
    }

    // Queries, keys, values.
    matmul(&mut act.qv, Mat::new(&act.se, rows, h), Mat::new(&w.q_w, h, h), false, threads);
    matmul(&mut act.kv, Mat::new(&act.sa, rows, h), Mat::new(&w.k_w, h, h), false, threads);
    matmul(&mut act.vp, Mat::new(&act.sa, rows, h), Mat::new(&w.v_w, h, h), false, threads);
    add_rows(&mut act.vp, &w.v_b);
    for (y, &x) in act.v.iter_mut().zip(&act.vp) {
        *y = lrelu(x);
    }

    // Attention over the others, per sample and head.
    sized(&mut act.logits, b * heads * n * n);
    sized(&mut act.weights, b * heads * n * n);
    let scale = 1.0 / (d as f32).sqrt();
    for r in 0..b {
        for hd in 0..heads {
            let cols = hd * d..(hd + 1) * d;
            let base = (r * heads + hd) * n * n;
            for i in 0..n {
                let qi = &act.qv[(i * b + r) * h..][cols.clone()];
                let row = base + i * n;
                let mut top = f32::NEG_INFINITY;
                for j in 0..n {
                    let l = dot(qi, &act.kv[(j * b + r) * h..][cols.clone()]) * scale;
                    act.logits[row + j] = l;
                    if j != i {
                        top = top.max(l);
                    }
                }
                let mut total = 0.0;
                for j in 0..n {
                    let e = if j == i { 0.0 } else { (act.logits[row + j] - top).exp() };
                    act.weights[row + j] = e;
                    total += e;
                }
                let xi = &mut act.x[(i * b + r) * h..][cols.clone()];
                for j in 0..n {
                    let wij = act.weights[row + j] / total;
                    act.weights[row + j] = wij;
                    if j != i {
                        for (x, v) in xi.iter_mut().zip(&act.v[(j * b + r) * h..][cols.clone()]) {
                            *x += wij * v;
                        }
                    }
                }
            }
        }
    }

    // The Q head's hidden layer, with the DV layer's part.
    matmul(&mut act.hp, Mat::new(&act.se, rows, h), Mat::new(&w.hse_w, h, h), false, threads);
    matmul(&mut act.hp, Mat::new(&act.x, rows, h), Mat::new(&w.hx_w, h, h), true, threads);
    if s.dissimilarity != Dissimilarity::Off {
        dissimilarity_forward(s, w, b, act, threads);
        matmul(&mut act.hp, Mat::new(&act.dv, rows, h), Mat::new(&w.hdv_w, h, h), true, threads);
    }
    add_rows(&mut act.hp, &w.h_b);
    for (y, &x) in act.hid.iter_mut().zip(&act.hp) {
        *y = lrelu(x);
    }
    sized(&mut act.q, rows * A);
    matmul(&mut act.q, Mat::new(&act.hid, rows, h), Mat::new(&w.out_w, h, A), false, threads);
    add_rows(&mut act.q, &w.out_b);
}

/// The DV layer: the cosines of the encodings, the weights d_ij, the
/// blocks SE_j W_dv,j and their mix `act.dv`.
fn dissimilarity_forward(s: &Shape, w: &Weights, b: usize, act: &mut Activations, threads: Threads) {
    let (n, h) = (s.agents, s.hidden);
    let enc = if s.dissimilarity == Dissimilarity::PreActivation { &act.pre } else { &act.se };
    sized(&mut act.norm, n * b);
    for (nrm, row) in act.norm.iter_mut().zip(enc.chunks_exact(h)) {
        *nrm = dot(row, row).sqrt() + EPS;
    }
    sized(&mut act.cos, b * n * n);
    sized(&mut act.dissimilarity, b * n * n);
    for r in 0..b {
        for i in 0..n {
            for j in 0..n {
                let (ri, rj) = (i * b + r, j * b + r);
                let c = dot(&enc[ri * h..(ri + 1) * h], &enc[rj * h..(rj + 1) * h]) / (act.norm[ri] * act.norm[rj]);
                let k = (r * n + i) * n + j;
                act.cos[k] = c;
                act.dissimilarity[k] = if i == j { 0.0 } else { (-c).max(0.0) };
            }
        }
    }
    sized(&mut act.blocks, n * b * h);
    for j in 0..n {
        let rows = j * b * h..(j + 1) * b * h;
        matmul(
            &mut act.blocks[rows.clone()],
            Mat::new(&act.se[rows], b, h),
            Mat::new(&w.dv_w[j * h * h..(j + 1) * h * h], h, h),
            false,
            threads,
        );
    }
    sized(&mut act.dv, n * b * h);
    for i in 0..n {
        for r in 0..b {
            let out = &mut act.dv[(i * b + r) * h..(i * b + r + 1) * h];
            out.copy_from_slice(&w.dv_b);
            for j in 0..n {
                let dij = act.dissimilarity[(r * n + i) * n + j];
                if dij != 0.0 {
                    for (y, p) in out.iter_mut().zip(&act.blocks[(j * b + r) * h..(j * b + r + 1) * h]) {
                        *y += dij * p;
                    }
                }
            }
        }
    }
}

/// The backward pass of the last [`forward`] (whose inputs `obs`,
/// `actions` are given again): the gradients of `sum(dq * Q) +
/// attention_reg * sum_{i != j} logits^2 / (batch (agents - 1))` with
/// respect to every parameter, into `grads`.
///
/// # Panics
/// When `act` holds no forward pass of these inputs' shape.
#[allow(clippy::too_many_arguments)]
pub fn backward(
    s: &Shape,
    w: &Weights,
    obs: &[f32],
    actions: &[u8],
    act: &Activations,
    dq: &[f32],
    attention_reg: f32,
    scratch: &mut Scratch,
    grads: &mut Weights,
    threads: Threads,
) {
    let (n, o, h, heads) = (s.agents, s.obs_dim, s.hidden, s.heads);
    let b = actions.len() / n;
    assert_eq!(act.shape, Some((*s, b)), "backward of another forward pass");
    assert_eq!(dq.len(), n * b * A);
    let (rows, d) = (n * b, h / heads);
    grads.zeros_like(s);
    let g = scratch;

    // Output layer and the hidden layer's activation.
    matmul(&mut grads.out_w, Mat::new(&act.hid, rows, h).t(), Mat::new(dq, rows, A), false, threads);
    column_sums(&mut grads.out_b, dq);
    sized(&mut g.dhid, rows * h);
    matmul(&mut g.dhid, Mat::new(dq, rows, A), Mat::new(&w.out_w, h, A).t(), false, threads);
    for (dy, &x) in g.dhid.iter_mut().zip(&act.hp) {
        *dy *= lrelu_grad(x);
    }
    let dhp = &g.dhid;
    matmul(&mut grads.hse_w, Mat::new(&act.se, rows, h).t(), Mat::new(dhp, rows, h), false, threads);
    matmul(&mut grads.hx_w, Mat::new(&act.x, rows, h).t(), Mat::new(dhp, rows, h), false, threads);
    column_sums(&mut grads.h_b, dhp);
    sized(&mut g.dse, rows * h);
    matmul(&mut g.dse, Mat::new(dhp, rows, h), Mat::new(&w.hse_w, h, h).t(), false, threads);
    sized(&mut g.dx, rows * h);
    matmul(&mut g.dx, Mat::new(dhp, rows, h), Mat::new(&w.hx_w, h, h).t(), false, threads);
    sized(&mut g.dpre, rows * h);
    if s.dissimilarity != Dissimilarity::Off {
        matmul(&mut grads.hdv_w, Mat::new(&act.dv, rows, h).t(), Mat::new(dhp, rows, h), false, threads);
        sized(&mut g.ddv, rows * h);
        matmul(&mut g.ddv, Mat::new(dhp, rows, h), Mat::new(&w.hdv_w, h, h).t(), false, threads);
        dissimilarity_backward(s, w, b, act, g, grads, threads);
    }

    // Attention: softmax, scores and the regulariser, per sample and head.
    sized(&mut g.dqv, rows * h);
    sized(&mut g.dkv, rows * h);
    sized(&mut g.dv, rows * h);
    let scale = 1.0 / (d as f32).sqrt();
    let reg = 2.0 * attention_reg / (b * (n - 1)) as f32;
    let mut dw = vec![0.0f32; n];
    for r in 0..b {
        for hd in 0..heads {
            let cols = hd * d..(hd + 1) * d;
            let base = (r * heads + hd) * n * n;
            for i in 0..n {
                let ri = i * b + r;
                let dxi = &g.dx[ri * h..][cols.clone()];
                let mut mix = 0.0;
                for j in 0..n {
                    let wij = act.weights[base + i * n + j];
                    dw[j] = if j == i { 0.0 } else { dot(dxi, &act.v[(j * b + r) * h..][cols.clone()]) };
                    mix += wij * dw[j];
                    if j != i {
                        for (dv, dx) in g.dv[(j * b + r) * h..][cols.clone()].iter_mut().zip(dxi) {
                            *dv += wij * dx;
                        }
                    }
                }
                for j in 0..n {
                    if j == i {
                        continue;
                    }
                    let k = base + i * n + j;
                    let dl = (act.weights[k] * (dw[j] - mix) + reg * act.logits[k]) * scale;
                    let rj = j * b + r;
                    for c in cols.clone() {
                        g.dqv[ri * h + c] += dl * act.kv[rj * h + c];
                        g.dkv[rj * h + c] += dl * act.qv[ri * h + c];
                    }
                }
            }
        }
    }

    // Values, keys, queries.
    for (dy, &x) in g.dv.iter_mut().zip(&act.vp) {
        *dy *= lrelu_grad(x);
    }
    matmul(&mut grads.v_w, Mat::new(&act.sa, rows, h).t(), Mat::new(&g.dv, rows, h), false, threads);
    column_sums(&mut grads.v_b, &g.dv);
    matmul(&mut grads.k_w, Mat::new(&act.sa, rows, h).t(), Mat::new(&g.dkv, rows, h), false, threads);
    matmul(&mut grads.q_w, Mat::new(&act.se, rows, h).t(), Mat::new(&g.dqv, rows, h), false, threads);
    sized(&mut g.dsa, rows * h);
    matmul(&mut g.dsa, Mat::new(&g.dv, rows, h), Mat::new(&w.v_w, h, h).t(), false, threads);
    matmul(&mut g.dsa, Mat::new(&g.dkv, rows, h), Mat::new(&w.k_w, h, h).t(), true, threads);
    matmul(&mut g.dse, Mat::new(&g.dqv, rows, h), Mat::new(&w.q_w, h, h).t(), true, threads);

    // Encoders.
    for (dy, &x) in g.dsa.iter_mut().zip(&act.sap) {
        *dy *= lrelu_grad(x);
    }
    let obs_m = Mat::new(obs, rows, o);
    matmul(&mut grads.sa_w, obs_m.t(), Mat::new(&g.dsa, rows, h), false, threads);
    column_sums(&mut grads.sa_b, &g.dsa);
    for (row, &a) in g.dsa.chunks_exact(h).zip(actions) {
        for (ga, dy) in grads.sa_a[a as usize * h..(a as usize + 1) * h].iter_mut().zip(row) {
            *ga += dy;
        }
    }
    for ((dp, &ds), &x) in g.dpre.iter_mut().zip(&g.dse).zip(&act.pre) {
        *dp += ds * lrelu_grad(x);
    }
    matmul(&mut grads.se_w, obs_m.t(), Mat::new(&g.dpre, rows, h), false, threads);
    column_sums(&mut grads.se_b, &g.dpre);
}

/// The DV layer's backward pass: `g.ddv` (the gradient at its output) into
/// its weights, `g.dse` (through the blocks, and the cosines of SE) and
/// `g.dpre` (the cosines of PRE).
fn dissimilarity_backward(
    s: &Shape,
    w: &Weights,
    b: usize,
    act: &Activations,
    g: &mut Scratch,
    grads: &mut Weights,
    threads: Threads,
) {
    let (n, h) = (s.agents, s.hidden);
    column_sums(&mut grads.dv_b, &g.ddv);
    // d(blocks_j) = sum_i d_ij ddv_i; d(d_ij) = ddv_i . blocks_j, then
    // through the clamp (where -cos >= 0 passes) into the cosines.
    sized(&mut g.dblocks, n * b * h);
    let mut dcos = vec![0.0f32; n * n];
    sized(&mut g.denc, n * b * h);
    let enc = if s.dissimilarity == Dissimilarity::PreActivation { &act.pre } else { &act.se };
    for r in 0..b {
        for i in 0..n {
            let ri = i * b + r;
            for j in 0..n {
                let k = (r * n + i) * n + j;
                let rj = j * b + r;
                let dij = act.dissimilarity[k];
                if dij != 0.0 {
                    for (db, dy) in g.dblocks[rj * h..(rj + 1) * h].iter_mut().zip(&g.ddv[ri * h..(ri + 1) * h]) {
                        *db += dij * dy;
                    }
                }
                dcos[i * n + j] = if i != j && act.cos[k] <= 0.0 {
                    -dot(&g.ddv[ri * h..(ri + 1) * h], &act.blocks[rj * h..(rj + 1) * h])
                } else {
                    0.0
                };
            }
        }
        // cos_ij = E_i . E_j / (|E_i| |E_j|), |E| = sqrt(E . E) + eps.
        for i in 0..n {
            let ri = i * b + r;
            let ei = &enc[ri * h..(ri + 1) * h];
            let (ni, si) = (act.norm[ri], act.norm[ri] - EPS);
            let out = &mut g.denc[ri * h..(ri + 1) * h];
            let mut radial = 0.0;
            for j in 0..n {
                let c = dcos[i * n + j] + dcos[j * n + i];
                if c == 0.0 {
                    continue;
                }
                let rj = j * b + r;
                let ej = &enc[rj * h..(rj + 1) * h];
                let nj = act.norm[rj];
                // d cos / d E_i = E_j / (ni nj) - cos-like radial part.
                for (y, e) in out.iter_mut().zip(ej) {
                    *y += c * e / (ni * nj);
                }
                radial += c * dot(ei, ej) / (ni * ni * nj * si);
            }
            if radial != 0.0 {
                for (y, e) in out.iter_mut().zip(ei) {
                    *y -= radial * e;
                }
            }
        }
    }
    for j in 0..n {
        let rows = j * b * h..(j + 1) * b * h;
        let block = j * h * h..(j + 1) * h * h;
        matmul(
            &mut grads.dv_w[block.clone()],
            Mat::new(&act.se[rows.clone()], b, h).t(),
            Mat::new(&g.dblocks[rows.clone()], b, h),
            false,
            threads,
        );
        matmul(
            &mut g.dse[rows.clone()],
            Mat::new(&g.dblocks[rows], b, h),
            Mat::new(&w.dv_w[block], h, h).t(),
            true,
            threads,
        );
    }
    if s.dissimilarity == Dissimilarity::PreActivation {
        g.dpre.copy_from_slice(&g.denc);
    } else {
        for (y, x) in g.dse.iter_mut().zip(&g.denc) {
            *y += x;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nets::critic::{AttentionCritic, CriticShape, attention_regulariser};
    use crate::nets::{agent_major, one_hot, to_vec};
    use burn::module::{Module, ModuleVisitor, Param};
    use burn::optim::GradientsParams;
    use burn::tensor::{Device, Tensor, TensorData};

    /// Values in (-1.5, 1.5) that no two indices share.
    fn values(len: usize, salt: f32) -> Vec<f32> {
        (0..len).map(|i| 1.5 * ((i as f32 + salt) * 12.9898).sin()).collect()
    }

    /// `got` within 1e-5 of `want`'s largest magnitude, element by element.
    fn close(what: &str, got: &[f32], want: &[f32]) {
        assert_eq!(got.len(), want.len(), "{what}: lengths");
        let top = want.iter().fold(0f32, |m, x| m.max(x.abs())).max(1e-6);
        for (k, (g, w)) in got.iter().zip(want).enumerate() {
            assert!((g - w).abs() <= 1e-5 * top, "{what}[{k}]: fast {g}, burn {w} (largest {top})");
        }
    }

    /// Compares every gradient the fast path gives with burn's.
    struct Compare<'a> {
        fast: &'a GradientsParams,
        burn: &'a GradientsParams,
        seen: usize,
    }

    impl ModuleVisitor for Compare<'_> {
        fn visit_float<const D: usize>(&mut self, param: &Param<Tensor<D>>) {
            let want = self.burn.get::<D>(param.id).map(|t| t.into_data().try_to_vec::<f32>().unwrap());
            let got = self.fast.get::<D>(param.id).map(|t| t.into_data().try_to_vec::<f32>().unwrap());
            match (got, want) {
                (Some(g), Some(w)) => close(&format!("gradient of {:?}", param.val().dims()), &g, &w),
                (g, w) => panic!("a parameter of {:?}: fast {}, burn {}", param.val().dims(), g.is_some(), w.is_some()),
            }
            self.seen += 1;
        }
    }

    /// Forward values and every parameter's gradient of `sum(dq * Q)` plus
    /// the attention regulariser, against burn's autodiff of the burn critic.
    fn matches_burn(dissimilarity: Dissimilarity) {
        let device = Device::flex().autodiff();
        let plain = device.clone().inner();
        device.seed(21);
        let (n, b, o, h) = (4, 6, 11, 16);
        let shape = CriticShape { agents: n, obs_dim: o, hidden: h, heads: 4, dissimilarity, shared: true };
        let critic = AttentionCritic::init(shape, &device);
        let obs = values(n * b * o, 0.5);
        let actions: Vec<u8> = (0..n * b).map(|k| ((k * 5 + k / 3) % 7) as u8).collect();
        let dq = values(n * b * A, 7.25);
        let reg = 0.3;

        let out = critic.forward(agent_major(&obs, n, b, o, &plain).autodiff(), one_hot(&actions, n, &device));
        let dq_t = Tensor::<3>::from_data(TensorData::new(dq.clone(), [n, b, A]), &device);
        let loss = (out.q.clone() * dq_t).sum() + attention_regulariser(out.logits.clone(), b).mul_scalar(reg);
        let burn_grads = GradientsParams::from_grads(loss.backward(), &critic);

        let fs = critic.fast_shape().expect("a shared critic of 4 agents");
        let mut w = Weights::default();
        critic.fast_weights(&mut w);
        let mut act = Activations::default();
        forward(&fs, &w, &obs, &actions, &mut act, Threads::One);
        close("Q", &act.q, &to_vec(out.q));
        close("logits", &act.logits, &to_vec(out.logits));
        close("attention weights", &act.weights, &to_vec(out.weights));
        if let Some(d) = out.dissimilarity {
            close("dissimilarity", &act.dissimilarity, &to_vec(d));
        }
        let mut grads = Weights::default();
        backward(&fs, &w, &obs, &actions, &act, &dq, reg as f32, &mut Scratch::default(), &mut grads, Threads::Pool);
        let fast_grads = critic.fast_gradients(&grads, &plain);
        let mut compare = Compare { fast: &fast_grads, burn: &burn_grads, seen: 0 };
        critic.visit(&mut compare);
        let params = if dissimilarity == Dissimilarity::Off { 14 } else { 17 };
        assert_eq!(compare.seen, params, "every parameter compared");
        assert_eq!(fast_grads.len(), params);
    }

    #[test]
    fn maacs_critic_matches_burns_autodiff() {
        matches_burn(Dissimilarity::Off);
    }

    #[test]
    fn fmaacs_critic_matches_burns_autodiff() {
        matches_burn(Dissimilarity::PreActivation);
    }

    #[test]
    fn the_paper_dv_layer_matches_burns_autodiff() {
        matches_burn(Dissimilarity::Paper);
    }

    /// A second pass over other inputs reuses the buffers and still gives
    /// that pass's values (nothing left over from the first).
    #[test]
    fn buffers_are_reused_without_leftovers() {
        let device = Device::flex();
        device.seed(5);
        let (n, b, o) = (3, 4, 9);
        let shape = CriticShape {
            agents: n,
            obs_dim: o,
            hidden: 8,
            heads: 2,
            dissimilarity: Dissimilarity::PreActivation,
            shared: true,
        };
        let critic = AttentionCritic::init(shape, &device);
        let fs = critic.fast_shape().unwrap();
        let mut w = Weights::default();
        critic.fast_weights(&mut w);
        let (obs, acts) = (values(n * b * o, 3.0), vec![2u8; n * b]);
        let mut reused = Activations::default();
        forward(&fs, &w, &values(n * 2 * o, 9.0), &[1; 6], &mut reused, Threads::One);
        forward(&fs, &w, &obs, &acts, &mut reused, Threads::One);
        let mut fresh = Activations::default();
        forward(&fs, &w, &obs, &acts, &mut fresh, Threads::One);
        assert_eq!(reused.q, fresh.q);
        assert!(AttentionCritic::init(CriticShape { shared: false, ..shape }, &device).fast_shape().is_none());
        assert!(AttentionCritic::init(CriticShape { agents: 1, ..shape }, &device).fast_shape().is_none());
    }
}
