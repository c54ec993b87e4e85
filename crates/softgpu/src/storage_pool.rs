//! Recycles the storage of large render-target surfaces: a surface dropped at the end of a frame
//! hands its buffer to a small per-element-type pool, and the next surface of that size takes it
//! instead of fresh memory, so frames do not page-fault (and the allocator does not return and
//! re-map) tens of megabytes of targets each time.

use std::sync::Mutex;

/// Buffers smaller than this many elements are left to the allocator.
const MIN_POOLED_ELEMENTS: usize = 1 << 16;
/// Buffers larger than this many elements (a 4096 × 4096 target) are freed, not kept.
const MAX_POOLED_ELEMENTS: usize = 1 << 24;
/// Buffers kept per element type; the oldest is freed when another arrives.
const MAX_POOLED_BUFFERS: usize = 8;

/// Element types whose buffers are pooled, each with a pool of its own.
pub(crate) trait Pooled: Copy + Send + 'static {
    fn pool() -> &'static Mutex<Vec<Vec<Self>>>;
}

macro_rules! pooled {
    ($($t:ty),*) => {$(
        impl Pooled for $t {
            fn pool() -> &'static Mutex<Vec<Vec<Self>>> {
                static POOL: Mutex<Vec<Vec<$t>>> = Mutex::new(Vec::new());
                &POOL
            }
        }
    )*};
}
pooled!(u8, u32, f32, [u8; 4], [f32; 4]);

/// A buffer of `len` elements: a recycled one, holding whatever it held, when the pool has one of
/// that length, otherwise a new one filled with `value`.
pub(crate) fn any<T: Pooled>(len: usize, value: T) -> Vec<T> {
    if is_pooled(len) {
        let mut pool = T::pool().lock().unwrap_or_else(|e| e.into_inner());
        if let Some(i) = pool.iter().rposition(|v| v.len() == len) {
            return pool.swap_remove(i);
        }
    }
    vec![value; len]
}

/// Takes back a buffer that is no longer used.
pub(crate) fn recycle<T: Pooled>(buffer: Vec<T>) {
    if !is_pooled(buffer.len()) {
        return;
    }
    let mut pool = T::pool().lock().unwrap_or_else(|e| e.into_inner());
    if pool.len() >= MAX_POOLED_BUFFERS {
        pool.remove(0);
    }
    pool.push(buffer);
}

/// Whether buffers of `len` elements go through the pool.
fn is_pooled(len: usize) -> bool {
    (MIN_POOLED_ELEMENTS..=MAX_POOLED_ELEMENTS).contains(&len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn buffers_come_back_with_their_length_and_new_ones_are_filled() {
        let len = MIN_POOLED_ELEMENTS + 3;
        let fresh = any(len, [7.0f32; 4]);
        assert!(fresh.iter().all(|&x| x == [7.0; 4]));
        recycle(fresh);
        let again = any(len, [0.5f32; 4]);
        assert_eq!(again.len(), len);
        // A recycled buffer is handed out once.
        let other = any(len, [0.5f32; 4]);
        assert!(again.as_ptr() != other.as_ptr());
        assert_eq!(any(4, 9u8), vec![9u8; 4]);
        assert!(!is_pooled(MIN_POOLED_ELEMENTS - 1) && !is_pooled(MAX_POOLED_ELEMENTS + 1));
    }
}
