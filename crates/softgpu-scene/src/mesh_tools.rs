//! Mesh tools: procedural meshes, welding, MikkTSpace tangents, edge adjacency and silhouettes.
