//! The few parallel shapes the learners use, on rayon's pool with the
//! `rayon` feature and in order without it (a browser's single thread).
//! Every piece draws from its own random stream, so both give the same
//! results.

/// Runs `a` and `b`, beside each other where a pool is there.
pub fn join<RA: Send, RB: Send>(a: impl FnOnce() -> RA + Send, b: impl FnOnce() -> RB + Send) -> (RA, RB) {
    #[cfg(feature = "rayon")]
    {
        rayon::join(a, b)
    }
    #[cfg(not(feature = "rayon"))]
    {
        (a(), b())
    }
}

/// `f` of every item, in item order.
pub fn map_mut<T: Send, R: Send>(items: &mut [T], f: impl Fn(&mut T) -> R + Sync + Send) -> Vec<R> {
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        items.par_iter_mut().map(f).collect()
    }
    #[cfg(not(feature = "rayon"))]
    {
        items.iter_mut().map(f).collect()
    }
}

/// `f` of each chunk of `chunk` items with its own scratch (`scratch` holds
/// one per chunk), in chunk order.
pub fn map_chunks_mut<T: Send, S: Send, R: Send>(
    items: &mut [T],
    chunk: usize,
    scratch: &mut [S],
    f: impl Fn(&mut [T], &mut S) -> R + Sync + Send,
) -> Vec<R> {
    #[cfg(feature = "rayon")]
    {
        use rayon::prelude::*;
        items.par_chunks_mut(chunk).zip(scratch.par_iter_mut()).map(|(c, s)| f(c, s)).collect()
    }
    #[cfg(not(feature = "rayon"))]
    {
        items.chunks_mut(chunk).zip(scratch.iter_mut()).map(|(c, s)| f(c, s)).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shapes_keep_item_order() {
        assert_eq!(join(|| 1, || 2), (1, 2));
        let mut v: Vec<u32> = (0..10).collect();
        assert_eq!(map_mut(&mut v, |x| *x * 2), (0..10).map(|x| x * 2).collect::<Vec<_>>());
        let mut scratch = vec![0u32; 4];
        let sums = map_chunks_mut(&mut v, 3, &mut scratch, |c, s| {
            *s = c.iter().sum();
            *s
        });
        assert_eq!(sums, vec![3, 12, 21, 9]);
        assert_eq!(scratch, sums);
    }
}
