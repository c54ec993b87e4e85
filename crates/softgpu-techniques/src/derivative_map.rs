//! Derivative (HILO) bump maps with the height scale factor.
