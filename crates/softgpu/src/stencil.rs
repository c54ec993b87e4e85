//! The stencil stage (4.1.5, EXT_stencil_wrap, two-sided stencil): the test, the eight operations
//! and the write mask, for buffers of 0 to 32 bitplanes.

use crate::state::{StencilFaceState, StencilOperation};

/// The largest value of an s-bit stencil buffer, 2^s − 1.
#[inline(always)]
pub const fn max_value(bits: u32) -> u32 {
    if bits >= 32 {
        u32::MAX
    } else {
        (1u32 << bits) - 1
    }
}

/// The stencil test: `(ref & mask) FUNC (stored & mask)`, unsigned, with the reference clamped to
/// [0, 2^s − 1]. A buffer of 0 bits always passes.
#[inline(always)]
pub fn test(face: &StencilFaceState, stored: u32, bits: u32) -> bool {
    if bits == 0 {
        return true;
    }
    let reference = face.reference.min(max_value(bits));
    let mask = face.read_mask & max_value(bits);
    face.compare.test(reference & mask, stored & mask)
}

/// The value an operation computes from `stored` (before the write mask).
#[inline(always)]
pub fn operate(operation: StencilOperation, stored: u32, reference: u32, bits: u32) -> u32 {
    let max = max_value(bits);
    match operation {
        StencilOperation::Keep => stored,
        StencilOperation::Zero => 0,
        StencilOperation::Replace => reference.min(max),
        StencilOperation::IncrementClamp => {
            if stored >= max {
                max
            } else {
                stored + 1
            }
        }
        StencilOperation::DecrementClamp => stored.saturating_sub(1),
        StencilOperation::Invert => !stored & max,
        StencilOperation::IncrementWrap => stored.wrapping_add(1) & max,
        StencilOperation::DecrementWrap => stored.wrapping_sub(1) & max,
    }
}

/// Applies `operation` through the write mask (4.2.2): `(old & ~wm) | (new & wm)`.
#[inline(always)]
pub fn update(operation: StencilOperation, stored: u32, face: &StencilFaceState, bits: u32) -> u32 {
    let new = operate(operation, stored, face.reference, bits);
    let mask = face.write_mask & max_value(bits);
    (stored & !mask) | (new & mask)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::state::CompareFunction;

    #[test]
    fn wrap_and_saturate_at_every_depth() {
        for bits in [1, 8, 16, 32] {
            let max = max_value(bits);
            assert_eq!(operate(StencilOperation::IncrementWrap, max, 0, bits), 0);
            assert_eq!(operate(StencilOperation::DecrementWrap, 0, 0, bits), max);
            assert_eq!(operate(StencilOperation::IncrementClamp, max, 0, bits), max);
            assert_eq!(operate(StencilOperation::DecrementClamp, 0, 0, bits), 0);
            assert_eq!(operate(StencilOperation::Invert, 0, 0, bits), max);
            assert_eq!(operate(StencilOperation::Replace, 0, u32::MAX, bits), max);
        }
    }

    #[test]
    fn reference_is_clamped_before_the_test() {
        let face = StencilFaceState { compare: CompareFunction::Equal, reference: 300, ..Default::default() };
        assert!(test(&face, 255, 8));
        assert!(!test(&face, 44, 8));
    }
}
