//! The fast path of the attention-critic learners: the shared critic's
//! forward and backward passes written out by hand on flat buffers
//! ([`critic`]), through the same matrix-product kernels burn uses
//! ([`gemm`]). It computes what burn's autodiff computes for
//! [`super::critic::AttentionCritic`] (the tests compare every gradient),
//! without building a graph or allocating per operation. MAAC and F-MAAC
//! take it with `kernels = "fast"`; `kernels = "burn"` keeps the autodiff
//! path as the reference it is tested and benchmarked against.

pub mod critic;
pub mod gemm;
