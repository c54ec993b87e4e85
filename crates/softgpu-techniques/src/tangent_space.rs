//! Tangent frames on triangles: the lecture's frame (T = P_u/|P_u|, B = N × T) beside MikkTSpace, and R = (T B N) both ways.
