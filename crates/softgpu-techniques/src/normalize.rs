//! Vector normalization three ways: a normalization cube map, one Newton-Raphson reciprocal square root step, exact; with error maps.
