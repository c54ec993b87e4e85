//! Environment mapping: cube and sphere maps, per-vertex and per-fragment reflection, texel density over directions.
