//! What the patched burn crates in `third_party/` (see its README) must
//! still compute.
//!
//! - burn-flex leaves a product's output buffer uninitialised and lets
//!   gemm overwrite it. These products run right after a freed block of
//!   the output's size was filled with NaN, so a buffer that gemm read,
//!   or did not write in full, shows up as NaN or as a wrong value.
//! - burn-autodiff's leaky ReLU is one taped operation with its own
//!   backward pass.

#![allow(clippy::unwrap_used)]

use burn::tensor::activation::leaky_relu;
use burn::tensor::{Device, Distribution, Tensor, TensorData};

/// Fills and frees a few blocks of `len` floats, so the allocator's next
/// block of that size is likely one of them.
fn poison(len: usize) {
    let blocks: Vec<Vec<f32>> = (0..4).map(|_| vec![f32::NAN; len]).collect();
    drop(blocks);
}

fn values<const D: usize>(t: Tensor<D>) -> Vec<f32> {
    t.into_data().try_to_vec::<f32>().unwrap()
}

/// `a [batch, m, k] x b [batch or 1, k, n]` in f64, row-major.
fn reference(a: &[f32], b: &[f32], [batch, m, k, n]: [usize; 4], b_batched: bool) -> Vec<f32> {
    let mut out = vec![0.0f32; batch * m * n];
    for p in 0..batch {
        let bo = if b_batched { p * k * n } else { 0 };
        for i in 0..m {
            for j in 0..n {
                let dot: f64 = (0..k).map(|l| a[p * m * k + i * k + l] as f64 * b[bo + l * n + j] as f64).sum();
                out[p * m * n + i * n + j] = dot as f32;
            }
        }
    }
    out
}

fn assert_close(got: &[f32], want: &[f32], what: &str) {
    assert_eq!(got.len(), want.len(), "{what}: length");
    for (k, (g, w)) in got.iter().zip(want).enumerate() {
        assert!((g - w).abs() <= 1e-4 * (1.0 + w.abs()), "{what}: element {k} is {g}, expected {w}");
    }
}

#[test]
fn products_write_every_element_of_a_recycled_buffer() {
    let device = Device::flex();
    device.seed(3);
    let random = |shape: [usize; 3]| Tensor::<3>::random(shape, Distribution::Uniform(-1.0, 1.0), &device);
    // Shapes on each of gemm's paths: tiny (its small-matrix kernels),
    // one row (gemv), large (threaded), and many small matrices
    // (batch-parallel).
    for [batch, m, k, n] in [[1, 3, 5, 2], [1, 1, 40, 33], [2, 300, 128, 128], [16, 33, 17, 29], [5, 1024, 84, 7]] {
        let (a, b) = (random([batch, m, k]), random([batch, k, n]));
        let (av, bv) = (values(a.clone()), values(b.clone()));
        let want = reference(&av, &bv, [batch, m, k, n], true);
        poison(batch * m * n);
        assert_close(&values(a.clone().matmul(b.clone())), &want, &format!("batched {batch}x{m}x{k}x{n}"));
        // The same product from strided views (transposed storage).
        let at = Tensor::<3>::from_data(TensorData::new(values(a.clone().swap_dims(1, 2)), [batch, k, m]), &device);
        poison(batch * m * n);
        assert_close(&values(at.swap_dims(1, 2).matmul(b.clone())), &want, "strided lhs");
        // One matrix for the whole batch (broadcast), and the 2-D path.
        let b0 = b.narrow(0, 0, 1);
        let want0 = reference(&av, &values(b0.clone()), [batch, m, k, n], false);
        poison(batch * m * n);
        assert_close(&values(a.clone().matmul(b0.clone())), &want0, "broadcast rhs");
        let a2 = a.narrow(0, 0, 1).reshape([m, k]);
        poison(m * n);
        assert_close(&values(a2.matmul(b0.reshape([k, n]))), &want0[..m * n], "2-D");
    }
}

#[test]
fn an_empty_inner_dimension_gives_zeros() {
    let device = Device::flex();
    let a = Tensor::<3>::zeros([2, 6, 0], &device);
    let b = Tensor::<3>::zeros([2, 0, 5], &device);
    poison(2 * 6 * 5);
    assert_eq!(values(a.matmul(b)), vec![0.0; 60]);
}

#[test]
fn leaky_relu_and_its_gradient() {
    let device = Device::flex().autodiff();
    let x =
        Tensor::<1>::from_data(TensorData::new(vec![-2.0f32, -0.5, 0.0, 1.5, f32::NAN], [5]), &device).require_grad();
    let w = Tensor::<1>::from_data(TensorData::new(vec![1.0f32, 2.0, 3.0, 4.0, 0.0], [5]), &device);
    let y = leaky_relu(x.clone(), 0.01);
    let out = values(y.clone().inner());
    assert_eq!(&out[..4], &[-0.02, -0.005, 0.0, 1.5]);
    assert!(out[4].is_nan(), "NaN passes through");
    // d/dx sum(w * leaky(x)) = w where x >= 0, 0.01 w where x < 0.
    let grads = (y * w).sum().backward();
    let g = values(x.grad(&grads).unwrap());
    assert_eq!(&g[..4], &[0.01, 0.02, 3.0, 4.0]);
}
