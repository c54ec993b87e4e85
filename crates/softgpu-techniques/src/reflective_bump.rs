//! Reflective bump mapping: a normal map moved to world space reflects the eye into a cube map, by dependent texturing or a fragment program.
