//! Row-major matrix products on flat `f32` slices, through the `gemm`
//! crate: the kernels burn's flex backend runs its own matmuls on (AVX2,
//! AVX-512 or SIMD128, chosen at run time), without a tensor around them.

/// A row-major matrix operand: its values, and whether to read it
/// transposed.
#[derive(Clone, Copy)]
pub struct Mat<'a> {
    data: &'a [f32],
    rows: usize,
    cols: usize,
    transposed: bool,
}

impl<'a> Mat<'a> {
    /// A `rows x cols` matrix stored row-major in `data`.
    pub fn new(data: &'a [f32], rows: usize, cols: usize) -> Self {
        assert_eq!(data.len(), rows * cols, "a {rows} x {cols} matrix needs {} values", rows * cols);
        Self { data, rows, cols, transposed: false }
    }

    /// The same values read as the transpose (`cols x rows`).
    pub fn t(self) -> Self {
        Self { transposed: !self.transposed, ..self }
    }

    /// Rows and columns as read.
    fn shape(&self) -> (usize, usize) {
        if self.transposed { (self.cols, self.rows) } else { (self.rows, self.cols) }
    }

    /// Row and column strides as read.
    fn strides(&self) -> (isize, isize) {
        if self.transposed { (1, self.cols as isize) } else { (self.cols as isize, 1) }
    }
}

/// Whether a product may split its work over rayon's pool.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Threads {
    /// On the calling thread (the caller runs other work beside it).
    One,
    /// Over the pool, when the product is large enough to gain.
    Pool,
}

/// `out = a b` (or `out += a b` with `accumulate`), `out` row-major with
/// `a`'s rows and `b`'s columns.
///
/// # Panics
/// When the shapes do not chain or `out` has the wrong length: a
/// programming error in the caller, never a function of the data.
pub fn matmul(out: &mut [f32], a: Mat<'_>, b: Mat<'_>, accumulate: bool, threads: Threads) {
    let ((m, k), (k2, n)) = (a.shape(), b.shape());
    assert_eq!(k, k2, "matmul: {m} x {k} times {k2} x {n}");
    assert_eq!(out.len(), m * n, "matmul: the output of {m} x {n} has {} values", out.len());
    if m == 0 || n == 0 {
        return;
    }
    if k == 0 {
        if !accumulate {
            out.fill(0.0);
        }
        return;
    }
    let ((a_rs, a_cs), (b_rs, b_cs)) = (a.strides(), b.strides());
    let parallelism = match threads {
        #[cfg(feature = "rayon")]
        Threads::Pool if m * n * k >= 1 << 21 => gemm::Parallelism::Rayon(0),
        _ => gemm::Parallelism::None,
    };
    #[allow(unsafe_code)]
    // SAFETY: the asserts above make every index the strides reach lie
    // inside its slice: `a` is m x k with strides (a_rs, a_cs) over its
    // rows * cols values, `b` is k x n likewise, and `out` is m x n with
    // strides (n, 1) over m * n values. `out` is a unique borrow, so it
    // aliases neither input. With `read_dst` false, gemm writes `out`
    // without reading it (alpha is ignored).
    unsafe {
        gemm::gemm(
            m,
            n,
            k,
            out.as_mut_ptr(),
            1,
            n as isize,
            accumulate,
            a.data.as_ptr(),
            a_cs,
            a_rs,
            b.data.as_ptr(),
            b_cs,
            b_rs,
            1.0,
            1.0,
            false,
            false,
            false,
            parallelism,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(a: &[f32], b: &[f32], m: usize, k: usize, n: usize) -> Vec<f32> {
        (0..m * n).map(|x| (0..k).map(|l| a[(x / n) * k + l] * b[l * n + x % n]).sum()).collect()
    }

    fn transpose(v: &[f32], rows: usize, cols: usize) -> Vec<f32> {
        (0..rows * cols).map(|x| v[(x % rows) * cols + x / rows]).collect()
    }

    #[test]
    fn products_match_the_textbook_loop_in_every_orientation() {
        let (m, k, n) = (5, 7, 3);
        let a: Vec<f32> = (0..m * k).map(|i| (i as f32 * 0.37).sin()).collect();
        let b: Vec<f32> = (0..k * n).map(|i| (i as f32 * 0.91).cos()).collect();
        let want = naive(&a, &b, m, k, n);
        let (at, bt) = (transpose(&a, m, k), transpose(&b, k, n));
        for (lhs, rhs) in [
            (Mat::new(&a, m, k), Mat::new(&b, k, n)),
            (Mat::new(&at, k, m).t(), Mat::new(&b, k, n)),
            (Mat::new(&a, m, k), Mat::new(&bt, n, k).t()),
            (Mat::new(&at, k, m).t(), Mat::new(&bt, n, k).t()),
        ] {
            let mut out = vec![9.0; m * n];
            matmul(&mut out, lhs, rhs, false, Threads::One);
            for (g, w) in out.iter().zip(&want) {
                assert!((g - w).abs() < 1e-5, "{g} vs {w}");
            }
            matmul(&mut out, lhs, rhs, true, Threads::Pool);
            for (g, w) in out.iter().zip(&want) {
                assert!((g - 2.0 * w).abs() < 1e-5, "accumulated: {g} vs {}", 2.0 * w);
            }
        }
    }

    #[test]
    #[should_panic(expected = "matmul: 2 x 3 times 2 x 2")]
    fn shapes_that_do_not_chain_are_refused() {
        let mut out = vec![0.0; 4];
        matmul(&mut out, Mat::new(&[0.0; 6], 2, 3), Mat::new(&[0.0; 4], 2, 2), false, Threads::One);
    }
}
