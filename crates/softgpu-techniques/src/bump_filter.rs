//! Filtering bump maps: averaged normals, a variance-preserving (Toksvig) method, and a supersampled ground truth.
