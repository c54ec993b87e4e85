//! Normal-index bump maps: 16-bit indices into a table of precomputed normals, read by a dependent lookup.
