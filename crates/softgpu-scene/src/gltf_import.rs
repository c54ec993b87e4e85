//! glTF 2.0 import: meshes, node transforms, materials and their textures, cameras and lights.
