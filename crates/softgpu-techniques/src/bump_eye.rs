//! Blinn bump mapping from a height field in eye space (the lecture's basic algorithm), per fragment.
