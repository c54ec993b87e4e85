//! Tangent-space bump mapping (the lecture's fast algorithm): DOT3 combiners with a normalization cube map, and a fragment program.
