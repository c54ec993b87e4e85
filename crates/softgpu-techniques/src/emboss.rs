//! Embossing: bump mapping a height field in passes by shifting texture coordinates toward the light and subtracting.
